//! Inputs the fuzzers found that once broke an invariant, kept as tests that run on stable.

mod common;

use pnvs_core::{
    DVec2, DVec3, Equirect, Error, FeatureMap, LayoutFault, ProjectedCorner, Room, Sigma,
    VisibleSpan, draw_corners,
};
use proptest::prelude::*;

/// A huge column wrapped to NaN (inexact `x − ⌊x/m⌋·m`), so a zero distance gave a NaN point.
#[test]
fn huge_columns_wrap_exactly() {
    let g = Equirect::new(8192, 4096).unwrap();
    for u in [f64::MAX, -f64::MAX, 1e300, -1e300, 1.7976931348623157e308] {
        let p = g.uv_to_point(DVec2::new(u, 10.5), 0.0).unwrap();
        assert_eq!(p, DVec3::ZERO, "u = {u}");
        let ll = g.uv_to_lonlat(DVec2::new(u, 10.5)).unwrap();
        assert!(
            (-std::f64::consts::PI..std::f64::consts::PI).contains(&ll.lon()),
            "u = {u}: {ll:?}"
        );
    }
}

/// A rotated U-shaped room was refused as self-intersecting: its two arms' end walls lie on one
/// line, where the crossing test's orientations are rounding noise of any sign.
#[test]
fn walls_on_one_line_do_not_cross() {
    let p = DVec2::new;
    let u = [
        p(0.0, 0.0),
        p(3.1431358855529123, -5.808660182415454),
        p(6.1330367725125505, -4.190788852896325),
        p(5.661566389679614, -3.3194898255340064),
        p(3.8571202223320618, -4.295897348788369),
        p(1.656925102445023, -0.22983522109755106),
        p(3.461371269792575, 0.7465723021568115),
        p(2.989900886959638, 1.6178713295191296),
    ];
    let camera = p(1.685186373159998, -2.0576901195249317);
    let local: Vec<DVec2> = u.iter().map(|&q| q - camera).collect();
    let room = Room::new(&local, -1.2, 1.2).unwrap();
    assert_eq!(room.corners().len(), 8);
    // Still refused: two walls that do cross.
    let bow = [p(-1.0, -1.0), p(1.0, 1.0), p(1.0, -1.0), p(-1.0, 1.0)];
    assert!(matches!(
        Room::new(&bow, -1.2, 1.2),
        Err(Error::Layout(LayoutFault::SelfIntersecting { .. }))
    ));
}

/// Coordinates near 1e300 overflowed the area and the inside test; rooms are now bounded.
#[test]
fn rooms_beyond_the_extent_limit_are_refused() {
    let p = DVec2::new;
    let huge = [
        p(-2.8e300, -2.2e300),
        p(4.7e298, -2.2e300),
        p(4.7e298, 4.7e298),
        p(-5.2e299, 4.7e298),
        p(-5.2e299, 6.1e299),
        p(-2.8e300, 6.1e299),
    ];
    assert!(matches!(
        Room::new(&huge, -1e300, 1e300),
        Err(Error::Layout(LayoutFault::TooLarge))
    ));
    let small = huge.map(|q| q * 1e-300);
    assert!(Room::new(&small, -1.0, 1.0).is_ok());
}

/// On a grid narrower than the Gaussian window, a corner was drawn at the wrong periodic copy of
/// its column.
#[test]
fn corners_on_tiny_grids_light_their_own_pixel() {
    let square = [
        DVec2::new(-1.0, -1.0),
        DVec2::new(1.0, -1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(-1.0, 1.0),
    ];
    let room = Room::new(&square, -1.2, 1.2).unwrap();
    for h in [1usize, 2, 3, 5] {
        let grid = Equirect::with_height(h as u32).unwrap();
        let mut c = FeatureMap::zeros(1, h, 2 * h).unwrap();
        draw_corners(&room, c.view_mut(), Sigma::new(1.0).unwrap()).unwrap();
        let mut corners = [ProjectedCorner::default(); 4];
        room.project_corners(grid, &mut corners).unwrap();
        for p in corners {
            let i = (p.floor.x.floor() as usize).min(2 * h - 1);
            let j = (p.floor.y.floor() as usize).min(h - 1);
            let value = c.as_slice()[j * 2 * h + i];
            assert!(value >= 0.6, "{h}: corner {p:?} → {value}");
        }
    }
}

/// The star room (seen from a moved camera) in which the fuzzer found the gap.
#[test]
fn visible_spans_of_the_fuzzed_room_are_contiguous() {
    let corners = [
        (4.3245655629367965, -0.18801230716298162),
        (-0.09516540857657274, -0.19825323337937176),
        (0.5417924263123303, 0.5746508212166537),
        (1.9813140992507288, 5.495129595504582),
        (-0.4001318932558944, 5.920401890988802),
        (-2.763045765239473, 5.401962334126243),
        (-4.747695299558097, 4.018738647782943),
        (-6.051935595504582, 1.9813140992507279),
        (-6.477207890988802, -0.4001318932558954),
        (-5.958768334126243, -2.7630457652394735),
        (-4.575544647782943, -4.747695299558097),
        (-2.5381200992507256, -6.051935595504583),
        (-0.15667410674410492, -6.477207890988802),
        (2.2062397652394763, -5.958768334126241),
        (4.190889299558096, -4.575544647782943),
        (5.495129595504583, -2.538120099250726),
    ]
    .map(|(x, y)| DVec2::new(x, y));
    let room = Room::new(&corners, -2.378403, 1.821597).unwrap();
    let mut spans = [VisibleSpan::default(); 16];
    let n = room.visible_spans(&mut spans).unwrap();
    assert!(
        spans[..n].windows(2).all(|p| p[0].end == p[1].start),
        "{:?}",
        &spans[..n]
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// Merging the spans on both sides of the seam rounded (x − 2π) + 2π ≠ x, leaving a gap
    /// between two spans. They must tile the circle exactly.
    #[test]
    fn visible_spans_tile_the_circle_exactly(room in common::star_room()) {
        let mut spans = [VisibleSpan::default(); 16];
        let n = room.visible_spans(&mut spans).unwrap();
        let spans = &spans[..n];
        prop_assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&spans[0].start), "{spans:?}");
        for pair in spans.windows(2) {
            prop_assert!(pair[0].end == pair[1].start && pair[0].wall != pair[1].wall, "{spans:?}");
        }
        let total: f64 = spans.iter().map(|s| s.end - s.start).sum();
        prop_assert!((total - std::f64::consts::TAU).abs() < 1e-12, "{spans:?}");
    }
}

/// Subnormal z-buffer weights made the normalized feature leave the range of the inputs
/// (1.5806 out of features within ±π/2).
#[test]
fn subnormal_weights_do_not_distort_the_average() {
    use pnvs_core::{FeatureMapRef, SplatOptions, SplatOutput, ZBuffer, splat};
    let features = [
        0.5f32, -1.5707964, 0.5, 0.5, 0.5, 0.5, 1.5707964, 0.0, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5, 0.0,
        0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let depth = [0.0f32, 2.220446e-16, 0.0, -0.0, 0.0, 0.0, 16.61304, 0.0];
    let t = DVec3::new(4.15198, 2.220446049250313e-16, 4.34488);
    let options = SplatOptions {
        zbuffer: ZBuffer::Soft { d_max: 0.1887 },
        epsilon: 0.0,
        ..SplatOptions::default()
    };
    let mut out = FeatureMap::zeros(3, 5, 10).unwrap();
    let (mut weights, mut zbuf) = (vec![0.0; 50], vec![0.0; 50]);
    let src = FeatureMapRef::from_slice(&features, 3, 2, 4).unwrap();
    splat(
        src,
        &depth,
        t,
        SplatOutput {
            features: out.view_mut(),
            weights: &mut weights,
            depth: &mut zbuf,
        },
        options,
    )
    .unwrap();
    let max = features.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    assert!(
        out.as_slice().iter().all(|x| x.abs() <= max * (1.0 + 1e-6)),
        "{:?}",
        out.as_slice()
    );
    assert!(weights.iter().all(|&x| x == 0.0 || x >= f32::MIN_POSITIVE));
}

/// A horizontal ray through a corner slipped between its two walls by rounding and found no
/// wall at all: an infinite layout depth in this fuzzed star room.
#[test]
fn rays_through_corners_hit_a_wall() {
    let corners = [
        (0.18742430375062477, 0.0698006473006773),
        (1.0063624717762882, 1.161404204385501),
        (0.03974685095001315, 0.1960106829730396),
        (-0.08308300260037726, 0.1819263990709037),
        (-0.16825070656623628, 0.10812816349111949),
        (-0.2, 2.4492935982947065e-17),
        (-1.3382368523837034, -0.7554781780343874),
        (-0.08308300260037743, -0.1819263990709036),
        (0.028462967654656973, -0.19796428837618657),
        (0.13097214678905708, -0.15114991487085164),
        (0.1918985947228995, -0.05634651136828596),
    ]
    .map(|(x, y)| DVec2::new(x, y));
    let room = Room::new(&corners, -1.95048, 0.1).unwrap();
    let mut depth = FeatureMap::zeros(1, 11, 22).unwrap();
    room.layout_depth(depth.view_mut()).unwrap();
    assert!(
        depth.as_slice().iter().all(|x| x.is_finite() && *x > 0.0),
        "{:?}",
        depth.as_slice()
    );
}
