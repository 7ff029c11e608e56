//! The ray caster: RGB panorama (anti-aliased), distance map and exact layout for any camera.
//!
//! Each pixel averages `samples × samples` stratified rays through its area; the distance map is
//! the distance along the pixel-centre ray (DESIGN.md: Euclidean distance from the camera). Walls,
//! floor and ceiling come from pnvs-core's [`Room`] (the same exact geometry the layout maps use);
//! furniture boxes are intersected with the slab test. Shading: ambient plus point lights with
//! `1 / (1 + d²)` falloff and Lambert's cosine, a soft darkening where walls meet floor and ceiling,
//! windows emissive; linear RGB is tone-mapped and encoded as sRGB.

use std::num::NonZeroU32;

use pnvs_core::{DVec2, DVec3, Equirect, Error, FeatureMap, LonLat, ProjectedCorner, Room};

use crate::material::Rgb;
use crate::scene::{OpeningKind, Scene};

/// A rendered view.
#[derive(Clone, Debug)]
pub struct View {
    /// sRGB image, `3 × H × W`, values in `[0, 1]`.
    pub image: FeatureMap,
    /// Distance from the camera along each pixel-centre ray, metres (`H·W`).
    pub depth: Vec<f32>,
    /// Layout points in the file order (ceiling, floor per corner, polygon order).
    pub layout: Vec<DVec2>,
    /// Per corner: visible from the camera (walls only; furniture does not hide layout corners).
    pub visible: Vec<bool>,
    /// The room in the camera's frame.
    pub room: Room,
}

/// What a ray hit.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Surface {
    Floor,
    Ceiling,
    Wall(usize),
    Box { index: usize, axis: usize },
}

struct Hit {
    t: f64,
    surface: Surface,
}

/// Ray from the camera (origin of `room`'s frame) against the room's surfaces and the boxes.
fn trace(scene: &Scene, room: &Room, camera: DVec3, ll: LonLat, dir: DVec3) -> Hit {
    // Generated cameras keep 0.3 m from every wall, far from where rounding could let a ray
    // slip past all of them.
    let wall = room
        .nearest_wall(ll.lon())
        .expect("a camera well inside the room sees a wall in every direction");
    let cos_lat = ll.lat().cos();
    let mut best = Hit {
        t: if cos_lat > 0.0 {
            wall.distance / cos_lat
        } else {
            f64::INFINITY
        },
        surface: Surface::Wall(wall.wall),
    };
    if dir.z > 0.0 {
        let t = room.ceiling_z() / dir.z;
        if t < best.t {
            best = Hit {
                t,
                surface: Surface::Ceiling,
            };
        }
    } else if dir.z < 0.0 {
        let t = room.floor_z() / dir.z;
        if t < best.t {
            best = Hit {
                t,
                surface: Surface::Floor,
            };
        }
    }
    let inv = dir.recip();
    for (index, b) in scene.boxes.iter().enumerate() {
        let t0 = (b.min - camera) * inv;
        let t1 = (b.max - camera) * inv;
        let near = t0.min(t1);
        let far = t0.max(t1);
        let enter = near.max_element();
        if enter > 0.0 && enter <= far.min_element() && enter < best.t {
            let axis = if enter == near.x {
                0
            } else if enter == near.y {
                1
            } else {
                2
            };
            best = Hit {
                t: enter,
                surface: Surface::Box { index, axis },
            };
        }
    }
    best
}

/// The material of the rug under a floor point, if any.
fn rug_at(scene: &Scene, p: DVec2) -> Option<usize> {
    scene
        .rugs
        .iter()
        .find(|r| p.x >= r.min.x && p.x <= r.max.x && p.y >= r.min.y && p.y <= r.max.y)
        .map(|r| r.material)
}

/// Linear RGB radiance leaving the hit point towards the camera.
fn shade(scene: &Scene, camera: DVec3, dir: DVec3, hit: &Hit) -> Rgb {
    let p = camera + dir * hit.t;
    let n = scene.polygon.len();
    let (albedo, normal, emissive, occlusion) = match hit.surface {
        Surface::Floor => (
            scene.materials[rug_at(scene, p.truncate()).unwrap_or(scene.floor_material)]
                .albedo(p.x, p.y),
            DVec3::Z,
            false,
            1.0,
        ),
        Surface::Ceiling => (
            scene.materials[scene.ceiling_material].albedo(p.x, p.y),
            -DVec3::Z,
            false,
            1.0,
        ),
        Surface::Wall(k) => {
            let (a, b) = (scene.polygon[k], scene.polygon[(k + 1) % n]);
            let along = (b - a).normalize();
            let s = (p.truncate() - a).dot(along);
            let normal = DVec2::new(-along.y, along.x).extend(0.0);
            let edge = p.z.min(scene.height - p.z).max(0.0);
            let occlusion = 1.0 - 0.28 * (-edge / 0.12).exp();
            let opening = scene.openings.iter().find(|o| {
                o.wall == k && s >= o.s[0] && s <= o.s[1] && p.z >= o.z[0] && p.z <= o.z[1]
            });
            match opening {
                Some(o) => {
                    let (u, v) = (
                        (s - o.s[0]) / (o.s[1] - o.s[0]),
                        (p.z - o.z[0]) / (o.z[1] - o.z[0]),
                    );
                    let m = &scene.materials[o.material];
                    (
                        m.albedo(u, v),
                        normal,
                        o.kind == OpeningKind::Window && m.emissive(u, v),
                        1.0,
                    )
                }
                None if p.z < scene.baseboard => (scene.baseboard_colour, normal, false, occlusion),
                None => (
                    scene.materials[scene.wall_materials[k]].albedo(s, p.z),
                    normal,
                    false,
                    occlusion,
                ),
            }
        }
        Surface::Box { index, axis } => {
            let b = &scene.boxes[index];
            let mut normal = DVec3::ZERO;
            normal[axis] = -dir[axis].signum();
            let (s, t) = match axis {
                0 => (p.y, p.z),
                1 => (p.x, p.z),
                _ => (p.x, p.y),
            };
            // Box faces near the floor are a little darker (contact shadow).
            let occlusion = 1.0
                - 0.3
                    * (-(p.z - b.min.z).max(0.0) / 0.08).exp()
                    * f64::from(u8::from(b.min.z < 1e-6));
            (
                scene.materials[b.material].albedo(s, t),
                normal,
                false,
                occlusion,
            )
        }
    };
    if emissive {
        return albedo.map(|x| 1.6 * x);
    }
    let mut light = [scene.ambient; 3];
    for l in &scene.lights {
        let to = l.position - p;
        let d2 = to.length_squared();
        let cos = normal.dot(to) / d2.sqrt();
        if cos > 0.0 {
            let falloff = cos / (1.0 + d2);
            for (channel, intensity) in light.iter_mut().zip(l.intensity) {
                *channel += intensity * falloff;
            }
        }
    }
    [
        albedo[0] * light[0] * occlusion,
        albedo[1] * light[1] * occlusion,
        albedo[2] * light[2] * occlusion,
    ]
}

/// Tone mapping (Reinhard, exposure 1.3) and sRGB encoding of linear radiance.
fn encode(x: f64) -> f32 {
    let y = 1.3 * x / (1.0 + 0.35 * x);
    let y = y.clamp(0.0, 1.0);
    (if y <= 0.003_130_8 {
        12.92 * y
    } else {
        1.055 * y.powf(1.0 / 2.4) - 0.055
    }) as f32
}

/// Renders the scene from a camera at `camera` (world frame) onto `grid` with `samples²` rays per
/// pixel, on `threads` threads.
///
/// # Errors
/// [`Error::CameraOutsideRoom`] when the camera is not inside the room.
pub fn render(
    scene: &Scene,
    camera: DVec3,
    grid: Equirect,
    samples: NonZeroU32,
    threads: usize,
) -> Result<View, Error> {
    let samples = samples.get();
    let room = scene.room_from(camera)?;
    let (w, h) = (grid.width() as usize, grid.height() as usize);
    let plane = w * h;
    let mut rgb = vec![0.0f32; 3 * plane];
    let mut depth = vec![0.0f32; plane];
    let threads = threads.clamp(1, 64);
    let rows_per = h.div_ceil(threads);
    let trace_at = |uv: DVec2| {
        let ll = grid.uv_to_lonlat(uv).expect("pixel inside the image");
        let dir = ll.direction();
        (ll, dir, trace(scene, &room, camera, ll, dir))
    };
    // Each thread renders a band of rows into its own slices.
    let mut bands: Vec<(usize, Vec<f32>, Vec<f32>)> = Vec::new();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let trace_at = &trace_at;
                s.spawn(move || {
                    let (j0, j1) = (t * rows_per, ((t + 1) * rows_per).min(h));
                    let mut colour = vec![0.0f32; 3 * (j1.saturating_sub(j0)) * w];
                    let mut dist = vec![0.0f32; (j1.saturating_sub(j0)) * w];
                    let inv = 1.0 / f64::from(samples);
                    for j in j0..j1 {
                        for i in 0..w {
                            let mut sum = [0.0; 3];
                            for a in 0..samples {
                                for b in 0..samples {
                                    let uv = DVec2::new(
                                        i as f64 + (f64::from(a) + 0.5) * inv,
                                        j as f64 + (f64::from(b) + 0.5) * inv,
                                    );
                                    let (_, dir, hit) = trace_at(uv);
                                    let c = shade(scene, camera, dir, &hit);
                                    for k in 0..3 {
                                        sum[k] += c[k];
                                    }
                                }
                            }
                            let k = (j - j0) * w + i;
                            let n = f64::from(samples * samples);
                            for c in 0..3 {
                                colour[3 * k + c] = encode(sum[c] / n);
                            }
                            let (_, _, centre) =
                                trace_at(DVec2::new(i as f64 + 0.5, j as f64 + 0.5));
                            dist[k] = centre.t as f32;
                        }
                    }
                    (j0, colour, dist)
                })
            })
            .collect();
        bands = handles
            .into_iter()
            .map(|h| h.join().expect("render thread"))
            .collect();
    });
    for (j0, colour, dist) in bands {
        let start = j0 * w;
        depth[start..start + dist.len()].copy_from_slice(&dist);
        for (k, px) in colour.chunks_exact(3).enumerate() {
            for c in 0..3 {
                rgb[c * plane + start + k] = px[c];
            }
        }
    }
    let mut layout = vec![DVec2::ZERO; 2 * room.corners().len()];
    room.layout_points(grid, &mut layout)?;
    let mut corners = vec![ProjectedCorner::default(); room.corners().len()];
    room.project_corners(grid, &mut corners)?;
    Ok(View {
        image: FeatureMap::from_vec(rgb, 3, h, w)?,
        depth,
        layout,
        visible: corners.iter().map(|c| c.visible).collect(),
        room,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn depth_matches_the_layout_where_no_furniture_is_seen() {
        let mut scene = Scene::generate(3);
        scene.boxes.clear();
        let (lo, hi) = scene.bounds();
        let camera = (0..100)
            .map(|k| {
                DVec3::new(
                    lo.x + (hi.x - lo.x) * (k as f64 * 0.618).fract(),
                    lo.y + (hi.y - lo.y) * (k as f64 * 0.381).fract(),
                    1.5,
                )
            })
            .find(|&p| scene.camera_free(p, 0.3))
            .unwrap();
        let grid = Equirect::new(64, 32).unwrap();
        let view = render(&scene, camera, grid, NonZeroU32::MIN, 2).unwrap();
        let mut layout_depth = FeatureMap::zeros(1, 32, 64).unwrap();
        view.room.layout_depth(layout_depth.view_mut()).unwrap();
        for (a, b) in view.depth.iter().zip(layout_depth.as_slice()) {
            assert!((a - b).abs() <= 1e-4 * b, "{a} vs {b}");
        }
        assert!(
            view.image
                .as_slice()
                .iter()
                .all(|x| (0.0..=1.0).contains(x))
        );
    }
}
