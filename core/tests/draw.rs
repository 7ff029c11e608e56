//! Boundary and corner maps: exact positions, no gaps, seam wrap, occlusion.

mod common;

use common::scene;
use pnvs_core::{
    Buffer, DVec2, DVec3, Equirect, Error, FeatureMap, ProjectedCorner, Room, Sigma,
    draw_boundaries, draw_corners,
};
use proptest::prelude::*;

const H: usize = 64;
const W: usize = 128;

fn maps(room: &Room, sigma: f64) -> (FeatureMap, FeatureMap) {
    let mut b = FeatureMap::zeros(3, H, W).unwrap();
    let mut c = FeatureMap::zeros(1, H, W).unwrap();
    draw_boundaries(room, b.view_mut(), Sigma::new(sigma).unwrap()).unwrap();
    draw_corners(room, c.view_mut(), Sigma::new(sigma).unwrap()).unwrap();
    (b, c)
}

fn rotated(room: &Room, angle: f64) -> Room {
    // Rotating the room by −angle about z turns longitude φ into φ + angle.
    let r = DVec2::from_angle(-angle);
    let corners: Vec<DVec2> = room.corners().iter().map(|&p| r.rotate(p)).collect();
    Room::new(&corners, room.floor_z(), room.ceiling_z()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Values lie in [0, 1]; every column carries the ceiling and floor curves (no gaps), and the
    /// curve's brightest pixel is where the exact per-column layout puts the boundary.
    #[test]
    fn curves_are_exact_and_gapless(scene in scene(), sigma in 0.6f64..3.0) {
        let room = scene.room();
        let (b, c) = maps(&room, sigma);
        prop_assert!(b.as_slice().iter().chain(c.as_slice()).all(|&x| (0.0..=1.0).contains(&x)));
        let grid = Equirect::new(W as u32, H as u32).unwrap();
        let floor_of_gap = (-0.5 / (2.0 * sigma * sigma)).exp() as f32 - 1e-6;
        for i in 0..W {
            let layout = room.column(grid, i as u32).unwrap();
            for (channel, v) in [(1, layout.ceiling_v), (2, layout.floor_v)] {
                let plane = b.view().plane(channel).unwrap();
                let (best_j, best) = (0..H).map(|j| (j, plane[j * W + i])).fold((0, 0.0f32), |a, x| if x.1 > a.1 { x } else { a });
                prop_assert!(best >= floor_of_gap, "column {i} channel {channel}: max {best}");
                // Where the curve is not steep, the brightest pixel is the one the curve crosses.
                let steep = [-1.0, 1.0].iter().any(|di: &f64| {
                    let k = (i as f64 + di).rem_euclid(W as f64) as u32;
                    let other = room.column(grid, k).unwrap();
                    let v2 = if channel == 1 { other.ceiling_v } else { other.floor_v };
                    (v2 - v).abs() > 0.25 || other.hit.wall != layout.hit.wall
                });
                if !steep {
                    prop_assert!((best_j as f64 + 0.5 - v).abs() <= 0.75, "column {i} channel {channel}: row {best_j} for v = {v}");
                }
            }
        }
    }

    /// Turning the room by whole columns rolls the maps: the seam is invisible.
    #[test]
    fn maps_roll_with_the_room(scene in scene(), shift in 1usize..W) {
        let room = scene.room();
        let (b, c) = maps(&room, 1.5);
        let angle = shift as f64 / W as f64 * std::f64::consts::TAU;
        let (b2, c2) = maps(&rotated(&room, angle), 1.5);
        for (map, turned) in [(&b, &b2), (&c, &c2)] {
            for (plane, plane2) in map.as_slice().chunks(H * W).zip(turned.as_slice().chunks(H * W)) {
                for j in 0..H {
                    for i in 0..W {
                        let a = plane[j * W + i];
                        let r = plane2[j * W + (i + shift) % W];
                        prop_assert!((a - r).abs() <= 2e-3, "({i}, {j}) shift {shift}: {a} vs {r}");
                    }
                }
            }
        }
    }

    /// Visible corners are peaks of C; hidden corners leave C dark.
    #[test]
    fn corner_map_marks_visible_corners_only(scene in scene()) {
        let room = scene.room();
        let grid = Equirect::new(W as u32, H as u32).unwrap();
        let (_, c) = maps(&room, 1.0);
        let mut corners = vec![ProjectedCorner::default(); room.corners().len()];
        room.project_corners(grid, &mut corners).unwrap();
        let value = |p: DVec2| c.as_slice()[(p.y.floor() as usize).min(H - 1) * W + (p.x.floor() as usize) % W];
        for (k, p) in corners.iter().enumerate() {
            if p.visible {
                prop_assert!(value(p.ceiling) > 0.6 && value(p.floor) > 0.6, "visible corner {k}");
            } else {
                // Far from every visible corner, a hidden corner's pixel stays dark.
                let isolated = corners.iter().filter(|q| q.visible).all(|q| {
                    let du = common::column_distance(q.floor.x, p.floor.x, W as f64);
                    du > 6.0 || ((q.floor.y - p.floor.y).abs() > 6.0 && (q.ceiling.y - p.ceiling.y).abs() > 6.0)
                });
                if isolated {
                    prop_assert!(value(p.floor) < 0.01, "hidden corner {k}: {}", value(p.floor));
                }
            }
        }
    }
}

#[test]
fn camera_next_to_a_wall_draws_steep_curves_without_gaps() {
    let square = [
        DVec2::new(-0.05, -2.0),
        DVec2::new(3.0, -2.0),
        DVec2::new(3.0, 2.0),
        DVec2::new(-0.05, 2.0),
    ];
    let room = Room::new(&square, -1.6, 1.2).unwrap();
    let (b, _) = maps(&room, 1.0);
    let threshold = (-0.5f64 / 2.0).exp() as f32 - 1e-6;
    for channel in [1, 2] {
        let plane = b.view().plane(channel).unwrap();
        for i in 0..W {
            let best = (0..H).map(|j| plane[j * W + i]).fold(0.0f32, f32::max);
            assert!(best >= threshold, "column {i} channel {channel}: {best}");
        }
    }
    let moved = room.moved(DVec3::new(1.0, 0.0, 0.0)).unwrap();
    assert_eq!(moved.corners()[0].x, -1.05);
}

#[test]
fn wrong_buffers_are_refused() {
    let square = [
        DVec2::new(-1.0, -1.0),
        DVec2::new(1.0, -1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(-1.0, 1.0),
    ];
    let room = Room::new(&square, -1.6, 1.2).unwrap();
    let mut two = FeatureMap::zeros(2, 8, 16).unwrap();
    let channels = |buffer, expected| Error::Channels {
        buffer,
        expected,
        actual: 2,
    };
    assert_eq!(
        draw_boundaries(&room, two.view_mut(), Sigma::default()),
        Err(channels(Buffer::BoundaryMap, 3))
    );
    assert_eq!(
        draw_corners(&room, two.view_mut(), Sigma::default()),
        Err(channels(Buffer::CornerMap, 1))
    );
    let mut odd = FeatureMap::zeros(3, 8, 17).unwrap();
    assert_eq!(
        draw_boundaries(&room, odd.view_mut(), Sigma::default()),
        Err(Error::Grid {
            width: 17,
            height: 8
        })
    );
}
