//! The learned pipeline on the shipped networks (`models/`), natively: bad inputs fail cleanly,
//! and on the committed synthetic sample the synthesized views beat the bare splat.

use std::path::{Path, PathBuf};

use pnvs_core::{CameraHeight, CornerOptions, DVec2, DVec3, FeatureMap, Room};
use pnvs_formats::dataset::Axes;
use pnvs_pipeline::{
    DepthInput, Encoded, LayoutInput, ModelInfo, Models, PipelineError, Preview, RoomTrust, View,
};
use pnvs_tools::{files, image_io, metrics, samples};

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
        let splatted = pnvs_tools::warp::splat_view(
            &s.source,
            &s.source_depth,
            t,
            &pnvs_tools::warp::WarpSettings::default(),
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
    // Out of the room: the error says where the room is.
    let out = models.synthesize(
        &s.source,
        DVec3::new(40.0, 0.0, 0.0),
        DepthInput::Network,
        depth,
    );
    let Err(e @ PipelineError::LeavesRoom { .. }) = out else {
        panic!("{out:?}");
    };
    assert!(
        e.to_string()
            .starts_with("a move by (40, 0, 0) m leaves the room"),
        "{e}"
    );
    // Not a network, and a description that disagrees with the files.
    let info = models.info();
    assert!(matches!(
        Models::from_bytes(info, b"not onnx", b"not onnx", None, b"not onnx"),
        Err(PipelineError::Info(_) | PipelineError::Model { .. })
    ));
    let encoder = std::fs::read(models_dir().join("encoder.onnx")).unwrap();
    let depth = std::fs::read(models_dir().join("depth.onnx")).unwrap();
    let synth = std::fs::read(models_dir().join("synth.onnx")).unwrap();
    assert!(matches!(
        Models::from_bytes(info, &encoder, &depth, None, &synth),
        Err(PipelineError::Info(_))
    ));
    // A graph with the wrong number of inputs (the upsampling net where G_S belongs).
    let upsample = std::fs::read(models_dir().join("upsample.onnx")).unwrap();
    assert!(matches!(
        Models::from_bytes(info, &encoder, &depth, Some(&upsample), &upsample),
        Err(PipelineError::Model { name: "synth", .. })
    ));
    // G_D takes the image and the layout depth: the encoder is no depth network.
    assert!(matches!(
        Models::from_bytes(info, &encoder, &encoder, Some(&upsample), &synth),
        Err(PipelineError::Model { name: "depth", .. })
    ));
    let wrong = ModelInfo {
        height: 64,
        upsample: false,
        ..info
    };
    assert!(matches!(
        Models::from_bytes(wrong, &encoder, &depth, None, &synth),
        Err(PipelineError::Model { .. })
    ));
    // Any 2:1 size fits; anything else does not.
    assert_eq!(
        models
            .fit_image(&FeatureMap::zeros(3, 100, 200).unwrap())
            .unwrap()
            .height(),
        128
    );
    assert!(matches!(
        models.fit_image(&FeatureMap::zeros(3, 100, 300).unwrap()),
        Err(PipelineError::Input(_))
    ));
    let big = image_io::read_panorama(&pnvs_tests::fixture("bedroom.png")).unwrap();
    assert_eq!(models.fit_image(&big).unwrap().height(), 128);
}

#[test]
fn the_scene_composites_the_splat_and_the_learned_view_at_full_resolution() {
    use pnvs_core::resample as resize;
    use pnvs_pipeline::{Scene, SceneLayout};
    let models = models();
    let bedroom = image_io::read_panorama(&pnvs_tests::fixture("bedroom.png")).unwrap();
    // 1000×500: not a multiple of the networks' size.
    let image = resize::fit(&bedroom, 500).unwrap();
    let height = CameraHeight::new(1.6).unwrap();
    let scene = Scene::new(&models, &image, SceneLayout::Estimated, height).unwrap();
    assert_eq!(
        (scene.source().width(), scene.source().height()),
        (1000, 500)
    );
    let t = DVec3::new(0.0, 0.8, 0.0);
    let view = scene.view(&models, t).unwrap();
    let c = &view.composite;
    assert_eq!((c.image.width(), c.image.height()), (1000, 500));
    let plane = 1000 * 500;
    let mut learned = FeatureMap::zeros(3, 500, 1000).unwrap();
    resize::upsample_bilinear(view.learned.image.view(), learned.view_mut()).unwrap();
    let (mut inner, mut holes) = (0, 0);
    for k in 0..plane {
        for ch in 0..3 {
            let (out, geo, net) = (
                c.image.as_slice()[ch * plane + k],
                c.geometry.as_slice()[ch * plane + k],
                learned.as_slice()[ch * plane + k],
            );
            if c.holes[k] {
                // Holes are the learned view alone.
                assert_eq!(c.alpha[k], 0.0);
                assert!((out - net.clamp(0.0, 1.0)).abs() < 1e-6);
            }
            // Everywhere the blend is the one its weight says.
            let a = c.alpha[k];
            assert!((out - (a * geo + (1.0 - a) * net).clamp(0.0, 1.0)).abs() < 1e-5);
        }
        holes += usize::from(c.holes[k]);
        // Covered, outside the feather: at least the least share of the splat.
        inner += usize::from(c.alpha[k] >= pnvs_pipeline::scene::LEAST_SPLAT_SHARE);
    }
    // A 0.8 m move forward opens holes, and the splat has its share of most of the view.
    assert!(
        holes > plane / 200 && inner > plane / 2,
        "{holes} holes, {inner} inner"
    );
    // The blend has no hard edge: α changes by at most a step of the feather per pixel.
    for j in 0..500 {
        for i in 0..1000 {
            let (a, b) = (c.alpha[j * 1000 + i], c.alpha[j * 1000 + (i + 1) % 1000]);
            if !c.holes[j * 1000 + i] && !c.holes[j * 1000 + (i + 1) % 1000] {
                assert!((a - b).abs() <= 0.5, "α jumps {a} → {b} at ({i}, {j})");
            }
        }
    }
    // The preview at the source position is the source itself, nearly.
    let preview = scene.preview(DVec3::ZERO).unwrap();
    let source = resize::fit(&image, pnvs_pipeline::scene::PREVIEW_HEIGHT).unwrap();
    assert!(metrics::psnr(source.view(), preview.image.view()).unwrap() > 30.0);
    // A move out of the estimated room is an error with the room's extent.
    let e = scene.view(&models, DVec3::new(5.0, 0.0, 0.0)).unwrap_err();
    assert!(matches!(e, PipelineError::LeavesRoom { .. }), "{e}");
    assert!(e.to_string().contains("x from "), "{e}");
}

/// The real bedroom at 256 rows, with the camera height of its layout file.
fn small_bedroom() -> (FeatureMap, CameraHeight) {
    let bedroom = image_io::read_panorama(&pnvs_tests::fixture("bedroom.png")).unwrap();
    let image = pnvs_core::resample::fit(&bedroom, 256).unwrap();
    (image, CameraHeight::new(1.6).unwrap())
}

/// Asserts that two learned views (with their composites) and two previews are the same bit
/// for bit.
fn assert_same_views(a: (&View, &Preview), b: (&View, &Preview)) {
    let bits = |m: &FeatureMap| m.as_slice().iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&a.0.learned.image), bits(&b.0.learned.image));
    assert_eq!(bits(&a.0.composite.image), bits(&b.0.composite.image));
    assert_eq!(a.0.composite.depth, b.0.composite.depth);
    assert_eq!(bits(&a.1.image), bits(&b.1.image));
}

#[test]
fn one_two_and_four_threads_give_the_same_scene_bit_for_bit() {
    use pnvs_pipeline::{Scene, SceneLayout};
    // The networks, the splat and the fill split their work over the current rayon pool only at
    // row and panel boundaries, so no sum changes order with the number of threads.
    let models = models();
    let (image, height) = small_bedroom();
    let on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let scene = Scene::new(&models, &image, SceneLayout::Estimated, height).unwrap();
            let view = scene.view(&models, DVec3::new(0.3, 0.5, 0.0)).unwrap();
            let preview = scene.preview(DVec3::new(0.3, 0.5, 0.0)).unwrap();
            (scene.points().to_vec(), view, preview)
        })
    };
    let (room1, view1, preview1) = on(1);
    // Two threads run each network on one of them, four split the networks' products too.
    for threads in [2, 4] {
        let (room, view, preview) = on(threads);
        assert_eq!(room1, room);
        assert_same_views((&view1, &preview1), (&view, &preview));
    }
}

#[test]
fn a_scene_opens_and_corrects_its_room_as_the_steps_one_by_one_do() {
    use pnvs_pipeline::{Scene, SceneLayout};
    // A scene runs `upsample.onnx` beside the room and G_D, and keeps its features when the
    // room changes: the views must be those of the plain sequence of steps, bit for bit.
    let models = models();
    let (image, height) = small_bedroom();
    let t = DVec3::new(0.3, 0.5, 0.0);
    let same = |a: &Scene, b: &Scene| {
        assert_eq!(a.points(), b.points());
        let (va, vb) = (a.view(&models, t).unwrap(), b.view(&models, t).unwrap());
        let (pa, pb) = (a.preview(t).unwrap(), b.preview(t).unwrap());
        assert_same_views((&va, &pa), (&vb, &pb));
    };
    let mut opened = Scene::new(&models, &image, SceneLayout::Estimated, height).unwrap();
    let estimate = models.estimate(&image, height).unwrap();
    same(
        &opened,
        &Scene::from_estimate(&models, &image, estimate, height).unwrap(),
    );
    // The room widened by moving its first corner's column 8 px: set on the open scene, and
    // given to a new one.
    let estimated = opened.points().to_vec();
    let mut points = estimated.clone();
    points[0].x -= 8.0;
    points[1].x -= 8.0;
    let before = opened.view(&models, t).unwrap();
    opened.set_points(&models, &points).unwrap();
    assert_ne!(
        before.composite.depth,
        opened.view(&models, t).unwrap().composite.depth,
        "the corrected room changes the depth"
    );
    let given = Scene::new(&models, &image, SceneLayout::Points(&points), height).unwrap();
    same(&opened, &given);
    assert!(opened.fitted().is_none() && given.fitted().is_none());
    // The correction undone: the estimate again, G_D reading it as the estimate.
    opened.set_points(&models, &estimated).unwrap();
    let fresh = Scene::new(&models, &image, SceneLayout::Estimated, height).unwrap();
    same(&opened, &fresh);
    assert!(opened.fitted().is_some());
}

/// The share of a given room's growth G_D must follow on each committed sample and on average.
/// A G_D that reads the room's trust measured 62–102 % (mean 83 %); one that reads every room as
/// an estimate, as the shipped one does, 7–39 % (models/MODEL_CARD.md, "Known limits").
fn given_follows(info: &ModelInfo) -> (f64, f64) {
    if info.room_trust {
        (0.5, 0.7)
    } else {
        (0.05, 0.25)
    }
}

#[test]
fn the_depth_follows_a_given_room() {
    let models = models();
    let (least, least_mean) = given_follows(&models.info());
    let mut followed = Vec::new();
    for s in samples() {
        let room = room_of(&s);
        let encoded = models
            .encode(&models.fit_image(&s.source).unwrap())
            .unwrap();
        // The same room 30 % larger around the camera, as a person's correction would give it:
        // G_D's walls move out with it.
        let larger: Vec<DVec2> = room.corners().iter().map(|&p| p * 1.3).collect();
        let larger = Room::new(&larger, room.floor_z(), room.ceiling_z()).unwrap();
        let mean_ratio = |b: &FeatureMap, a: &FeatureMap| -> f64 {
            b.as_slice()
                .iter()
                .zip(a.as_slice())
                .map(|(&b, &a)| f64::from(b / a))
                .sum::<f64>()
                / a.as_slice().len() as f64
        };
        // The prior itself grows by less than 1.3 on average (floor and ceiling near the nadir
        // and zenith do not move).
        let prior = mean_ratio(
            &models.layout_depth(Some(&larger)).unwrap(),
            &models.layout_depth(Some(&room)).unwrap(),
        );
        assert!(prior > 1.05, "{}: the prior grows by {prior:.3}", s.name);
        let follows = |trust: RoomTrust| {
            let depth = models.estimate_depth(&encoded, Some(&room), trust).unwrap();
            let moved = models
                .estimate_depth(&encoded, Some(&larger), trust)
                .unwrap();
            (mean_ratio(&moved, &depth) - 1.0) / (prior - 1.0)
        };
        let (given, estimated) = (follows(RoomTrust::Given), follows(RoomTrust::Estimated));
        eprintln!(
            "{}: G_D follows {:.1} % of the prior's growth given, {:.1} % estimated",
            s.name,
            100.0 * given,
            100.0 * estimated
        );
        // Given, the room is followed; estimated, G_D (trained to correct rooms that are off)
        // trusts the image where the two disagree: where the free floor is seen to end, which a
        // room does not move (models/MODEL_CARD.md, "Known limits").
        assert!(
            given > least,
            "{}: a given room followed {:.1} %",
            s.name,
            100.0 * given
        );
        if models.info().room_trust {
            assert!(given > estimated, "{}", s.name);
        }
        followed.push(given);
        // Over the true room G_D is far closer to the rendered depth than over no room.
        let depth = models
            .estimate_depth(&encoded, Some(&room), RoomTrust::Given)
            .unwrap();
        let truth = pnvs_core::resample::fit_depth(
            &FeatureMap::from_vec(
                s.source_depth.clone(),
                1,
                s.source.height(),
                s.source.width(),
            )
            .unwrap(),
            models.info().height,
        )
        .unwrap();
        let abs_rel = |d: &FeatureMap| {
            let pairs: Vec<(f32, f32)> = d
                .as_slice()
                .iter()
                .zip(truth.as_slice())
                .filter(|&(_, &g)| g > 0.0)
                .map(|(&p, &g)| (p, g))
                .collect();
            pairs
                .iter()
                .map(|&(p, g)| f64::from((p - g).abs() / g))
                .sum::<f64>()
                / pairs.len() as f64
        };
        let flat = models
            .estimate_depth(&encoded, None, RoomTrust::Estimated)
            .unwrap();
        assert!(
            abs_rel(&depth) < 0.5 * abs_rel(&flat),
            "{}: AbsRel {:.3} over the room, {:.3} over none",
            s.name,
            abs_rel(&depth),
            abs_rel(&flat)
        );
    }
    let mean = followed.iter().sum::<f64>() / followed.len() as f64;
    assert!(
        mean > least_mean,
        "G_D follows {:.0} % of a given room's growth on average",
        100.0 * mean
    );
}

#[test]
fn the_depth_of_a_mirrored_panorama_is_the_mirrored_depth() {
    use pnvs_pipeline::pipeline::mirrored;
    // G_D's estimate is the mean of its reading of the panorama and of its mirror image, so it
    // commutes with the mirror whatever G_D learned; one reading alone does not (G_D was trained
    // on mirrored rooms, and on this sample one reading differs from the other by up to 40 %).
    let models = models();
    let s = &samples()[0];
    let room = room_of(s);
    let encoded = models
        .encode(&models.fit_image(&s.source).unwrap())
        .unwrap();
    let mirror = Encoded {
        image: mirrored(&encoded.image),
        features: mirrored(&encoded.features),
        boundary: mirrored(&encoded.boundary),
        corner: mirrored(&encoded.corner),
        free_floor: encoded.free_floor.as_ref().map(mirrored),
    };
    let corners: Vec<DVec2> = room
        .corners()
        .iter()
        .rev()
        .map(|p| DVec2::new(-p.x, p.y))
        .collect();
    let mirror_room = Room::new(&corners, room.floor_z(), room.ceiling_z()).unwrap();
    for trust in [RoomTrust::Estimated, RoomTrust::Given] {
        let depth = models.estimate_depth(&encoded, Some(&room), trust).unwrap();
        let back = mirrored(
            &models
                .estimate_depth(&mirror, Some(&mirror_room), trust)
                .unwrap(),
        );
        let worst = depth
            .as_slice()
            .iter()
            .zip(back.as_slice())
            .map(|(&a, &b)| (a - b).abs() / a)
            .fold(0.0f32, f32::max);
        assert!(worst < 1e-4, "{trust:?}: relative difference up to {worst}");
    }
}

#[test]
fn the_fills_over_estimated_depths_score_below_the_true_depth_and_differ() {
    use pnvs_tools::eval::{self, EvalSpec, Method};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/pnvs/hard");
    let methods = vec![
        Method::GeometryFill,
        Method::LayoutFill,
        Method::DepthFill,
        Method::GeometryFillFull,
        Method::DepthFillFull,
    ];
    let spec = EvalSpec {
        data: vec![dir],
        split: "train".into(),
        methods: methods.clone(),
        axes: Axes::IDENTITY,
        strict: true,
        limit: None,
        downsample: 1,
        settings: pnvs_tools::warp::WarpSettings::default(),
        models: Some(std::sync::Arc::new(models())),
        tag: String::new(),
        depth_oracle: None,
    };
    let (scores, bad) = eval::run(&spec, 2).unwrap();
    assert!(bad.is_empty());
    let of = |m: Method| -> Vec<f64> {
        scores
            .iter()
            .filter(|s| s.method == m.name())
            .map(|s| s.psnr)
            .collect()
    };
    let (truth, layout, depth) = (
        of(Method::GeometryFill),
        of(Method::LayoutFill),
        of(Method::DepthFill),
    );
    let (truth_full, depth_full) = (of(Method::GeometryFillFull), of(Method::DepthFillFull));
    assert_eq!((layout.len(), depth.len()), (truth.len(), truth.len()));
    assert_eq!(depth_full.len(), truth.len());
    for k in 0..truth.len() {
        // G_D puts furniture in front of the walls: a different view from the bare layout's.
        assert!(
            (layout[k] - depth[k]).abs() > 1e-3,
            "target {k}: {} dB both",
            layout[k]
        );
        assert!(truth[k] > layout[k].max(depth[k]), "target {k}");
        assert!(layout[k].min(depth[k]) > 15.0, "target {k}");
        // The composite's splat of G_D's depth, at full resolution: below the true depth's, and
        // not the same view as the splat at the evaluation size.
        assert!(
            truth_full[k] > depth_full[k] && depth_full[k] > 15.0,
            "target {k}"
        );
        assert!((depth_full[k] - depth[k]).abs() > 1e-3, "target {k}");
    }
}

#[test]
fn the_depth_oracle_closes_the_gap_to_the_true_depth_in_order() {
    use pnvs_tools::eval::{self, EvalSpec, Method};
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/pnvs/hard");
    let models = std::sync::Arc::new(models());
    let mean_psnr = |oracle: Option<f64>| {
        let spec = EvalSpec {
            data: vec![dir.clone()],
            split: "train".into(),
            methods: vec![Method::DepthFill],
            axes: Axes::IDENTITY,
            strict: true,
            limit: None,
            downsample: 1,
            settings: pnvs_tools::warp::WarpSettings::default(),
            models: Some(models.clone()),
            tag: String::new(),
            depth_oracle: oracle,
        };
        let (scores, bad) = eval::run(&spec, 2).unwrap();
        assert!(bad.is_empty());
        let label = spec.label(Method::DepthFill);
        assert!(scores.iter().all(|s| s.method == label), "{label}");
        scores.iter().map(|s| s.psnr).sum::<f64>() / scores.len() as f64
    };
    let (plain, worst, all) = (mean_psnr(None), mean_psnr(Some(0.05)), mean_psnr(Some(1.0)));
    eprintln!("depth-fill {plain:.2} dB, oracle 5 % {worst:.2}, oracle 100 % {all:.2}");
    // The worst twentieth of G_D's readings alone is worth a good part of the whole gap.
    assert!(
        plain < worst && worst < all && worst - plain > 0.2 * (all - plain),
        "{plain} {worst} {all}"
    );
}

#[test]
fn a_depth_oracle_fraction_outside_zero_to_one_is_refused() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/pnvs/hard");
    let mut sample = pnvs_tools::samples::read_sample(&dir, "scene_00002_405450", 0).unwrap();
    sample.downsample(4).unwrap();
    let mut depth = pnvs_core::FeatureMap::zeros(1, 32, 64).unwrap();
    for bad in [0.0, -0.5, 1.5, f64::NAN] {
        assert!(
            pnvs_tools::eval::depth_oracle(&mut depth, &sample, bad).is_err(),
            "{bad}"
        );
    }
    let mut square = pnvs_core::FeatureMap::zeros(1, 32, 32).unwrap();
    assert!(pnvs_tools::eval::depth_oracle(&mut square, &sample, 0.5).is_err());
    pnvs_tools::eval::depth_oracle(&mut depth, &sample, 0.25).unwrap();
    // A zero map is wrong everywhere by the same relative error: a quarter of it is replaced.
    let replaced = depth.as_slice().iter().filter(|&&d| d > 0.0).count();
    assert_eq!(replaced, depth.as_slice().len() / 4);
}

#[test]
fn each_reading_of_the_layout_fits_the_room_in_the_panorama_frame() {
    // The mirrored and turned readings are brought back to the panorama's frame before their
    // fit: each fits the sample's room about as well as the encoder's own reading (a view left
    // mirrored or turned would put its walls elsewhere), and the consensus is one of them.
    let models = models();
    let s = &samples()[0];
    let truth = room_of(s);
    let height = CameraHeight::new(s.camera_height()).unwrap();
    let encoded = models.encode(&s.source).unwrap();
    let mut rooms = vec![
        pnvs_core::fit_layout(
            encoded.boundary.view(),
            encoded.corner.view(),
            height,
            pnvs_core::FitOptions::default(),
        )
        .unwrap()
        .room,
    ];
    for (b, c) in &models.layout_views(&encoded).unwrap() {
        assert_ne!(b.as_slice(), encoded.boundary.as_slice());
        let fit = pnvs_core::fit_layout(b.view(), c.view(), height, Default::default()).unwrap();
        rooms.push(fit.room);
    }
    for room in &rooms {
        let iou = pnvs_core::layout_metrics::layout_iou(&truth, room, 256)
            .unwrap()
            .1;
        assert!(iou > 0.8, "{iou}");
    }
    let fit = models.fit_room(&encoded, height).unwrap();
    assert!(fit.agreement.unwrap() > 0.8, "{fit:?}");
    assert!(rooms.iter().any(|r| r.corners() == fit.room.corners()));
}
