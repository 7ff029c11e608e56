//! Latency of the learned pipeline on the shipped networks (`models/`), natively, one thread:
//! the encoder, the room's fit to G_L's three readings with and without its refinement, G_D
//! alone over a room's layout depth (what a layout edit costs), and a whole
//! synthesis (encoder, post-processing, upsampling, splat, layout maps,
//! synthesis network) with estimated depth and layout, on the real bedroom panorama; and the
//! full-resolution composite of the estimate at the panorama's 1024×512 with, beside it, the
//! share of the learned view it weighs per pixel (`scene::share_by_parallax`).
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use pnvs_core::{CameraHeight, DVec3, FitOptions, fit_layout_views};
use pnvs_pipeline::scene::{ESTIMATE_ERROR, FullSource, share_by_parallax};
use pnvs_pipeline::{DepthInput, LayoutInput, Models, RoomTrust};

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let models = Models::load_dir(&root.join("../models")).expect("models/ loads");
    let rgb = image::open(root.join("../tests/fixtures/bedroom.png"))
        .expect("the real fixture")
        .into_rgb8();
    let (w, h) = (rgb.width() as usize, rgb.height() as usize);
    let pano = pnvs_pipeline::scene::panorama_from_bytes(rgb.as_raw(), 3, w, h).unwrap();
    let image = models.fit_image(&pano).unwrap();
    let h = models.info().height;
    let height = CameraHeight::new(1.6).unwrap();
    let mut group = c.benchmark_group(format!("pipeline_{}x{h}", 2 * h));
    group.sample_size(10);
    group.bench_function("encoder", |b| b.iter(|| models.encode(&image).unwrap()));
    let encoded = models.encode(&image).unwrap();
    let room = models
        .fit_room(&encoded, height)
        .expect("a room fits the bedroom")
        .room;
    // The room's fit to the three readings of G_L, unrefined and refined to the consensus
    // reading's maps (`FitOptions::refine`), alternating in one run.
    let others = models.layout_views(&encoded).unwrap();
    let views: Vec<_> = std::iter::once((encoded.boundary.view(), encoded.corner.view()))
        .chain(others.iter().map(|(b, c)| (b.view(), c.view())))
        .collect();
    for refine in [false, true] {
        let options = FitOptions {
            refine,
            ..FitOptions::default()
        };
        let name = if refine {
            "fit_refined"
        } else {
            "fit_unrefined"
        };
        group.bench_function(name, |b| {
            b.iter(|| fit_layout_views(&views, height, options).unwrap());
        });
    }
    group.bench_function("depth", |b| {
        b.iter(|| {
            models
                .estimate_depth(&encoded, Some(&room), RoomTrust::Estimated)
                .unwrap()
        });
    });
    group.bench_function("synthesize", |b| {
        b.iter(|| {
            models
                .synthesize(
                    &image,
                    DVec3::new(0.3, 0.2, 0.0),
                    DepthInput::Network,
                    LayoutInput::Network(height),
                )
                .unwrap()
        });
    });
    group.finish();

    let t = DVec3::new(0.0, 1.0, 0.0);
    let depth = models
        .estimate_depth(&encoded, Some(&room), RoomTrust::Estimated)
        .unwrap();
    let full = FullSource::estimated(&pano, &depth, Some(&room), &image).unwrap();
    let learned = models
        .synthesize(&image, t, DepthInput::Network, LayoutInput::Network(height))
        .unwrap()
        .image;
    let mut group = c.benchmark_group(format!("composite_{w}x{}", w / 2));
    group.sample_size(10);
    group.bench_function("composite", |b| {
        b.iter(|| full.composite(&learned, t).unwrap());
    });
    // What the composite's source costs to make once per panorama (and per corrected room):
    // the sharpened, upsampled estimate and the mesh over it.
    group.bench_function("source", |b| {
        b.iter(|| FullSource::estimated(&pano, &depth, Some(&room), &image).unwrap());
    });
    let out = full.composite(&learned, t).unwrap();
    let grid = out.image.grid().unwrap();
    group.bench_function("share_by_parallax", |b| {
        b.iter(|| {
            let mut alpha = out.alpha.clone();
            share_by_parallax(&mut alpha, &out.depth, t, ESTIMATE_ERROR, grid).unwrap();
            alpha
        });
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
