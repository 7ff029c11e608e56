//! Layout post-processing on maps drawn from known rooms: clean and degraded.

mod common;

use pnvs_core::layout_metrics::{corner_errors, layout_iou};
use pnvs_core::{
    CameraHeight, DVec2, Equirect, FeatureMap, FitOptions, Room, Sigma, WallsFrom, draw_boundaries,
    draw_corners, fit_layout, fit_layout_views,
};
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;

const H: usize = 256;
const W: usize = 512;

/// A 5 m × 3.5 m room around the camera.
fn rectangle() -> Room {
    Room::new(
        &[
            DVec2::new(-2.0, -1.0),
            DVec2::new(3.0, -1.0),
            DVec2::new(3.0, 2.5),
            DVec2::new(-2.0, 2.5),
        ],
        -1.6,
        1.2,
    )
    .unwrap()
}

fn maps(room: &Room) -> (FeatureMap, FeatureMap) {
    let mut b = FeatureMap::zeros(3, H, W).unwrap();
    let mut c = FeatureMap::zeros(1, H, W).unwrap();
    draw_boundaries(room, b.view_mut(), Sigma::default()).unwrap();
    draw_corners(room, c.view_mut(), Sigma::default()).unwrap();
    (b, c)
}

/// A small deterministic generator for the degradations.
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
}

#[derive(Clone, Copy, Debug)]
enum Degradation {
    Clean,
    Noise,
    Blur,
    Occluders,
    /// Furniture against the walls: over a few spans of columns the floor–wall boundary is
    /// drawn where an object 0.4–0.9 m in front of the wall meets the floor, as a network that
    /// follows the furniture draws it.
    Furniture,
    /// False wall–wall peaks (0.3–1.0) in a few columns.
    FalseCorners,
    /// Bright ceiling fixtures: over a few spans of columns (a 24th to a 16th of the turn each)
    /// a ceiling–wall detection (0.7) well above the true line, which is dimmed there to 0.6, as
    /// a network draws the rim of a lamp or a smoke detector.
    CeilingSpots,
}

fn degrade(map: &mut FeatureMap, kind: Degradation, rng: &mut Lcg, room: &Room) {
    let (c, h, w) = (map.channels(), map.height(), map.width());
    let grid = Equirect::new(w as u32, h as u32).unwrap();
    match kind {
        Degradation::Clean => {}
        Degradation::Furniture if c == 3 => {
            let floor = 2 * h * w;
            for _ in 0..3 {
                let (start, span, gap) = (
                    (rng.next() * w as f32) as usize,
                    w / 16 + (rng.next() * (w / 8) as f32) as usize,
                    0.4 + 0.5 * f64::from(rng.next()),
                );
                for k in start..start + span {
                    let i = k % w;
                    let column = room.column(grid, i as u32).unwrap();
                    let rho = (column.hit.distance - gap).max(0.3);
                    let moved =
                        (0.5 - (room.floor_z() / rho).atan() / std::f64::consts::PI) * h as f64;
                    for j in 0..h {
                        let old = (j as f64 + 0.5 - column.floor_v) / 1.5;
                        let new = (j as f64 + 0.5 - moved) / 1.5;
                        let x = &mut map.as_mut_slice()[floor + j * w + i];
                        *x = (*x - (-0.5 * old * old).exp() as f32).max(0.0)
                            + (-0.5 * new * new).exp() as f32;
                    }
                }
            }
        }
        Degradation::FalseCorners if c == 1 => {
            for _ in 0..3 {
                let (i, peak) = ((rng.next() * w as f32) as usize, 0.3 + 0.7 * rng.next());
                for j in h / 4..3 * h / 4 {
                    for d in 0..3 {
                        let x = &mut map.as_mut_slice()[j * w + (i + d) % w];
                        *x = x.max(peak * [0.6, 1.0, 0.6][d]);
                    }
                }
            }
        }
        Degradation::CeilingSpots if c == 3 => {
            let ceiling = h * w;
            for _ in 0..3 {
                let (start, span) = (
                    (rng.next() * w as f32) as usize,
                    w / 24 + (rng.next() * (w / 48) as f32) as usize,
                );
                let row = (0.08 + 0.08 * rng.next()) * h as f32;
                for k in start..start + span {
                    let i = k % w;
                    for j in 0..h / 2 {
                        let x = &mut map.as_mut_slice()[ceiling + j * w + i];
                        let d = (j as f32 + 0.5 - row) / 1.5;
                        *x = (*x * 0.6).max(0.7 * (-0.5 * d * d).exp());
                    }
                }
            }
        }
        Degradation::Furniture | Degradation::FalseCorners | Degradation::CeilingSpots => {}
        Degradation::Noise => {
            for x in map.as_mut_slice() {
                *x = (*x + 0.15 * (rng.next() - 0.5) * 2.0).clamp(0.0, 1.0);
            }
        }
        Degradation::Blur => {
            // A 5-tap box blur in both directions, wrapping horizontally.
            for ch in 0..c {
                let plane: Vec<f32> = map.as_slice()[ch * h * w..(ch + 1) * h * w].to_vec();
                for j in 0..h {
                    for i in 0..w {
                        let mut s = 0.0;
                        for d in -2i64..=2 {
                            s += plane[j * w + (i as i64 + d).rem_euclid(w as i64) as usize];
                            s += plane[(j as i64 + d).clamp(0, h as i64 - 1) as usize * w + i];
                        }
                        map.as_mut_slice()[ch * h * w + j * w + i] = (s / 10.0) * 1.6;
                    }
                }
            }
        }
        Degradation::Occluders => {
            // Erase a few random blobs (furniture in front of the boundaries).
            for _ in 0..4 {
                let (ci, cj, r) = (
                    rng.next() * w as f32,
                    (0.5 + 0.4 * (rng.next() - 0.5)) * h as f32,
                    4.0 + 12.0 * rng.next(),
                );
                for j in 0..h {
                    for i in 0..w {
                        let di = ((i as f32 - ci).abs()).min(w as f32 - (i as f32 - ci).abs());
                        if di * di + (j as f32 - cj).powi(2) < r * r {
                            for ch in 0..c {
                                map.as_mut_slice()[ch * h * w + j * w + i] = 0.0;
                            }
                        }
                    }
                }
            }
        }
    }
}

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    if xs.is_empty() {
        f64::NAN
    } else {
        xs[xs.len() / 2]
    }
}

/// Runs the fit on `cases` generated scenes; returns (median corner error px, median 3D IoU,
/// fraction of fits that succeeded).
fn run(kind: Degradation, cases: usize, shift_seam: bool) -> (f64, f64, f64, f64) {
    run_with(kind, cases, shift_seam, FitOptions::default())
}

fn run_with(
    kind: Degradation,
    cases: usize,
    shift_seam: bool,
    options: FitOptions,
) -> (f64, f64, f64, f64) {
    let (mut fallbacks, mut mean_iou) = (0usize, 0.0f64);
    let grid = Equirect::new(W as u32, H as u32).unwrap();
    let mut runner = TestRunner::deterministic();
    let mut rng = Lcg(42);
    let (mut errors, mut ious, mut ious2) = (Vec::new(), Vec::new(), Vec::new());
    let mut ok = 0;
    for _ in 0..cases {
        let scene = common::scene().new_tree(&mut runner).unwrap().current();
        let mut room = scene.room();
        if shift_seam {
            // Put a corner exactly on the seam (straight behind the camera).
            let c = room.corners()[0];
            let turn = DVec2::from_angle(-(std::f64::consts::PI - c.x.atan2(c.y)));
            let rotated: Vec<DVec2> = room.corners().iter().map(|&p| turn.rotate(p)).collect();
            room = Room::new(&rotated, room.floor_z(), room.ceiling_z()).unwrap();
        }
        let (mut b, mut c) = maps(&room);
        degrade(&mut b, kind, &mut rng, &room);
        degrade(&mut c, kind, &mut rng, &room);
        let Ok(fit) = fit_layout(
            b.view(),
            c.view(),
            CameraHeight::new(scene.camera.z).unwrap(),
            options,
        ) else {
            continue;
        };
        ok += 1;
        fallbacks += usize::from(fit.cuboid_fallback);
        errors.extend(corner_errors(&room, &fit.room, grid).unwrap());
        let (iou2, iou3) = layout_iou(&room, &fit.room, 300).unwrap();
        ious.push(iou3);
        ious2.push(iou2);
        mean_iou += iou3;
        if iou3 < 0.9 && std::env::var_os("PNVS_DEBUG_FIT").is_some() {
            let visible = corner_errors(&room, &room, grid).unwrap().len() / 2;
            eprintln!(
                "    {:?}: IoU {iou3:.3}, {} corners ({visible} visible), fit {} corners",
                scene.shape,
                room.corners().len(),
                fit.room.corners().len()
            );
        }
    }
    eprintln!(
        "  {kind:?}{}: mean 3D IoU {:.4}, cuboid fallback {fallbacks}/{ok}",
        if shift_seam { " (seam)" } else { "" },
        mean_iou / ok.max(1) as f64
    );
    (
        median(errors),
        median(ious),
        median(ious2),
        ok as f64 / cases as f64,
    )
}

#[test]
fn clean_maps_give_back_the_room() {
    let (error, iou3, iou2, ok) = run(Degradation::Clean, 120, false);
    eprintln!(
        "clean: median corner error {error:.3} px, median 3D IoU {iou3:.4}, 2D IoU {iou2:.4}, {:.0}% fitted",
        100.0 * ok
    );
    assert!(ok >= 0.98, "{ok}");
    assert!(error <= 1.0, "median corner error {error} px");
    assert!(iou3 >= 0.95, "median 3D IoU {iou3}");
}

#[test]
fn a_corner_on_the_seam_changes_nothing() {
    let (error, iou3, _, ok) = run(Degradation::Clean, 60, true);
    eprintln!(
        "seam: median corner error {error:.3} px, median 3D IoU {iou3:.4}, {:.0}% fitted",
        100.0 * ok
    );
    assert!(
        ok >= 0.95 && error <= 1.0 && iou3 >= 0.95,
        "{error} {iou3} {ok}"
    );
}

#[test]
fn degraded_maps_still_fit() {
    for kind in [
        Degradation::Noise,
        Degradation::Blur,
        Degradation::Occluders,
    ] {
        let (error, iou3, iou2, ok) = run(kind, 60, false);
        eprintln!(
            "{kind:?}: median corner error {error:.3} px, median 3D IoU {iou3:.4}, 2D IoU {iou2:.4}, {:.0}% fitted",
            100.0 * ok
        );
        assert!(ok >= 0.9 && iou3 >= 0.8, "{kind:?}: {error} {iou3} {ok}");
    }
}

#[test]
fn walls_come_from_the_ceiling_where_furniture_hides_the_floor_line() {
    let floor = FitOptions {
        walls_from: WallsFrom::Floor,
        ..FitOptions::default()
    };
    let (_, from_floor, _, _) = run_with(Degradation::Furniture, 60, false, floor);
    let (error, iou3, _, ok) = run(Degradation::Furniture, 60, false);
    eprintln!(
        "furniture: median 3D IoU {iou3:.4} ({from_floor:.4} from the floor line), median corner \
         error {error:.3} px, {:.0}% fitted",
        100.0 * ok
    );
    assert!(ok >= 0.95 && iou3 >= 0.95, "{error} {iou3} {ok}");
    assert!(iou3 > from_floor + 0.01, "{iou3} against {from_floor}");
}

#[test]
fn false_corners_do_not_bend_walls() {
    let (error, iou3, _, ok) = run(Degradation::FalseCorners, 60, false);
    eprintln!(
        "false corners: median 3D IoU {iou3:.4}, median corner error {error:.3} px, {:.0}% fitted",
        100.0 * ok
    );
    assert!(
        ok >= 0.95 && iou3 >= 0.95 && error <= 1.0,
        "{error} {iou3} {ok}"
    );
}

#[test]
fn a_ceiling_fixture_is_not_taken_for_a_far_wall() {
    // Unrefined, so that the path is compared with the columns' maxima alone: the refinement
    // to the maps mends part of what the maxima get wrong.
    let unrefined = FitOptions {
        refine: false,
        ..FitOptions::default()
    };
    let per_column = FitOptions {
        boundary_jump: 0.0,
        ..unrefined
    };
    let (_, taken, _, _) = run_with(Degradation::CeilingSpots, 60, false, per_column);
    let (_, path, _, _) = run_with(Degradation::CeilingSpots, 60, false, unrefined);
    let (error, iou3, _, ok) = run(Degradation::CeilingSpots, 60, false);
    eprintln!(
        "ceiling spots: median 3D IoU {iou3:.4} ({path:.4} unrefined, {taken:.4} per column), \
         median corner error {error:.3} px, {:.0}% fitted",
        100.0 * ok
    );
    assert!(
        ok >= 0.95 && iou3 >= 0.95 && error <= 1.0,
        "{error} {iou3} {ok}"
    );
    assert!(path > taken + 0.01, "{path} against {taken}");
}

#[test]
fn a_bad_boundary_jump_is_refused() {
    let room = rectangle();
    let (b, c) = maps(&room);
    let height = CameraHeight::new(1.6).unwrap();
    for (jump, want) in [
        (
            -1.0,
            pnvs_core::Error::OutOfRange(pnvs_core::Param::BoundaryJump),
        ),
        (
            f32::NAN,
            pnvs_core::Error::NonFinite(pnvs_core::Param::BoundaryJump),
        ),
        (
            f32::INFINITY,
            pnvs_core::Error::NonFinite(pnvs_core::Param::BoundaryJump),
        ),
    ] {
        let options = FitOptions {
            boundary_jump: jump,
            ..FitOptions::default()
        };
        let got = fit_layout(b.view(), c.view(), height, options).unwrap_err();
        assert_eq!(got, want, "{jump}");
    }
}

#[test]
fn tiny_maps_give_an_error_not_a_panic() {
    // A one-row map has no floor half, and below 8 rows there are fewer than the 16 columns a
    // floor needs: errors, with any map values and with or without the path across the columns.
    // At 8 rows a flat map may give the cuboid, which must be a valid room.
    let height = CameraHeight::new(1.6).unwrap();
    for h in 1..=8 {
        for value in [0.0, 0.5, 1.0] {
            for boundary_jump in [0.0, 3.0] {
                let mut b = FeatureMap::zeros(3, h, 2 * h).unwrap();
                b.as_mut_slice().fill(value);
                let mut c = FeatureMap::zeros(1, h, 2 * h).unwrap();
                c.as_mut_slice().fill(value);
                let options = FitOptions {
                    boundary_jump,
                    min_boundary: 0.0,
                    ..FitOptions::default()
                };
                match fit_layout(b.view(), c.view(), height, options) {
                    Err(pnvs_core::Error::Fit(pnvs_core::FitFault::FloorBoundary {
                        columns,
                        ..
                    })) => assert!(h < 8 && columns <= 2 * h, "{h} rows: {columns}"),
                    Ok(fit) => assert!(
                        h == 8 && fit.room.area() > 0.0 && fit.room.ceiling_z().is_finite(),
                        "{h} rows: {fit:?}"
                    ),
                    got => panic!("{h} rows, {value}: {got:?}"),
                }
            }
        }
    }
}

#[test]
fn the_views_agree_on_the_room_most_of_them_read() {
    // Two views read an L-shaped room, one reads a notch into its long wall: the consensus is
    // the L whichever view comes first, and the notched view alone gives the notch.
    let height = CameraHeight::new(1.6).unwrap();
    let l_shape = [
        DVec2::new(-2.0, -1.5),
        DVec2::new(3.0, -1.5),
        DVec2::new(3.0, 1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(1.0, 2.5),
        DVec2::new(-2.0, 2.5),
    ];
    let notched = [
        DVec2::new(-2.0, -1.5),
        DVec2::new(3.0, -1.5),
        DVec2::new(3.0, 1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(1.0, 2.5),
        DVec2::new(-0.5, 2.5),
        DVec2::new(-0.5, 3.5),
        DVec2::new(-2.0, 3.5),
    ];
    let truth = Room::new(&l_shape, -1.6, 1.2).unwrap();
    let other = Room::new(&notched, -1.6, 1.2).unwrap();
    let (b, c) = maps(&truth);
    let (nb, nc) = maps(&other);
    let read = |views: &[(&FeatureMap, &FeatureMap)]| {
        let views: Vec<_> = views.iter().map(|(b, c)| (b.view(), c.view())).collect();
        fit_layout_views(&views, height, FitOptions::default()).unwrap()
    };
    for views in [
        [(&nb, &nc), (&b, &c), (&b, &c)],
        [(&b, &c), (&nb, &nc), (&b, &c)],
    ] {
        let fit = read(&views);
        assert_eq!(fit.room.corners().len(), 6, "{fit:?}");
        assert!(layout_iou(&truth, &fit.room, 256).unwrap().1 > 0.95);
        let agreement = fit.agreement.unwrap();
        let notch_iou = layout_iou(&truth, &other, 128).unwrap().1;
        assert!(
            agreement > notch_iou && agreement < 1.0,
            "{agreement} {notch_iou}"
        );
    }
    let alone = read(&[(&nb, &nc)]);
    assert_eq!((alone.room.corners().len(), alone.agreement), (8, None));
}

#[test]
fn views_that_do_not_fit_give_the_first_error() {
    let height = CameraHeight::new(1.6).unwrap();
    assert_eq!(
        fit_layout_views(&[], height, FitOptions::default()).unwrap_err(),
        pnvs_core::Error::Fit(pnvs_core::FitFault::NoViews)
    );
    let (b, c) = (
        FeatureMap::zeros(3, 64, 128).unwrap(),
        FeatureMap::zeros(1, 64, 128).unwrap(),
    );
    let empty = [(b.view(), c.view()), (b.view(), c.view())];
    assert_eq!(
        fit_layout_views(&empty, height, FitOptions::default()).unwrap_err(),
        fit_layout(b.view(), c.view(), height, FitOptions::default()).unwrap_err()
    );
    // One view that fits is enough; the others' failures are not errors.
    let room = rectangle();
    let (rb, rc) = maps(&room);
    let (zb, zc) = (
        FeatureMap::zeros(3, H, W).unwrap(),
        FeatureMap::zeros(1, H, W).unwrap(),
    );
    let fit = fit_layout_views(
        &[(zb.view(), zc.view()), (rb.view(), rc.view())],
        height,
        FitOptions::default(),
    )
    .unwrap();
    assert_eq!((fit.room.corners().len(), fit.agreement), (4, None));
}
