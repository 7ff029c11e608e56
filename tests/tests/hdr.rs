//! HDR panoramas: a rendered room's linear radiance, written as Radiance HDR, moved through the
//! pipeline and compared with the radiance rendered at the moved camera.

use std::num::NonZeroU32;
use std::path::PathBuf;

use pnvs_core::{CameraHeight, Equirect, FeatureMap};
use pnvs_pipeline::{Models, SceneLayout};
use pnvs_tools::dataset::{self, DatasetSpec, Set};
use pnvs_tools::{batch, image_io};

const TWO: NonZeroU32 = NonZeroU32::new(2).unwrap();

/// The moved view of an HDR panorama keeps its radiance: where the splat of the source (with its
/// true depth) covers the view, the composite's radiance is the radiance rendered at the moved
/// camera within a few per cent, windows and lamps far above what an 8-bit image holds included;
/// what it shows is that radiance tone-mapped; and the learned fill never gets brighter than the
/// source.
#[test]
fn a_moved_hdr_panorama_keeps_its_radiance() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hdr");
    std::fs::create_dir_all(&dir).unwrap();
    let grid = Equirect::new(512, 256).unwrap();
    let spec = DatasetSpec {
        out: dir.clone(),
        set: Set::Hard,
        scenes: 1,
        seed: 777,
        grid,
        shard: pnvs_tools::shard::Shard::ALL,
        val_fraction: 0.0,
        samples: TWO,
        threads: 2,
        first_scene: 90000,
        furnishing: pnvs_synth::Furnishing::WithKitchens,
        mirrors: false,
        hdr: true,
    };
    let mut plan = dataset::plan(&spec, 90000).unwrap();
    // Matte surfaces, so that what a point sends does not depend on where it is seen from.
    for m in &mut plan.scene_data.materials {
        m.gloss = 0.0;
    }
    let source = pnvs_synth::render(&plan.scene_data, plan.source, grid, TWO, 2).unwrap();
    let camera = plan.targets[0];
    let target = pnvs_synth::render(&plan.scene_data, camera, grid, TWO, 2).unwrap();
    let t = camera - plan.source;

    let path = dir.join("source.hdr");
    image_io::save_radiance(
        &source.radiance,
        pnvs_formats::radiance::HdrFormat::Radiance,
        &path,
    )
    .unwrap();
    let read = image_io::read_placed(&path).unwrap();
    let hdr = read.hdr.expect("an HDR file reads as HDR");
    assert!(
        hdr.tone.peak() > 2.0,
        "a scene with lamps: peak {}",
        hdr.tone.peak()
    );

    let models = Models::shipped().unwrap();
    let depth = FeatureMap::from_vec(source.depth.clone(), 1, 256, 512).unwrap();
    let height = CameraHeight::new(-source.room.floor_z()).unwrap();
    let mut scene = batch::scene(
        &models,
        &read.image,
        SceneLayout::Points(&source.layout),
        Some(&depth),
        height,
    )
    .unwrap();
    scene.set_radiance(&hdr.linear, hdr.tone).unwrap();
    let composite = scene.view(&models, t).unwrap().composite;
    let radiance = composite
        .radiance
        .as_ref()
        .expect("an HDR scene's composite");

    let plane = grid.pixels();
    let (ours, truth) = (radiance.as_slice(), target.radiance.as_slice());
    let (mut errors, mut bright, mut bright_truth) = (Vec::new(), 0.0f32, 0.0f32);
    for k in 0..plane {
        if composite.alpha[k] < 1.0 {
            continue;
        }
        // Only where the splat's nearest point is the surface the moved camera sees.
        let (seen, splatted) = (target.depth[k], composite.depth[k]);
        if (seen - splatted).abs() > 0.02 * seen {
            continue;
        }
        let brightest = (0..3).map(|c| truth[c * plane + k]).fold(0.0, f32::max);
        for c in 0..3 {
            let (a, b) = (ours[c * plane + k], truth[c * plane + k]);
            errors.push((a - b).abs() / brightest.max(0.05));
        }
        bright = bright.max(ours[plane + k]);
        bright_truth = bright_truth.max(truth[plane + k]);
    }
    errors.sort_by(f32::total_cmp);
    let median = errors[errors.len() / 2];
    let p90 = errors[errors.len() * 9 / 10];
    eprintln!(
        "HDR view: {} pixels compared; relative error median {median:.4}, p90 {p90:.4}; \
         brightest green {bright:.2} (rendered {bright_truth:.2})",
        errors.len() / 3
    );
    assert!(
        errors.len() / 3 > plane / 2,
        "{} pixels compared",
        errors.len() / 3
    );
    assert!(median < 0.03 && p90 < 0.15, "median {median}, p90 {p90}");
    assert!(bright > 1.5 && (bright - bright_truth).abs() < 0.2 * bright_truth);

    // What the view shows is its radiance tone-mapped.
    let tone = scene.tone().unwrap();
    for (&y, &x) in composite.image.as_slice().iter().zip(ours) {
        assert!((y - tone.display(x)).abs() < 1e-6);
    }
    // The fill comes back from the learned view through the inverse tone map: never above the
    // source's brightest value (the splat's normalization may round a last bit up).
    let top = ours.iter().fold(0.0f32, |m, &x| m.max(x));
    assert!(
        ours.iter().all(|&x| x >= 0.0) && top <= tone.peak() * (1.0 + 1e-5),
        "{top} > {}",
        tone.peak()
    );
}
