//! Native timings of the steps the web page runs, for the browser benchmark to print beside its
//! own: `cargo run --release -p pnvs-pipeline --example steps -- IMAGE LAYOUT X,Y,Z [RUNS]` prints
//! JSON with the median milliseconds of loading the networks, opening the panorama (fit,
//! encoder, room, caches), the geometry preview, the learned view on the networks' grid alone
//! and the learned full-resolution view (the learned view and its composite). LAYOUT `-` opens
//! with the estimated room, as the page does for a panorama without a layout file.

use std::time::Instant;

// The allocator the `pnvs` binary runs with, so these are the native figures a user gets.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

use pnvs_core::{CameraHeight, DVec3, Limits};
use pnvs_pipeline::{Models, Scene, SceneLayout};

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn time<T>(runs: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut out = None;
    let times = (0..runs)
        .map(|_| {
            let started = Instant::now();
            out = Some(f());
            started.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    (median(times), out.expect("at least one run"))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [image, layout, t, rest @ ..] = args.as_slice() else {
        return Err("usage: steps IMAGE LAYOUT X,Y,Z [RUNS]".into());
    };
    let runs: usize = rest.first().map_or(Ok(5), |r| r.parse())?;
    let t: Vec<f64> = t.split(',').map(str::parse).collect::<Result<_, _>>()?;
    let t = DVec3::new(t[0], t[1], t[2]);
    let rgb = image::open(image)?.into_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let pano = pnvs_pipeline::scene::panorama_from_bytes(rgb.as_raw(), 3, w, h)?;
    let file = match layout.as_str() {
        "-" => None,
        path => Some(pnvs_formats::layout::parse(
            &std::fs::read(path)?,
            pano.grid()?,
            &Limits::DEFAULT,
        )?),
    };
    let layout = file
        .as_ref()
        .map_or(SceneLayout::Estimated, |f| SceneLayout::Points(&f.points));
    let height = CameraHeight::new(1.6)?;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let (load, models) = time(runs, || Models::load_dir(&dir));
    let models = models?;
    let (open, scene) = time(runs, || Scene::new(&models, &pano, layout, height));
    let scene = scene?;
    let (preview, _) = time(runs * 4, || scene.preview(t));
    let (learned, _) = time(runs, || scene.learned(&models, t));
    let (view, _) = time(runs, || scene.view(&models, t));
    println!(
        "{{\"load_ms\": {load:.1}, \"open_ms\": {open:.1}, \"preview_ms\": {preview:.1}, \"learned_ms\": {learned:.1}, \"view_ms\": {view:.1}}}"
    );
    Ok(())
}
