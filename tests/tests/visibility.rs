//! Which target pixels the source sees (`Sample::seen`, the split of `pnvs eval`'s errors): the
//! source has the colours of what it marks seen and not of the rest, and an unmoved camera sees
//! everything.

use std::path::PathBuf;

use pnvs_core::splat::{FILL_TOLERANCE, fill_from_source};
use pnvs_core::{DVec2, DVec3, FeatureMap, Warp};
use pnvs_formats::dataset::Axes;
use pnvs_tools::samples;
use pnvs_tools::{eval::SplitError, files};

fn hard_samples() -> Vec<samples::Sample> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/pnvs/hard");
    files::read_split(&dir, "train")
        .unwrap()
        .into_iter()
        .chain(files::read_split(&dir, "val").unwrap())
        .map(|e| samples::read_sample(&dir, &e.source(), e.index).unwrap())
        .collect()
}

#[test]
fn the_source_has_the_colours_of_what_it_sees() {
    let axes = Axes::IDENTITY;
    let mut checked = 0;
    for sample in hard_samples() {
        let seen = sample
            .seen(&axes)
            .unwrap()
            .expect("the set has target depth");
        let unseen: Vec<usize> = (0..seen.len()).filter(|&k| !seen[k]).collect();
        // 1–2 m moves reveal part of the room.
        assert!(
            unseen.len() * 200 > seen.len(),
            "{}: {} unseen",
            sample.name,
            unseen.len()
        );
        let (w, h) = (sample.target.width(), sample.target.height());
        // The source's colour where a seen pixel's point lands is the target's; where an unseen
        // one's lands, it is another surface's.
        let back = Warp::new(
            sample.source.grid().unwrap(),
            sample.target.grid().unwrap(),
            -sample.translation(&axes),
        )
        .unwrap();
        let target_depth = sample.target_depth.as_ref().unwrap();
        let plane = w * h;
        let (mut error, mut count) = ([0.0f64; 2], [0usize; 2]);
        for k in 0..plane {
            let centre = DVec2::new((k % w) as f64 + 0.5, (k / w) as f64 + 0.5);
            let Some(hit) = back.map(centre, f64::from(target_depth[k])) else {
                continue;
            };
            let i = (hit.uv.x as usize).min(w - 1);
            let j = (hit.uv.y as usize).min(h - 1);
            let e: f32 = (0..3)
                .map(|c| {
                    (sample.source.as_slice()[c * plane + j * w + i]
                        - sample.target.as_slice()[c * plane + k])
                        .abs()
                })
                .sum();
            let g = usize::from(!seen[k]);
            error[g] += f64::from(e) / 3.0;
            count[g] += 1;
        }
        let (seen_error, unseen_error) = (error[0] / count[0] as f64, error[1] / count[1] as f64);
        assert!(
            seen_error < 0.03 && unseen_error > 4.0 * seen_error,
            "{}: colour error {seen_error} where seen, {unseen_error} where not",
            sample.name
        );
        checked += 1;
    }
    assert!(checked >= 3);
}

#[test]
fn an_unmoved_camera_sees_everything_and_its_error_splits_exactly() {
    let mut sample = hard_samples().swap_remove(0);
    sample.target_camera = sample.source_camera;
    sample.target_depth = Some(sample.source_depth.clone());
    let seen = sample.seen(&Axes::IDENTITY).unwrap().unwrap();
    let valid = sample.source_depth.iter().filter(|&&d| d > 0.0).count();
    assert_eq!(seen.iter().filter(|&&s| s).count(), valid);

    // The split error of a view adds up to its whole squared error.
    let plane = sample.target.plane_len();
    let grey = FeatureMap::from_vec(
        vec![0.5; 3 * plane],
        3,
        sample.target.height(),
        sample.target.width(),
    )
    .unwrap();
    let half: Vec<bool> = (0..plane).map(|k| k % 2 == 0).collect();
    let split = SplitError::of(&grey, &sample.target, &half).unwrap();
    let whole: f64 = sample
        .target
        .as_slice()
        .iter()
        .map(|&x| (f64::from(x) - 0.5).powi(2))
        .sum::<f64>()
        / 3.0;
    assert!((split.seen + split.unseen - whole).abs() <= 1e-9 * whole);
    assert_eq!(
        (split.seen_pixels, split.unseen_pixels),
        (plane.div_ceil(2), plane / 2)
    );
    assert!(SplitError::of(&grey, &sample.target, &half[1..]).is_err());
}

#[test]
fn looking_back_along_the_true_surface_gives_the_target_where_the_source_sees() {
    let axes = Axes::IDENTITY;
    let mut checked = 0;
    for sample in hard_samples() {
        let seen = sample.seen(&axes).unwrap().unwrap();
        let target_depth = sample.target_depth.as_ref().unwrap();
        let (w, h) = (sample.target.width(), sample.target.height());
        let plane = w * h;
        let mut image = FeatureMap::zeros(3, h, w).unwrap();
        let mut holes = vec![true; plane];
        let filled = fill_from_source(
            sample.source.view(),
            &sample.source_depth,
            target_depth,
            sample.translation(&axes),
            FILL_TOLERANCE,
            image.view_mut(),
            &mut holes,
        )
        .unwrap();
        assert_eq!(filled, holes.iter().filter(|&&x| !x).count());
        // What the evaluation calls seen is filled (its tolerance is the stricter one) ...
        let seen_filled = (0..plane).filter(|&k| seen[k] && !holes[k]).count();
        let seen_count = seen.iter().filter(|&&s| s).count();
        assert!(
            seen_filled * 100 >= seen_count * 99,
            "{}: {seen_filled} of {seen_count}",
            sample.name
        );
        // ... with the target's colours, and most of what it calls unseen stays a hole.
        let unseen_count = plane - seen_count;
        let unseen_filled = (0..plane).filter(|&k| !seen[k] && !holes[k]).count();
        assert!(
            unseen_filled * 2 < unseen_count,
            "{}: {unseen_filled} of {unseen_count}",
            sample.name
        );
        let mut error = 0.0f64;
        for k in (0..plane).filter(|&k| !holes[k]) {
            for c in 0..3 {
                let d = image.as_slice()[c * plane + k] - sample.target.as_slice()[c * plane + k];
                error += f64::from(d * d);
            }
        }
        let psnr = -10.0 * (error / (3 * filled) as f64).log10();
        assert!(
            psnr > 24.0,
            "{}: {psnr:.2} dB over the filled pixels",
            sample.name
        );
        checked += 1;
    }
    assert!(checked >= 3);
}

#[test]
fn looking_back_refuses_what_does_not_fit() {
    let sample = hard_samples().swap_remove(0);
    let (w, h) = (sample.target.width(), sample.target.height());
    let depth = &sample.source_depth;
    let t = sample.translation(&Axes::IDENTITY);
    let run = |image: &mut FeatureMap, surface: &[f32], holes: &mut [bool], t, tolerance| {
        fill_from_source(
            sample.source.view(),
            depth,
            surface,
            t,
            tolerance,
            image.view_mut(),
            holes,
        )
    };
    let mut image = FeatureMap::zeros(3, h, w).unwrap();
    let mut holes = vec![true; w * h];
    assert!(run(&mut image, &depth[1..], &mut holes, t, 0.05).is_err());
    assert!(run(&mut image, depth, &mut holes[1..], t, 0.05).is_err());
    assert!(run(&mut image, depth, &mut holes, DVec3::NAN, 0.05).is_err());
    assert!(run(&mut image, depth, &mut holes, t, 1.0).is_err());
    assert!(run(&mut image, depth, &mut holes, t, -0.1).is_err());
    let mut grey = FeatureMap::zeros(1, h, w).unwrap();
    assert!(run(&mut grey, depth, &mut holes, t, 0.05).is_err());
    // Nothing was written, and pixels that are no holes are never touched.
    assert!(holes.iter().all(|&x| x) && image.as_slice().iter().all(|&x| x == 0.0));
    let mut none = vec![false; w * h];
    assert_eq!(run(&mut image, depth, &mut none, t, 0.05).unwrap(), 0);
    assert!(image.as_slice().iter().all(|&x| x == 0.0));
    // A surface the source sees nothing of (nearer readings everywhere: it lies beyond them).
    let beyond: Vec<f32> = depth.iter().map(|&d| 10.0 * d.max(1.0)).collect();
    assert_eq!(
        run(&mut image, &beyond, &mut holes, DVec3::ZERO, 0.05).unwrap(),
        0
    );
}
