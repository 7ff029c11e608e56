//! The learned pipeline on the shipped networks (`models/`), natively: bad inputs fail cleanly,
//! and on the committed synthetic sample the synthesized views beat the bare splat.

use std::path::{Path, PathBuf};

use pnvs_cli::{files, image_io, metrics, samples};
use pnvs_core::{CameraHeight, CornerOptions, DVec3, FeatureMap, Room};
use pnvs_formats::dataset::Axes;
use pnvs_wasm::{DepthInput, LayoutInput, ModelInfo, Models, PipelineError};

fn models_dir() -> PathBuf {
    std::env::var_os("PNVS_MODELS").map_or_else(
        || Path::new(env!("CARGO_MANIFEST_DIR")).join("../models"),
        PathBuf::from,
    )
}

fn models() -> Models {
    Models::load_dir(&models_dir()).expect("the shipped networks load")
}

/// The committed hard-set sample's targets (train and val lists).
fn samples() -> Vec<samples::Sample> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/pnvs/hard");
    let mut entries = files::read_split(&dir, "train").unwrap();
    entries.extend(files::read_split(&dir, "val").unwrap());
    entries
        .iter()
        .map(|e| samples::read_sample(&dir, &e.source(), e.index).unwrap())
        .collect()
}

fn room_of(sample: &samples::Sample) -> Room {
    Room::from_corners(
        sample.source.grid().unwrap(),
        &sample.source_layout,
        CameraHeight::new(sample.camera_height()).unwrap(),
        CornerOptions::default(),
    )
    .unwrap()
}

#[test]
fn synthesized_views_beat_the_bare_splat_on_the_sample() {
    let models = models();
    assert_eq!(models.info().height, 128, "the sample is 128×256");
    let mut gains = Vec::new();
    for s in samples() {
        let t = s.translation(&Axes::IDENTITY);
        let room = room_of(&s);
        let out = models
            .synthesize(
                &s.source,
                t,
                DepthInput::Given(&s.source_depth),
                LayoutInput::Room(&room),
            )
            .unwrap();
        assert!(out.image.as_slice().iter().all(|x| (0.0..=1.0).contains(x)));
        // The bare splat of the same colours: the image channels of the warped features.
        let mut bare = FeatureMap::zeros(3, s.target.height(), s.target.width()).unwrap();
        let splatted = pnvs_cli::warp::splat_view(
            &s.source,
            &s.source_depth,
            t,
            &pnvs_cli::warp::WarpSettings::default(),
        )
        .unwrap();
        bare.as_mut_slice()
            .copy_from_slice(splatted.image.as_slice());
        let ours = metrics::psnr(s.target.view(), out.image.view()).unwrap();
        let geometry = metrics::psnr(s.target.view(), bare.view()).unwrap();
        gains.push(ours - geometry);
        // The estimated depth and layout run too.
        let est = models
            .synthesize(
                &s.source,
                t,
                DepthInput::Network,
                LayoutInput::Network(CameraHeight::new(s.camera_height()).unwrap()),
            )
            .unwrap();
        // With its own depth and layout the view is still far closer to the target than the bare
        // splat with the true depth, whose holes are black.
        let estimated = metrics::psnr(s.target.view(), est.image.view()).unwrap();
        assert!(
            estimated > geometry + 3.0,
            "{}: estimated {estimated:.2} dB, bare splat {geometry:.2} dB",
            s.name
        );
    }
    let mean = gains.iter().sum::<f64>() / gains.len() as f64;
    assert!(
        mean > 3.0,
        "mean gain over the bare splat {mean:.2} dB ({gains:?})"
    );
}

#[test]
fn bad_inputs_are_errors() {
    let models = models();
    let s = samples().swap_remove(0);
    let room = room_of(&s);
    let small = FeatureMap::zeros(3, 64, 128).unwrap();
    let depth = LayoutInput::Room(&room);
    assert!(matches!(
        models.synthesize(&small, DVec3::ZERO, DepthInput::Network, depth),
        Err(PipelineError::Input(_))
    ));
    assert!(matches!(
        models.synthesize(&s.source, DVec3::ZERO, DepthInput::Given(&[1.0; 7]), depth),
        Err(PipelineError::Input(_))
    ));
    // Out of the room.
    assert!(matches!(
        models.synthesize(
            &s.source,
            DVec3::new(40.0, 0.0, 0.0),
            DepthInput::Network,
            depth
        ),
        Err(PipelineError::Geometry(_))
    ));
    // Not a network, and a description that disagrees with the files.
    let info = models.info();
    assert!(matches!(
        Models::from_bytes(info, b"not onnx", None, b"not onnx"),
        Err(PipelineError::Info(_) | PipelineError::Model { .. })
    ));
    let encoder = std::fs::read(models_dir().join("encoder.onnx")).unwrap();
    let synth = std::fs::read(models_dir().join("synth.onnx")).unwrap();
    assert!(matches!(
        Models::from_bytes(info, &encoder, None, &synth),
        Err(PipelineError::Info(_))
    ));
    // A graph with the wrong number of inputs (the upsampling net where G_S belongs).
    let upsample = std::fs::read(models_dir().join("upsample.onnx")).unwrap();
    assert!(matches!(
        Models::from_bytes(info, &encoder, Some(&upsample), &upsample),
        Err(PipelineError::Model { name: "synth", .. })
    ));
    let wrong = ModelInfo {
        height: 64,
        upsample: false,
        ..info
    };
    assert!(matches!(
        Models::from_bytes(wrong, &encoder, None, &synth),
        Err(PipelineError::Model { .. })
    ));
    // A panorama that is not a multiple of the networks' size.
    assert!(matches!(
        models.fit_image(&FeatureMap::zeros(3, 100, 200).unwrap()),
        Err(PipelineError::Input(_))
    ));
    let big = image_io::read_panorama(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../shared/fixtures/real/bedroom_aligned.png"),
    )
    .unwrap();
    assert_eq!(models.fit_image(&big).unwrap().height(), 128);
}
