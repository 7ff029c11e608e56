//! Shared generators for the property tests: rooms of known shape and cameras inside them, and
//! coordinates that hit the hard places (the seam, the poles).
#![allow(dead_code)]

use pnvs_core::{DVec2, DVec3, Room};
use proptest::prelude::*;

/// Room floor plans the tests know: Manhattan shapes in their own axis-aligned frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    Cuboid,
    L,
    T,
    U,
}

/// A generated room in world coordinates with a camera inside it.
#[derive(Clone, Debug)]
pub struct Scene {
    pub shape: Shape,
    /// Floor polygon in world coordinates, polygon order.
    pub polygon: Vec<DVec2>,
    /// Camera position in world coordinates (z = camera height above the floor).
    pub camera: DVec3,
    /// Room height, floor to ceiling.
    pub room_height: f64,
}

impl Scene {
    /// The room in the frame of its camera.
    pub fn room(&self) -> Room {
        let c = self.camera.truncate();
        let local: Vec<DVec2> = self.polygon.iter().map(|&p| p - c).collect();
        Room::new(&local, -self.camera.z, self.room_height - self.camera.z)
            .expect("generated room is valid")
    }

    /// The true 3D corners (floor, ceiling) in world coordinates.
    pub fn corners_3d(&self) -> Vec<(DVec3, DVec3)> {
        self.polygon
            .iter()
            .map(|p| (p.extend(0.0), p.extend(self.room_height)))
            .collect()
    }
}

/// Shape outlines from sizes in `[0, 1]` (scaled later), plus a rectangle inside the polygon where
/// a camera may go.
fn outline(shape: Shape, w: f64, h: f64, a: f64, b: f64) -> (Vec<DVec2>, [DVec2; 2]) {
    let p = DVec2::new;
    match shape {
        Shape::Cuboid => (
            vec![p(0.0, 0.0), p(w, 0.0), p(w, h), p(0.0, h)],
            [p(0.0, 0.0), p(w, h)],
        ),
        Shape::L => {
            let (ya, xb) = (a * h, b * w);
            (
                vec![
                    p(0.0, 0.0),
                    p(w, 0.0),
                    p(w, ya),
                    p(xb, ya),
                    p(xb, h),
                    p(0.0, h),
                ],
                [p(0.0, 0.0), p(w, ya)],
            )
        }
        Shape::T => {
            // A bar of depth `a·h` along the top, a stem of width `b·w` centred below it.
            let bar = h - a * h;
            let (x0, x1) = (0.5 * w * (1.0 - b), 0.5 * w * (1.0 + b));
            (
                vec![
                    p(x0, 0.0),
                    p(x1, 0.0),
                    p(x1, bar),
                    p(w, bar),
                    p(w, h),
                    p(0.0, h),
                    p(0.0, bar),
                    p(x0, bar),
                ],
                [p(0.0, bar), p(w, h)],
            )
        }
        Shape::U => {
            // Two arms of width `b·w/2` joined by a base of depth `a·h`.
            let (arm, base) = (0.5 * b * w, a * h);
            (
                vec![
                    p(0.0, 0.0),
                    p(w, 0.0),
                    p(w, h),
                    p(w - arm, h),
                    p(w - arm, base),
                    p(arm, base),
                    p(arm, h),
                    p(0.0, h),
                ],
                [p(0.0, 0.0), p(w, base)],
            )
        }
    }
}

pub fn shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        Just(Shape::Cuboid),
        Just(Shape::L),
        Just(Shape::T),
        Just(Shape::U)
    ]
}

/// Rooms 2.5–8 m across, 2.4–3.3 m high, rotated and oriented at random, camera 1.2–1.8 m high and
/// at least 0.3 m from the walls of the camera rectangle.
pub fn scene() -> impl Strategy<Value = Scene> {
    (
        shape(),
        2.5f64..8.0,
        2.5f64..8.0,
        0.3f64..0.7,
        0.3f64..0.7,
        0.0f64..std::f64::consts::TAU,
        any::<bool>(),
        2.4f64..3.3,
        (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
    )
        .prop_map(
            |(shape, w, h, a, b, angle, reverse, room_height, (s, t, z))| {
                let (mut polygon, [lo, hi]) = outline(shape, w, h, a, b);
                let margin = 0.3f64.min(0.25 * (hi - lo).min_element());
                let cam = DVec2::new(
                    lo.x + margin + s * (hi.x - lo.x - 2.0 * margin),
                    lo.y + margin + t * (hi.y - lo.y - 2.0 * margin),
                );
                let rot = DVec2::from_angle(angle);
                for q in &mut polygon {
                    *q = rot.rotate(*q);
                }
                if reverse {
                    polygon.reverse();
                }
                let cam = rot.rotate(cam);
                Scene {
                    shape,
                    polygon,
                    camera: cam.extend(1.2 + 0.6 * z),
                    room_height,
                }
            },
        )
}

/// A translation that keeps the camera inside the scene's room (or `None` if the sampled one
/// leaves it).
pub fn inside_translation(scene: &Scene, t: DVec3) -> Option<DVec3> {
    let room = scene.room();
    room.contains(t).then_some(t)
}

/// Continuous image columns in `[0, W)` with weight on the seam: 0, just above 0, just below W.
pub fn column(width: u32) -> impl Strategy<Value = f64> {
    let w = f64::from(width);
    prop_oneof![
        4 => 0.0..w,
        1 => Just(0.0),
        1 => Just(0.5),
        1 => Just(w - 0.5),
        1 => (1u64..1000).prop_map(move |k| w - k as f64 * w * f64::EPSILON),
        1 => (1u64..1000).prop_map(|k| k as f64 * 1e-12),
    ]
}

/// Continuous image rows strictly inside `(0, H)` with weight on the pole rows.
pub fn row(height: u32) -> impl Strategy<Value = f64> {
    let h = f64::from(height);
    prop_oneof![
        4 => (1e-9f64..1.0).prop_map(move |x| x * h),
        1 => Just(0.5),
        1 => Just(h - 0.5),
        1 => 1e-6f64..1e-3,
        1 => (1e-6f64..1e-3).prop_map(move |x| h - x),
    ]
}

/// Circular distance between two columns on a grid of width `w`.
pub fn column_distance(a: f64, b: f64, w: f64) -> f64 {
    let d = (a - b).rem_euclid(w);
    d.min(w - d)
}

/// Star-shaped rooms around the camera: 3–16 corners at jittered increasing angles and random
/// distances, so some corners hide behind others and walls cross the seam behind the camera.
pub fn star_room() -> impl Strategy<Value = Room> {
    (3usize..=16).prop_flat_map(|n| {
        (
            prop::collection::vec((-0.45f64..0.45, 0.2f64..6.0), n),
            0.1f64..2.0,
            0.1f64..2.0,
        )
            .prop_filter_map("valid star room", move |(corners, floor, ceiling)| {
                let polygon: Vec<DVec2> = corners
                    .iter()
                    .enumerate()
                    .map(|(k, &(jitter, r))| {
                        DVec2::from_angle(
                            (k as f64 + 0.5 + jitter) / n as f64 * std::f64::consts::TAU,
                        ) * r
                    })
                    .collect();
                Room::new(&polygon, -floor, ceiling).ok()
            })
    })
}
