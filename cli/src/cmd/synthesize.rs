//! `pnvs synthesize`: the learned view from a moved camera, of one panorama or of a batch.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, DVec3, FeatureMap, Metres, Sigma};
use pnvs_pipeline::SceneLayout;
use pnvs_tools::batch::{self, BatchSpec};
use pnvs_tools::shard::Shard;
use pnvs_tools::{cycle, files, image_io, warp};

use crate::common::{
    DEFAULT_CAMERA_HEIGHT, UprightArgs, load_models, parse_vec3, read_upright, threads, with_hdr,
};

#[derive(clap::Args)]
pub struct SynthesizeArgs {
    /// Source panorama (PNG, JPEG, WebP, Radiance HDR or OpenEXR; any 2:1 size); or a folder of
    /// them, or a PNVS split (its source_image/), for a batch.
    #[arg(long)]
    pub image: PathBuf,
    /// Camera translation X,Y,Z in metres (X right, Y forward, Z up); repeat for several views
    /// of each panorama (a batch).
    #[arg(long, required = true, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub translation: Vec<DVec3>,
    /// Layout file (layout.txt or HorizonNet JSON); default: estimated by the networks.
    #[arg(long)]
    pub layout: Option<PathBuf>,
    /// Distance map of the panorama (16-bit PNG in millimetres, 0 = no reading, the panorama's
    /// size: a depth sensor's or a renderer's) in place of the depth network's estimate; for a
    /// batch, a folder of them named like the panoramas (a PNVS split's source_depth/). The
    /// full-resolution composite then splats with a sharper z-buffer (softmax, 0.1 m) and looks
    /// the splat's holes up in the source along the room where the source sees it.
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Camera height above the floor, metres.
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT)]
    pub camera_height: f64,
    /// Networks folder (encoder.onnx, depth.onnx, upsample.onnx, synth.onnx, model.json) [default: the
    /// trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Write the full-resolution composite (the source's resolution, at most 2048×1024: the
    /// splat of the source where it covers the view, the learned view elsewhere) instead of the
    /// networks' 256×128.
    #[arg(long)]
    pub full_resolution: bool,
    /// Output image; `.hdr` or `.exr` for an HDR panorama keeps the radiance (with
    /// --full-resolution the composite splats it; the learned view goes through the inverse tone
    /// map). For a batch the output folder (OUT/{stem}_x{X}_y{Y}_z{Z}.png; views already there
    /// are skipped, so a stopped batch resumes).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Also synthesize back at the source (OUT's stem + `_back.png`) and report the PSNR over
    /// the pixels visible both ways.
    #[arg(long)]
    pub cycle: bool,
    /// Also write the source panorama with the room the view was made in drawn over it
    /// (wall–wall red, ceiling–wall green, floor–wall blue, corners yellow): the estimated
    /// layout, or the file's.
    #[arg(long)]
    pub draw_layout: Option<PathBuf>,
    /// Batch: synthesize only shard K of M (panoramas i, in name order, with i mod M = K − 1),
    /// e.g. 2/4 — for array jobs of a batch scheduler.
    #[arg(long, default_value = "1/1")]
    pub shard: Shard,
    /// Batch: stop at the first panorama or view that fails instead of reporting it and going
    /// on.
    #[arg(long)]
    pub strict: bool,
    /// Batch: panoramas synthesized at once [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub upright: UprightArgs,
    /// Write the views upright (as the straightened panorama sees them) instead of turned back
    /// into the input's orientation.
    #[arg(long)]
    pub keep_upright: bool,
}

/// Runs `pnvs synthesize`: one view, the cycle there and back, or a batch.
///
/// # Errors
/// When a file cannot be read or written, the networks fail, or the move leaves the room; for
/// a batch, when any view failed (the others are written).
pub fn run(args: SynthesizeArgs) -> Result<()> {
    if args.image.is_dir() || args.translation.len() > 1 {
        return run_batch(args);
    }
    anyhow::ensure!(
        !(args.cycle && args.depth.is_some()),
        "--cycle measures the networks' own depth: leave out --depth"
    );
    let models = load_models(args.models.as_deref())?;
    let as_given = args.layout.is_some() || args.depth.is_some();
    let prepared = read_upright(&args.image, args.upright.upright, as_given)?;
    image_io::hdr_output(&args.out, prepared.hdr.is_some())?;
    let hdr = prepared.hdr;
    let full = prepared.image;
    // What is written goes back into the input's orientation unless asked to stay upright.
    let turn_back = (!args.keep_upright && !prepared.rotation.is_identity())
        .then(|| prepared.rotation.inverse());
    let height = CameraHeight::new(args.camera_height).context("--camera-height")?;
    let points = match &args.layout {
        Some(path) => Some(files::read_layout(path, full.grid()?)?.points),
        None => None,
    };
    let layout = points
        .as_deref()
        .map_or(SceneLayout::Estimated, SceneLayout::Points);
    let depth = args
        .depth
        .as_deref()
        .map(|path| batch::read_depth(path, &full))
        .transpose()?;
    let started = Instant::now();
    let known = prepared.known;
    anyhow::ensure!(
        known.is_none() || (points.is_none() && depth.is_none() && !args.cycle),
        "{}: covers part of the sphere; its room and depth are estimated from what it covers \
         (leave out --layout, --depth and --cycle)",
        args.image.display()
    );
    let scene = with_hdr(
        if let Some(known) = &known {
            pnvs_pipeline::placement::scene(&models, &full, known, height)
                .with_context(|| format!("{}: cannot prepare the panorama", args.image.display()))?
        } else {
            batch::scene(&models, &full, layout, depth.as_ref(), height).with_context(|| {
                format!(
                    "{}: {}",
                    args.image.display(),
                    if points.is_some() {
                        "the layout does not describe a room around the camera"
                    } else {
                        "cannot prepare the panorama"
                    }
                )
            })?
        },
        hdr.as_ref(),
    )?;
    // A view, and its radiance for an HDR scene, turned back as asked and written in the format
    // the path names.
    let save = |map: &FeatureMap, radiance: Option<&FeatureMap>, path: &Path| -> Result<()> {
        let turn = |m: &FeatureMap| match &turn_back {
            Some(r) => pnvs_tools::upright::rotated(m, r),
            None => Ok(m.clone()),
        };
        let radiance = radiance.map(turn).transpose()?;
        image_io::save_view(&turn(map)?, radiance.as_ref(), scene.tone(), path)
    };
    if let Some(path) = &args.draw_layout {
        let drawn = warp::overlay_layout(scene.room(), full.view(), Sigma::default())?;
        save(&drawn, None, path)?;
    }
    let t = args.translation[0];
    if args.cycle {
        let c = cycle::of_scene(&models, &full, &scene, t)?;
        save(&c.there.image, None, &args.out)?;
        let back = files::sibling(&args.out, "back");
        save(&c.back.image, None, &back)?;
        println!(
            "cycle {} and back: {:.2} dB over {:.1} % of the pixels ({:.2} s); wrote {} and {}",
            Metres(t),
            c.psnr,
            100.0 * c.visible_fraction(),
            started.elapsed().as_secs_f64(),
            args.out.display(),
            back.display()
        );
        return Ok(());
    }
    let (image, radiance) = if args.full_resolution {
        let composite = scene.view(&models, t)?.composite;
        (composite.image, composite.radiance)
    } else {
        (scene.learned(&models, t)?.image, None)
    };
    save(&image, radiance.as_ref(), &args.out)?;
    if let Some(known) = &known {
        // The view's pixels that show nothing the camera saw, white, at the view's size.
        let unseen = pnvs_pipeline::placement::unseen(&scene, known, t)?;
        let (w, h) = (scene.source().width(), scene.source().height());
        let unseen = match &turn_back {
            Some(r) => pnvs_tools::upright::turned_mask(&unseen, w, h, r)?,
            None => unseen,
        };
        let path = files::sibling(&args.out, "unseen");
        let gray = image::GrayImage::from_fn(w as u32, h as u32, |i, j| {
            image::Luma([if unseen[j as usize * w + i as usize] {
                255
            } else {
                0
            }])
        });
        image_io::save(&gray.into(), &path)?;
        println!(
            "{:.1} % of the view shows what the camera did not see: {} (white)",
            100.0 * unseen.iter().filter(|u| **u).count() as f64 / unseen.len() as f64,
            path.display()
        );
    }
    println!(
        "synthesized the view moved by {} ({}×{}) in {:.2} s: {}",
        Metres(t),
        image.width(),
        image.height(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn run_batch(args: SynthesizeArgs) -> Result<()> {
    anyhow::ensure!(
        args.layout.is_none() && !args.cycle && args.draw_layout.is_none(),
        "--layout, --cycle and --draw-layout take one panorama and one translation; a batch \
         estimates each panorama's layout"
    );
    if let Some(depth) = &args.depth {
        anyhow::ensure!(
            depth.is_dir() || (depth.is_file() && args.image.is_file()),
            "--depth {}: a batch takes a folder of distance maps named like the panoramas",
            depth.display()
        );
    }
    let spec = BatchSpec {
        inputs: batch::list_inputs(&args.image)?,
        translations: args.translation,
        out: args.out,
        shard: args.shard,
        strict: args.strict,
        full_resolution: args.full_resolution,
        camera_height: CameraHeight::new(args.camera_height).context("--camera-height")?,
        threads: threads(args.threads),
        depth: args.depth,
        upright: args.upright.upright,
        keep_upright: args.keep_upright,
    };
    let models = load_models(args.models.as_deref())?;
    let report = batch::run(&spec, &models)?;
    for (path, error) in &report.failed {
        eprintln!("failed: {}: {error}", path.display());
    }
    println!(
        "{} panoramas: wrote {} views in {:.1} s ({:.2} views/s), {} already there: {}",
        report.panoramas,
        report.written,
        report.seconds,
        report.views_per_second(),
        report.existing,
        spec.out.display()
    );
    anyhow::ensure!(
        report.failed.is_empty(),
        "{} failures (listed above); the other views are written",
        report.failed.len()
    );
    Ok(())
}
