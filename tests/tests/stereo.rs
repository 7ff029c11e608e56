//! Omnidirectional stereo of a room with known depth: at the horizon the disparity between the
//! eyes is the ODS formula's, `2·asin(ipd / 2ρ)` for a wall `ρ` away, within 0.5 px; the left
//! eye sees things to the right of where the right eye does; the pair is top-bottom.

use pnvs_core::{DVec2, FeatureMap, Room};
use pnvs_pipeline::scene::{FullSource, composite_zbuffer};

#[test]
fn disparity_at_the_horizon_is_the_ods_formula() {
    let (h, w) = (512, 1024);
    // A 5 × 3 m room, the camera off-centre: walls from about 1 to 4 m away.
    let p = DVec2::new;
    let room = Room::new(
        &[p(-1.0, -1.2), p(4.0, -1.2), p(4.0, 1.8), p(-1.0, 1.8)],
        -1.5,
        1.2,
    )
    .unwrap();
    let mut depth = FeatureMap::zeros(1, h, w).unwrap();
    room.layout_depth(depth.view_mut()).unwrap();
    // Grey walls with a bright vertical line every 64 columns.
    let mut image = FeatureMap::from_vec(vec![0.2; 3 * h * w], 3, h, w).unwrap();
    let lines: Vec<usize> = (0..w).step_by(64).map(|i| i + 20).collect();
    for c in 0..3 {
        for j in 0..h {
            for &i in &lines {
                image.as_mut_slice()[c * h * w + j * w + i] = 1.0;
            }
        }
    }
    let ipd = 0.064;
    let pair = FullSource::new(&image, &depth, composite_zbuffer(true))
        .unwrap()
        .stereo(ipd)
        .unwrap();
    assert_eq!(
        (pair.channels(), pair.height(), pair.width()),
        (3, 2 * h, w)
    );
    let row = |eye: usize| -> Vec<f64> {
        // The horizon rows (h/2 − 1 and h/2) of the eye's half, channel 0.
        let at = |j: usize, i: usize| f64::from(pair.as_slice()[(eye * h + j) * w + i]);
        (0..w)
            .map(|i| 0.5 * (at(h / 2 - 1, i) + at(h / 2, i)))
            .collect()
    };
    let (left, right) = (row(0), row(1));
    // The centroid of the bright line near column `guess`, by the weight above the grey.
    let centroid = |r: &[f64], guess: f64| {
        let (mut sum, mut weight) = (0.0, 0.0);
        for d in -12i64..=12 {
            let x = guess + d as f64;
            let i = (x.floor() as i64).rem_euclid(w as i64) as usize;
            let v = (r[i] - 0.25).max(0.0);
            sum += v * (guess.floor() + d as f64 + 0.5);
            weight += v;
        }
        sum / weight
    };
    let mut worst: f64 = 0.0;
    for &i in &lines {
        let u = i as f64 + 0.5;
        let lon = (u / w as f64 - 0.5) * std::f64::consts::TAU;
        let rho = f64::from(depth.as_slice()[(h / 2) * w + i])
            * ((0.5 / h as f64) * std::f64::consts::PI).cos();
        let expected = 2.0 * (ipd / 2.0 / rho).asin() / std::f64::consts::TAU * w as f64;
        let half = expected / 2.0;
        let (l, r) = (centroid(&left, u + half), centroid(&right, u - half));
        let measured = l - r;
        assert!(
            measured > 0.0,
            "the left eye sees the line at longitude {lon:.2} further right"
        );
        worst = worst.max((measured - expected).abs());
    }
    println!(
        "ODS disparity at the horizon: worst error {worst:.3} px over {} lines",
        lines.len()
    );
    assert!(worst <= 0.5, "worst disparity error {worst} px");
}
