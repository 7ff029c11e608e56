//! The ray caster: RGB panorama (anti-aliased), distance map and exact layout for any camera.
//!
//! Each pixel averages `samples × samples` stratified rays through its area; the distance map is
//! the distance along the pixel-centre ray (docs/architecture.md: Euclidean distance from the camera). Walls,
//! floor and ceiling come from pnvs-core's [`Room`] (the same exact geometry the layout maps use);
//! furniture boxes are intersected with the slab test. Shading: ambient plus spherical lights with
//! `1 / (1 + d²)` falloff, Lambert's cosine, soft shadows (one shadow ray per sample towards a
//! point of the light's sphere, stratified across the pixel's samples) and Blinn–Phong
//! highlights on glossy materials; ambient occlusion where walls meet each other, the floor and
//! the ceiling and on the floor around furniture; windows and lamps emissive; a mirror's glass
//! shows what its reflected ray meets, while the distance map keeps the mirror's. The camera's
//! exposure and white balance scale the linear radiance, which is tone-mapped, encoded as sRGB
//! and given the camera's sensor noise.

use std::num::NonZeroU32;

use pnvs_core::{DVec2, DVec3, Equirect, Error, FeatureMap, LonLat, ProjectedCorner, Room};

use crate::material::Rgb;
use crate::scene::{OpeningKind, Scene};

/// A rendered view.
#[derive(Clone, Debug)]
pub struct View {
    /// sRGB image, `3 × H × W`, values in `[0, 1]`.
    pub image: FeatureMap,
    /// The linear radiance the camera's exposure and white balance make of the scene, before
    /// the tone map and the sensor noise, `3 × H × W`: windows and lamps far above 1.
    pub radiance: FeatureMap,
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
    nearest_box(scene, camera, dir, best)
}

/// Ray from any point inside the room (world frame; a mirror's reflection): the camera's ray
/// from a camera there, or `None` where the room cannot be seen from it.
fn trace_from(scene: &Scene, origin: DVec3, dir: DVec3) -> Option<Hit> {
    let room = scene.room_from(origin).ok()?;
    let ll = LonLat::from_vector(dir).ok()?;
    Some(trace(scene, &room, origin, ll, dir))
}

/// `best`, or the nearest box face the ray from `origin` along `dir` enters before it.
fn nearest_box(scene: &Scene, origin: DVec3, dir: DVec3, mut best: Hit) -> Hit {
    let inv = dir.recip();
    for (index, b) in scene.boxes.iter().enumerate() {
        let t0 = (b.min - origin) * inv;
        let t1 = (b.max - origin) * inv;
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

/// Whether the segment from `p` to `p + to` crosses a box that casts shadows (emissive boxes,
/// the lamps themselves, do not).
fn occluded(scene: &Scene, p: DVec3, to: DVec3) -> bool {
    let inv = to.recip();
    scene.boxes.iter().any(|b| {
        if scene.materials[b.material].emission > 0.0 {
            return false;
        }
        let t0 = (b.min - p) * inv;
        let t1 = (b.max - p) * inv;
        let enter = t0.min(t1).max_element();
        let exit = t0.max(t1).min_element();
        enter < exit && exit > 1e-6 && enter < 1.0
    })
}

/// A point on the unit sphere from two numbers in `[0, 1)`.
fn sphere_point(a: f64, b: f64) -> DVec3 {
    let z = 2.0 * a - 1.0;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let (s, c) = (core::f64::consts::TAU * b).sin_cos();
    DVec3::new(r * c, r * s, z)
}

/// Ambient occlusion of a floor or ceiling point: darker near walls and, on the floor, around
/// what stands on it.
fn plane_occlusion(scene: &Scene, p: DVec3, floor: bool) -> f64 {
    let xy = p.truncate();
    let mut occlusion = 1.0 - 0.3 * (-scene.wall_distance(xy) / 0.15).exp();
    if floor {
        for b in &scene.boxes {
            if b.min.z < 1e-6 {
                let d = (b.min.truncate() - xy)
                    .max(xy - b.max.truncate())
                    .max(DVec2::ZERO);
                occlusion *= 1.0 - 0.35 * (-d.length() / 0.1).exp();
            }
        }
    }
    occlusion
}

/// Share of the light a mirror's silvered glass reflects.
const MIRROR_REFLECTANCE: f64 = 0.86;

/// Width of a mirror's frame, metres.
const MIRROR_FRAME: f64 = 0.04;

/// How many mirrors a ray may bounce off: a mirror seen in a mirror shows its frame's material.
const MIRROR_BOUNCES: u32 = 2;

/// Linear RGB radiance leaving the hit point towards `camera`, the ray's origin; `jitter` (two
/// numbers in `[0, 1)`) picks the point of each light its shadow ray goes to; the ray reflects
/// off `bounces` more mirrors.
fn shade(
    scene: &Scene,
    camera: DVec3,
    dir: DVec3,
    hit: &Hit,
    jitter: [f64; 2],
    bounces: u32,
) -> Rgb {
    let p = camera + dir * hit.t;
    let n = scene.polygon.len();
    let (material, s, t, normal, occlusion) = match hit.surface {
        Surface::Floor => (
            rug_at(scene, p.truncate()).unwrap_or(scene.floor_material),
            p.x,
            p.y,
            DVec3::Z,
            plane_occlusion(scene, p, true),
        ),
        Surface::Ceiling => (
            scene.ceiling_material,
            p.x,
            p.y,
            -DVec3::Z,
            plane_occlusion(scene, p, false),
        ),
        Surface::Wall(k) => {
            let (a, b) = (scene.polygon[k], scene.polygon[(k + 1) % n]);
            let len = (b - a).length();
            let along = (b - a) / len;
            let s = (p.truncate() - a).dot(along);
            let normal = DVec2::new(-along.y, along.x).extend(0.0);
            let edge = p.z.min(scene.height - p.z).max(0.0);
            let corner = s.min(len - s).max(0.0);
            let occlusion =
                (1.0 - 0.28 * (-edge / 0.12).exp()) * (1.0 - 0.25 * (-corner / 0.15).exp());
            let opening = scene.openings.iter().find(|o| {
                o.wall == k && s >= o.s[0] && s <= o.s[1] && p.z >= o.z[0] && p.z <= o.z[1]
            });
            // The glass (away from the frame): what the reflected ray sees, a little darker.
            // The distance map keeps the mirror's own distance, as a depth sensor measures it.
            let glass = opening.filter(|o| {
                o.kind == OpeningKind::Mirror
                    && bounces > 0
                    && s >= o.s[0] + MIRROR_FRAME
                    && s <= o.s[1] - MIRROR_FRAME
                    && p.z >= o.z[0] + MIRROR_FRAME
                    && p.z <= o.z[1] - MIRROR_FRAME
            });
            if let Some(c) = glass.and_then(|_| reflection(scene, p, dir, normal, jitter, bounces))
            {
                return c;
            }
            match opening {
                Some(o) => (
                    o.material,
                    (s - o.s[0]) / (o.s[1] - o.s[0]),
                    (p.z - o.z[0]) / (o.z[1] - o.z[0]),
                    normal,
                    1.0,
                ),
                None if p.z < scene.baseboard => {
                    return lit(
                        scene,
                        p,
                        dir,
                        normal,
                        scene.baseboard_colour,
                        0.2,
                        occlusion,
                        jitter,
                    );
                }
                None => (scene.wall_materials[k], s, p.z, normal, occlusion),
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
            (b.material, s, t, normal, occlusion)
        }
    };
    let m = &scene.materials[material];
    if let Some(radiance) = m.emitted(s, t) {
        return radiance;
    }
    lit(
        scene,
        p,
        dir,
        normal,
        m.albedo(s, t),
        m.gloss,
        occlusion,
        jitter,
    )
}

/// The light a mirror's glass at `p` (normal `normal`) reflects towards a ray along `dir`, as the
/// reflected ray sees it with `bounces − 1` more mirrors.
fn reflection(
    scene: &Scene,
    p: DVec3,
    dir: DVec3,
    normal: DVec3,
    jitter: [f64; 2],
    bounces: u32,
) -> Option<Rgb> {
    let reflected = dir - 2.0 * dir.dot(normal) * normal;
    let start = p + normal * 1e-6;
    let seen = trace_from(scene, start, reflected)?;
    let c = shade(scene, start, reflected, &seen, jitter, bounces - 1);
    Some(c.map(|x| x * MIRROR_REFLECTANCE))
}

/// Ambient and direct light on a point of albedo `albedo` and specular strength `gloss`.
#[allow(clippy::too_many_arguments)]
fn lit(
    scene: &Scene,
    p: DVec3,
    dir: DVec3,
    normal: DVec3,
    albedo: Rgb,
    gloss: f64,
    occlusion: f64,
    jitter: [f64; 2],
) -> Rgb {
    let mut diffuse = [scene.ambient * occlusion; 3];
    let mut specular = [0.0; 3];
    let start = p + normal * 1e-4;
    for (k, l) in scene.lights.iter().enumerate() {
        // Each light gets its own rotation of the pixel's stratified numbers.
        let r = [
            (jitter[0] + 0.618_034 * k as f64).fract(),
            (jitter[1] + 0.414_214 * k as f64).fract(),
        ];
        // The lower half of the light's sphere: a fixture shines down and never from inside
        // the ceiling.
        let offset = sphere_point(r[0], r[1]) * l.radius;
        let target = l.position + DVec3::new(offset.x, offset.y, -offset.z.abs());
        let to = target - start;
        let d2 = to.length_squared();
        let d = d2.sqrt();
        let cos = normal.dot(to) / d;
        if cos <= 0.0 || occluded(scene, start, to) {
            continue;
        }
        let falloff = 1.0 / (1.0 + d2);
        let half = (to / d - dir).normalize_or_zero();
        let highlight = if gloss > 0.0 {
            gloss * 4.0 * normal.dot(half).max(0.0).powi(48)
        } else {
            0.0
        };
        for c in 0..3 {
            diffuse[c] += l.intensity[c] * falloff * cos;
            specular[c] += l.intensity[c] * falloff * highlight;
        }
    }
    [
        albedo[0] * diffuse[0] + specular[0],
        albedo[1] * diffuse[1] + specular[1],
        albedo[2] * diffuse[2] + specular[2],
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

/// A number in `[0, 1)` from a pixel, a channel and a seed.
fn hash_unit(i: usize, j: usize, k: u64, seed: u64) -> f64 {
    let mut x = seed
        ^ (i as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (j as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ k.wrapping_mul(0x1656_67B1_9E37_79F9);
    x ^= x >> 33;
    x = x.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    x ^= x >> 33;
    x = x.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    x ^= x >> 33;
    (x >> 11) as f64 / (1u64 << 53) as f64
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
    let mut linear = vec![0.0f32; 3 * plane];
    let mut depth = vec![0.0f32; plane];
    let threads = threads.clamp(1, 64);
    let rows_per = h.div_ceil(threads);
    // Noise and light sampling differ between cameras, deterministically.
    let seed = camera.x.to_bits()
        ^ camera.y.to_bits().rotate_left(21)
        ^ camera.z.to_bits().rotate_left(42);
    let trace_at = |uv: DVec2| {
        let ll = grid.uv_to_lonlat(uv).expect("pixel inside the image");
        let dir = ll.direction();
        (ll, dir, trace(scene, &room, camera, ll, dir))
    };
    // Each thread renders a band of rows into its own slices.
    // Per band: its first row, the colour and the radiance (interleaved RGB) and the distances.
    type Band = (usize, Vec<f32>, Vec<f32>, Vec<f32>);
    let mut bands: Vec<Band> = Vec::new();
    std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads)
            .map(|t| {
                let trace_at = &trace_at;
                s.spawn(move || {
                    let (j0, j1) = (t * rows_per, ((t + 1) * rows_per).min(h));
                    let mut colour = vec![0.0f32; 3 * (j1.saturating_sub(j0)) * w];
                    let mut radiance = vec![0.0f32; 3 * (j1.saturating_sub(j0)) * w];
                    let mut dist = vec![0.0f32; (j1.saturating_sub(j0)) * w];
                    let inv = 1.0 / f64::from(samples);
                    let response = scene.camera;
                    for j in j0..j1 {
                        for i in 0..w {
                            let mut sum = [0.0; 3];
                            // The pixel's own rotation of the stratified light samples.
                            let rotation = [hash_unit(i, j, 3, seed), hash_unit(i, j, 4, seed)];
                            for a in 0..samples {
                                for b in 0..samples {
                                    let uv = DVec2::new(
                                        i as f64 + (f64::from(a) + 0.5) * inv,
                                        j as f64 + (f64::from(b) + 0.5) * inv,
                                    );
                                    let (_, dir, hit) = trace_at(uv);
                                    let jitter = [
                                        ((f64::from(a) + 0.5) * inv + rotation[0]).fract(),
                                        ((f64::from(b) + 0.5) * inv + rotation[1]).fract(),
                                    ];
                                    let c = shade(scene, camera, dir, &hit, jitter, MIRROR_BOUNCES);
                                    for k in 0..3 {
                                        sum[k] += c[k];
                                    }
                                }
                            }
                            let k = (j - j0) * w + i;
                            let n = f64::from(samples * samples);
                            let luma = (0.2126 * sum[0] + 0.7152 * sum[1] + 0.0722 * sum[2]) / n;
                            for c in 0..3 {
                                let x = (luma + response.saturation * (sum[c] / n - luma)).max(0.0)
                                    * response.exposure
                                    * response.white_balance[c];
                                // Roughly Gaussian noise: the sum of three uniforms.
                                let noise = (hash_unit(i, j, c as u64, seed)
                                    + hash_unit(i, j, c as u64 + 8, seed)
                                    + hash_unit(i, j, c as u64 + 16, seed)
                                    - 1.5)
                                    * 2.0
                                    * response.noise;
                                colour[3 * k + c] = (encode(x) + noise as f32).clamp(0.0, 1.0);
                                radiance[3 * k + c] = x as f32;
                            }
                            let (_, _, centre) =
                                trace_at(DVec2::new(i as f64 + 0.5, j as f64 + 0.5));
                            dist[k] = centre.t as f32;
                        }
                    }
                    (j0, colour, radiance, dist)
                })
            })
            .collect();
        bands = handles
            .into_iter()
            .map(|h| h.join().expect("render thread"))
            .collect();
    });
    for (j0, colour, radiance, dist) in bands {
        let start = j0 * w;
        depth[start..start + dist.len()].copy_from_slice(&dist);
        for (k, (px, lin)) in colour
            .chunks_exact(3)
            .zip(radiance.chunks_exact(3))
            .enumerate()
        {
            for c in 0..3 {
                rgb[c * plane + start + k] = px[c];
                linear[c * plane + start + k] = lin[c];
            }
        }
    }
    let mut layout = vec![DVec2::ZERO; 2 * room.corners().len()];
    room.layout_points(grid, &mut layout)?;
    let mut corners = vec![ProjectedCorner::default(); room.corners().len()];
    room.project_corners(grid, &mut corners)?;
    Ok(View {
        image: FeatureMap::from_vec(rgb, 3, h, w)?,
        radiance: FeatureMap::from_vec(linear, 3, h, w)?,
        depth,
        layout,
        visible: corners.iter().map(|c| c.visible).collect(),
        room,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material;
    use crate::scene::Opening;

    /// A scene of seed 3 without furniture or openings, and a camera at 1.5 m, `back` metres in
    /// front of the middle of wall `k`, with that wall's inward normal.
    fn bare_scene_facing_wall(k: usize, back: f64) -> (Scene, DVec3, DVec3) {
        let mut scene = Scene::generate(3);
        scene.boxes.clear();
        scene.openings.clear();
        let n = scene.polygon.len();
        let (a, b) = (scene.polygon[k], scene.polygon[(k + 1) % n]);
        let along = (b - a).normalize();
        let normal = DVec2::new(-along.y, along.x);
        let camera = (0.5 * (a + b) + normal * back).extend(1.5);
        (scene, camera, normal.extend(0.0))
    }

    #[test]
    fn a_mirror_shows_the_window_opposite_it_and_keeps_the_walls_distance() {
        let k = 0;
        let (mut scene, camera, normal) = bare_scene_facing_wall(k, 1.0);
        let wall = |scene: &Scene, k: usize| {
            let n = scene.polygon.len();
            let (a, b) = (scene.polygon[k], scene.polygon[(k + 1) % n]);
            (a, (b - a).length())
        };
        // The window: on the wall the mirror's normal meets, round that point.
        let mid = camera.truncate().extend(1.5) - normal * 1.0;
        let Surface::Wall(m) = trace_from(&scene, mid + normal * 1e-6, normal)
            .unwrap()
            .surface
        else {
            panic!("the normal meets a wall");
        };
        let hit = mid + normal * trace_from(&scene, mid + normal * 1e-6, normal).unwrap().t;
        let (a, len) = wall(&scene, m);
        let s = (hit.truncate() - a).length();
        let window = scene.materials.len();
        scene
            .materials
            .push(material::window(&mut crate::rng::Rng::stream(1, 1), 4.0));
        scene.openings.push(Opening {
            wall: m,
            s: [(s - 1.2).max(0.05), (s + 1.2).min(len - 0.05)],
            z: [0.6, 2.3],
            kind: OpeningKind::Window,
            material: window,
        });
        let grid = Equirect::new(128, 64).unwrap();
        let plain = render(&scene, camera, grid, NonZeroU32::MIN, 2).unwrap();
        let (a, len) = wall(&scene, k);
        let frame = scene.materials.len();
        scene
            .materials
            .push(material::frame(&mut crate::rng::Rng::stream(1, 2)));
        let glass = [0.5 * len - 0.45, 0.5 * len + 0.45];
        scene.openings.push(Opening {
            wall: k,
            s: glass,
            z: [1.0, 2.0],
            kind: OpeningKind::Mirror,
            material: frame,
        });
        let mirrored = render(&scene, camera, grid, NonZeroU32::MIN, 2).unwrap();
        assert_eq!(plain.depth, mirrored.depth);
        // Each glass pixel that reflects the window's pane shows its daylight, dimmed by the
        // glass and turned into the camera's response as every pixel is.
        let room = scene.room_from(camera).unwrap();
        let plane = 128 * 64;
        let response = scene.camera;
        let pane = scene.openings[0];
        let (mut glass_pixels, mut panes) = (0, 0);
        for j in 0..64 {
            for i in 0..128 {
                let ll = grid
                    .uv_to_lonlat(DVec2::new(i as f64 + 0.5, j as f64 + 0.5))
                    .unwrap();
                let dir = ll.direction();
                let h = trace(&scene, &room, camera, ll, dir);
                let p = camera + dir * h.t;
                let along = (p.truncate() - a).length();
                if h.surface != Surface::Wall(k)
                    || along < glass[0] + MIRROR_FRAME
                    || along > glass[1] - MIRROR_FRAME
                    || !(1.0 + MIRROR_FRAME..2.0 - MIRROR_FRAME).contains(&p.z)
                {
                    continue;
                }
                glass_pixels += 1;
                let reflected = dir - 2.0 * dir.dot(normal) * normal;
                let seen = trace_from(&scene, p + normal * 1e-6, reflected).unwrap();
                let q = p + reflected * seen.t;
                let (w0, _) = wall(&scene, m);
                let (s, z) = ((q.truncate() - w0).length(), q.z);
                if seen.surface != Surface::Wall(m) || s < pane.s[0] || s > pane.s[1] {
                    continue;
                }
                let Some(e) = scene.materials[window].emitted(
                    (s - pane.s[0]) / (pane.s[1] - pane.s[0]),
                    (z - pane.z[0]) / (pane.z[1] - pane.z[0]),
                ) else {
                    continue;
                };
                panes += 1;
                let e = e.map(|x| x * MIRROR_REFLECTANCE);
                let luma = 0.2126 * e[0] + 0.7152 * e[1] + 0.0722 * e[2];
                for (c, &e) in e.iter().enumerate() {
                    let want = (luma + response.saturation * (e - luma))
                        * response.exposure
                        * response.white_balance[c];
                    let got = f64::from(mirrored.radiance.as_slice()[c * plane + j * 128 + i]);
                    assert!(
                        (got - want).abs() <= 1e-5 * want,
                        "({i}, {j}) {c}: {got} vs {want}"
                    );
                }
            }
        }
        assert!(
            panes >= 20,
            "{panes} of {glass_pixels} glass pixels show the pane"
        );
        let luma = |v: &View, p: usize| {
            let x = v.radiance.as_slice();
            0.2126 * x[p] + 0.7152 * x[plane + p] + 0.0722 * x[2 * plane + p]
        };
        // Elsewhere the views agree but for the light the mirror sends back into the room.
        let differing = (0..128 * 64)
            .filter(|&p| (luma(&plain, p) - luma(&mirrored, p)).abs() > 1e-6)
            .count();
        assert!(
            differing <= glass_pixels + 80,
            "{differing} pixels changed, {glass_pixels} of them glass"
        );
    }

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
