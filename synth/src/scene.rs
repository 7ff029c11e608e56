//! Procedural scenes: a Manhattan room (rectangle with corner and edge notches: rectangle, L, T,
//! U and more, 4–12 corners), furniture built from boxes against the walls and in the open,
//! clutter on it (books, boxes, vases, plants, table lamps, cushions), floor plants and lamps,
//! doors, windows with curtains, pictures, rugs, visible ceiling lights, daylight through the
//! windows, and the camera's exposure, white balance, noise and compression. Deterministic from a
//! seed.
//!
//! World frame = camera frame axes (X right, Y forward, Z up, metres), floor at `z = 0`.

use pnvs_core::{DVec2, DVec3, Error, FloorPlan, Room};

use crate::material::{self, Material, Palette};
use crate::rng::Rng;

/// An axis-aligned box (one piece of furniture is several).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// Minimum corner.
    pub min: DVec3,
    /// Maximum corner.
    pub max: DVec3,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// What an opening in a wall is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpeningKind {
    /// A door, from the floor up.
    Door,
    /// A window, above a sill.
    Window,
    /// A framed picture hanging on the wall.
    Picture,
}

/// A rug: a rectangle on the floor with its own material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rug {
    /// Minimum corner (plan).
    pub min: DVec2,
    /// Maximum corner (plan).
    pub max: DVec2,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A door or window: a rectangle on wall `wall`, `s` along the wall from its first corner,
/// `z` above the floor, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opening {
    /// Wall index (from corner `wall` to `wall + 1`).
    pub wall: usize,
    /// Span along the wall.
    pub s: [f64; 2],
    /// Span in height.
    pub z: [f64; 2],
    /// Door or window.
    pub kind: OpeningKind,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A spherical light (shadows are soft over its radius).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Position, world frame.
    pub position: DVec3,
    /// Linear RGB intensity.
    pub intensity: [f64; 3],
    /// Radius, metres.
    pub radius: f64,
}

/// The camera's response: exposure, white balance, sensor noise and compression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Exposure multiplier of the linear radiance.
    pub exposure: f64,
    /// Per-channel gains (white balance; indoor photographs lean warm).
    pub white_balance: [f64; 3],
    /// Saturation gain of the linear colours around their luma (cameras boost colour).
    pub saturation: f64,
    /// Standard deviation of the sensor noise, in encoded (sRGB) units.
    pub noise: f64,
    /// JPEG quality the panoramas are compressed with before they are stored, if any.
    pub jpeg_quality: Option<u8>,
}

/// The room shape family, for reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeKind {
    /// 4 corners.
    Rectangle,
    /// One corner notch: 6 corners.
    L,
    /// Two corner notches on one side: 8 corners.
    T,
    /// An edge notch: 8 corners.
    U,
    /// Anything else (two opposite notches, notches and an edge notch…), up to 12 corners.
    Other,
}

/// A generated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Floor polygon, counter-clockwise seen from above, world frame.
    pub polygon: Vec<DVec2>,
    /// Shape family of the polygon.
    pub shape: ShapeKind,
    /// The floor plan as a core room around `anchor`, for inside and distance tests.
    plan: FloorPlan,
    /// A point inside the polygon (the centre of its bounding rectangle).
    anchor: DVec2,
    /// Ceiling height above the floor, metres.
    pub height: f64,
    /// Furniture boxes.
    pub boxes: Vec<Cuboid>,
    /// Doors and windows.
    pub openings: Vec<Opening>,
    /// Materials referenced by index.
    pub materials: Vec<Material>,
    /// Material of each wall.
    pub wall_materials: Vec<usize>,
    /// Floor material.
    pub floor_material: usize,
    /// Ceiling material.
    pub ceiling_material: usize,
    /// Rugs on the floor.
    pub rugs: Vec<Rug>,
    /// Height of the skirting board along the foot of the walls, metres.
    pub baseboard: f64,
    /// Colour of the skirting board (linear RGB).
    pub baseboard_colour: [f64; 3],
    /// Point lights.
    pub lights: Vec<Light>,
    /// Ambient light level.
    pub ambient: f64,
    /// The camera's response.
    pub camera: Camera,
}

/// A rectangle `[0, w] × [0, d]` with up to four corner notches and one edge notch, walked
/// counter-clockwise.
fn manhattan_polygon(rng: &mut Rng, w: f64, d: f64) -> (Vec<DVec2>, ShapeKind) {
    let p = DVec2::new;
    // Which corners get a notch (bottom-left, bottom-right, top-right, top-left), and its size.
    let kind = rng.below(6);
    let mut notch = [None; 4];
    let mut edge_notch = None;
    match kind {
        0 => {}
        1 => notch[rng.below(4)] = Some(()),
        2 => {
            let side = rng.below(4);
            notch[side] = Some(());
            notch[(side + 1) % 4] = Some(());
        }
        3 => edge_notch = Some(rng.below(4)),
        4 => {
            // Opposite corners, then maybe one or both others (up to a plus shape, 12 corners).
            let c = rng.below(4);
            notch[c] = Some(());
            notch[(c + 2) % 4] = Some(());
            for extra in [(c + 1) % 4, (c + 3) % 4] {
                if rng.chance(0.5) {
                    notch[extra] = Some(());
                }
            }
        }
        _ => {
            // One or two corner notches and an edge notch: 10 or 12 corners.
            let c = rng.below(4);
            notch[c] = Some(());
            if rng.chance(0.5) {
                notch[(c + 2) % 4] = Some(());
            }
            edge_notch = Some(rng.below(4));
        }
    }
    // Corner notches take at most 28% of an edge and an edge notch its middle 30–70%, so no two
    // notches meet.
    let nw = |rng: &mut Rng| rng.range(0.15, 0.28) * w;
    let nd = |rng: &mut Rng| rng.range(0.15, 0.28) * d;
    let sizes: Vec<(f64, f64)> = (0..4).map(|_| (nw(rng), nd(rng))).collect();
    let (en_w, en_d, en_c) = (
        rng.range(0.2, 0.34),
        rng.range(0.15, 0.3),
        rng.range(0.47, 0.53),
    );

    // Corners of the rectangle counter-clockwise, with the inward directions of its two edges.
    let corners = [p(0.0, 0.0), p(w, 0.0), p(w, d), p(0.0, d)];
    let mut out = Vec::new();
    for c in 0..4 {
        let here = corners[c];
        let next = corners[(c + 1) % 4];
        let along = (next - here).normalize();
        let before = (here - corners[(c + 3) % 4]).normalize();
        if notch[c].is_some() {
            let (a, b) = sizes[c];
            // Lengths of the notch along the incoming and outgoing edges.
            let (len_in, len_out) = if c % 2 == 0 { (b, a) } else { (a, b) };
            let p1 = here - before * len_in;
            let p3 = here + along * len_out;
            out.push(p1);
            out.push(p1 + along * len_out);
            out.push(p3);
        } else {
            out.push(here);
        }
        if edge_notch == Some(c) {
            let len = (next - here).length();
            let inward = DVec2::new(-along.y, along.x);
            let depth = en_d * if c % 2 == 0 { d } else { w };
            let (s0, s1) = ((en_c - en_w / 2.0) * len, (en_c + en_w / 2.0) * len);
            out.push(here + along * s0);
            out.push(here + along * s0 + inward * depth);
            out.push(here + along * s1 + inward * depth);
            out.push(here + along * s1);
        }
    }
    let shape = match (out.len(), kind) {
        (4, _) => ShapeKind::Rectangle,
        (6, _) => ShapeKind::L,
        (8, 2) => ShapeKind::T,
        (8, 3) => ShapeKind::U,
        _ => ShapeKind::Other,
    };
    (out, shape)
}

/// Footprint rectangle (min, max) of a cuboid.
fn footprint(b: &Cuboid) -> (DVec2, DVec2) {
    (b.min.truncate(), b.max.truncate())
}

fn rects_overlap(a: (DVec2, DVec2), b: (DVec2, DVec2), gap: f64) -> bool {
    a.0.x < b.1.x + gap && b.0.x < a.1.x + gap && a.0.y < b.1.y + gap && b.0.y < a.1.y + gap
}

/// A horizontal surface objects can stand on.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Surface {
    min: DVec2,
    max: DVec2,
    /// Height of the surface above the floor.
    z: f64,
    /// Free height above it.
    free: f64,
}

/// A piece of furniture in its local frame: x along the wall, y away from it, z up.
type Piece = Vec<(DVec3, DVec3, usize)>;

fn bed(rng: &mut Rng, fabric: usize, wood: usize, blanket: usize) -> (Piece, DVec2) {
    let (w, d, h) = (
        rng.range(1.2, 1.8),
        rng.range(1.9, 2.1),
        rng.range(0.45, 0.6),
    );
    let head = rng.range(0.9, 1.2);
    let v = DVec3::new;
    (
        vec![
            (v(0.0, 0.08, 0.0), v(w, d, h), fabric),
            (v(0.0, 0.0, 0.0), v(w, 0.08, head), wood),
            (v(0.15, 0.15, h), v(w - 0.15, 0.55, h + 0.12), fabric),
            (v(0.0, rng.range(0.7, 1.1), h), v(w, d, h + 0.04), blanket),
        ],
        DVec2::new(w, d),
    )
}

fn table(rng: &mut Rng, wood: usize) -> (Piece, DVec2) {
    let (w, d, h) = (
        rng.range(0.8, 1.6),
        rng.range(0.6, 0.9),
        rng.range(0.7, 0.78),
    );
    let v = DVec3::new;
    let leg = 0.05;
    let mut piece = vec![(v(0.0, 0.0, h - 0.04), v(w, d, h), wood)];
    for (x, y) in [
        (0.03, 0.03),
        (w - 0.03 - leg, 0.03),
        (0.03, d - 0.03 - leg),
        (w - 0.03 - leg, d - 0.03 - leg),
    ] {
        piece.push((v(x, y, 0.0), v(x + leg, y + leg, h - 0.04), wood));
    }
    (piece, DVec2::new(w, d))
}

fn sofa(rng: &mut Rng, fabric: usize, cushions: usize) -> (Piece, DVec2) {
    let (w, d) = (rng.range(1.5, 2.3), rng.range(0.8, 0.95));
    let v = DVec3::new;
    let mut piece = vec![
        (v(0.0, 0.0, 0.0), v(w, 0.22, 0.85), fabric),
        (v(0.0, 0.22, 0.0), v(0.2, d, 0.6), fabric),
        (v(w - 0.2, 0.22, 0.0), v(w, d, 0.6), fabric),
        (v(0.2, 0.22, 0.0), v(w - 0.2, d, 0.42), fabric),
    ];
    // Cushions leaning on the back.
    let n = rng.below(4);
    let step = (w - 0.4) / n.max(1) as f64;
    for k in 0..n {
        let size = rng.range(0.35, 0.5).min(step - 0.04);
        let x = 0.2 + step * k as f64 + (step - size) / 2.0;
        piece.push((v(x, 0.22, 0.42), v(x + size, 0.36, 0.42 + size), cushions));
    }
    (piece, DVec2::new(w, d))
}

fn cabinet(rng: &mut Rng, wood: usize) -> (Piece, DVec2) {
    let (w, d, h) = (
        rng.range(0.5, 1.4),
        rng.range(0.35, 0.6),
        rng.range(0.7, 2.1),
    );
    (
        vec![(DVec3::ZERO, DVec3::new(w, d, h), wood)],
        DVec2::new(w, d),
    )
}

fn shelves(rng: &mut Rng, wood: usize) -> (Piece, DVec2) {
    let (w, d, h) = (
        rng.range(0.6, 1.2),
        rng.range(0.25, 0.4),
        rng.range(1.4, 2.1),
    );
    let v = DVec3::new;
    let t = 0.03;
    let mut piece = vec![
        (v(0.0, 0.0, 0.0), v(t, d, h), wood),
        (v(w - t, 0.0, 0.0), v(w, d, h), wood),
        (v(t, 0.0, 0.0), v(w - t, 0.015, h), wood),
    ];
    let boards = 3 + rng.below(3);
    for k in 0..=boards {
        let z = k as f64 / boards as f64 * (h - t);
        piece.push((v(t, 0.0, z), v(w - t, d, z + t), wood));
    }
    (piece, DVec2::new(w, d))
}

fn chair(rng: &mut Rng, wood: usize) -> (Piece, DVec2) {
    let (w, h) = (rng.range(0.4, 0.5), rng.range(0.42, 0.48));
    let v = DVec3::new;
    let leg = 0.04;
    let mut piece = vec![
        (v(0.0, 0.0, h), v(w, w, h + 0.04), wood),
        (v(0.0, 0.0, h + 0.04), v(w, 0.04, h + 0.5), wood),
    ];
    for (x, y) in [
        (0.0, 0.0),
        (w - leg, 0.0),
        (0.0, w - leg),
        (w - leg, w - leg),
    ] {
        piece.push((v(x, y, 0.0), v(x + leg, y + leg, h), wood));
    }
    (piece, DVec2::new(w, w))
}

impl Scene {
    /// The scene of `seed`.
    #[must_use]
    pub fn generate(seed: u64) -> Self {
        let mut rng = Rng::stream(seed, 0);
        let (w, d) = (rng.range(2.5, 8.0), rng.range(2.5, 8.0));
        let (polygon, shape) = manhattan_polygon(&mut rng, w, d);
        let height = rng.range(2.4, 3.3);
        let palette = Palette::random(&mut rng);
        let mut materials = vec![material::floor(&mut rng), material::ceiling(&mut rng)];
        let wall = materials.len();
        materials.push(material::wall(&mut rng, &palette));
        // Sometimes one accent wall.
        let accent_wall = rng.chance(0.3).then(|| rng.below(polygon.len()));
        if accent_wall.is_some() {
            materials.push(material::wall(&mut rng, &palette));
        }
        let wall_materials = (0..polygon.len())
            .map(|k| {
                if Some(k) == accent_wall {
                    wall + 1
                } else {
                    wall
                }
            })
            .collect();
        // The bounding rectangle's centre is inside: notches take at most 30% of a side.
        let anchor = DVec2::new(0.5 * w, 0.5 * d);
        let local: Vec<DVec2> = polygon.iter().map(|&p| p - anchor).collect();
        let plan = FloorPlan::new(&local).expect("generated floor plans are simple");
        let camera = Camera {
            exposure: (rng.range(-0.6, 0.5f64)).exp(),
            white_balance: {
                let k = rng.range(-0.08, 0.3);
                let tint = rng.range(-0.04, 0.04);
                [1.0 + k, 1.0 + tint, 1.0 - k]
            },
            saturation: rng.range(1.0, 1.7),
            noise: rng.range(0.0, 0.006),
            jpeg_quality: rng.chance(0.7).then(|| 60 + rng.below(36) as u8),
        };
        let mut scene = Self {
            plan,
            anchor,
            polygon,
            shape,
            height,
            boxes: Vec::new(),
            openings: Vec::new(),
            materials,
            wall_materials,
            floor_material: 0,
            ceiling_material: 1,
            rugs: Vec::new(),
            baseboard: rng.range(0.06, 0.14),
            baseboard_colour: if rng.chance(0.5) {
                [0.85, 0.84, 0.8]
            } else {
                [0.25, 0.16, 0.1]
            },
            lights: Vec::new(),
            ambient: rng.range(0.12, 0.35),
            camera,
        };
        let daylight = rng.range(1.5, 6.0);
        scene.add_openings(&mut rng, daylight);
        scene.add_curtains(&mut rng, &palette);
        let surfaces = scene.add_furniture(&mut rng, &palette);
        scene.add_floor_objects(&mut rng, &palette);
        scene.add_clutter(&mut rng, &surfaces);
        scene.add_rugs(&mut rng);
        scene.add_lights(&mut rng, daylight);
        scene
    }

    fn wall_ends(&self, k: usize) -> (DVec2, DVec2) {
        (self.polygon[k], self.polygon[(k + 1) % self.polygon.len()])
    }

    fn add_openings(&mut self, rng: &mut Rng, daylight: f64) {
        let n = self.polygon.len();
        let doors = 1 + rng.below(2);
        let windows = rng.below(4);
        let pictures = rng.below(4);
        for (count, kind) in [
            (doors, OpeningKind::Door),
            (windows, OpeningKind::Window),
            (pictures, OpeningKind::Picture),
        ] {
            for _ in 0..count {
                for _attempt in 0..10 {
                    let k = rng.below(n);
                    let (a, b) = self.wall_ends(k);
                    let len = (b - a).length();
                    let (width, z) = match kind {
                        OpeningKind::Door => (
                            rng.range(0.8, 0.95),
                            [0.0, rng.range(2.0, 2.15).min(self.height - 0.15)],
                        ),
                        OpeningKind::Window => {
                            let sill = rng.range(0.7, 1.0);
                            (
                                rng.range(0.7, 1.8),
                                [sill, (sill + rng.range(1.0, 1.5)).min(self.height - 0.2)],
                            )
                        }
                        OpeningKind::Picture => {
                            let bottom = rng.range(1.1, 1.5);
                            (
                                rng.range(0.35, 1.2),
                                [
                                    bottom,
                                    (bottom + rng.range(0.3, 0.9)).min(self.height - 0.2),
                                ],
                            )
                        }
                    };
                    if len < width + 0.4 {
                        continue;
                    }
                    let s0 = rng.range(0.2, len - width - 0.2);
                    let s = [s0, s0 + width];
                    if self
                        .openings
                        .iter()
                        .any(|o| o.wall == k && o.s[0] < s[1] + 0.2 && s[0] < o.s[1] + 0.2)
                    {
                        continue;
                    }
                    let material = self.materials.len();
                    self.materials.push(match kind {
                        OpeningKind::Door => material::door(rng),
                        OpeningKind::Window => material::window(rng, daylight),
                        OpeningKind::Picture => material::art(rng),
                    });
                    self.openings.push(Opening {
                        wall: k,
                        s,
                        z,
                        kind,
                        material,
                    });
                    break;
                }
            }
        }
    }

    /// Whether an axis-aligned footprint is inside the room, clear of other furniture and of
    /// doors.
    fn footprint_free(&self, lo: DVec2, hi: DVec2) -> bool {
        let corners = [lo, DVec2::new(hi.x, lo.y), hi, DVec2::new(lo.x, hi.y)];
        if !corners
            .iter()
            .all(|&c| self.inside(c) || self.wall_distance(c) < 1e-9)
        {
            return false;
        }
        // No room corner strictly inside the footprint (the polygon is rectilinear).
        if self.polygon.iter().any(|p| {
            p.x > lo.x + 1e-9 && p.x < hi.x - 1e-9 && p.y > lo.y + 1e-9 && p.y < hi.y - 1e-9
        }) {
            return false;
        }
        if self
            .boxes
            .iter()
            .any(|b| rects_overlap(footprint(b), (lo, hi), 0.1))
        {
            return false;
        }
        // Keep 0.9 m in front of every door clear.
        self.openings
            .iter()
            .filter(|o| o.kind == OpeningKind::Door)
            .all(|o| {
                let (a, b) = self.wall_ends(o.wall);
                let along = (b - a).normalize();
                let inward = DVec2::new(-along.y, along.x);
                let p0 = a + along * o.s[0];
                let p1 = a + along * o.s[1] + inward * 0.9;
                !rects_overlap((p0.min(p1), p0.max(p1)), (lo, hi), 0.0)
            })
    }

    /// Places a piece with its local origin at `origin`, local x along `along`, local y along
    /// `inward`, if its footprint is free.
    fn place(&mut self, piece: &Piece, origin: DVec2, along: DVec2, inward: DVec2) -> bool {
        let map = |p: DVec3| (origin + along * p.x + inward * p.y).extend(p.z);
        let boxes: Vec<Cuboid> = piece
            .iter()
            .map(|&(a, b, material)| {
                let (pa, pb) = (map(a), map(b));
                Cuboid {
                    min: pa.min(pb),
                    max: pa.max(pb),
                    material,
                }
            })
            .collect();
        let lo = boxes
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, b| m.min(b.min.truncate()));
        let hi = boxes.iter().fold(DVec2::splat(f64::NEG_INFINITY), |m, b| {
            m.max(b.max.truncate())
        });
        if !self.footprint_free(lo, hi) {
            return false;
        }
        self.boxes.extend(boxes);
        true
    }

    /// Furniture against the walls and in the open; returns the surfaces clutter can stand on.
    fn add_furniture(&mut self, rng: &mut Rng, palette: &Palette) -> Vec<Surface> {
        let wood = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let fabric = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let other = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let cushions = self.materials.len();
        self.materials.push(material::cloth(rng, palette));
        let first = self.boxes.len();
        let n = self.polygon.len();
        let against_wall = 2 + rng.below(5);
        for _ in 0..against_wall {
            for _attempt in 0..12 {
                let (piece, size) = match rng.below(6) {
                    0 => bed(rng, fabric, wood, cushions),
                    1 => sofa(rng, fabric, cushions),
                    2 => cabinet(rng, other),
                    3 | 4 => shelves(rng, wood),
                    _ => table(rng, wood),
                };
                let k = rng.below(n);
                let (a, b) = self.wall_ends(k);
                let len = (b - a).length();
                if len < size.x + 0.1 {
                    continue;
                }
                let along = (b - a) / len;
                let inward = DVec2::new(-along.y, along.x);
                let origin = a + along * rng.range(0.05, len - size.x - 0.05) + inward * 0.01;
                if self.place(&piece, origin, along, inward) {
                    break;
                }
            }
        }
        // In the open: a table with chairs, a chair or a low cabinet.
        let (lo, hi) = self.bounds();
        for _ in 0..rng.below(4) {
            for _attempt in 0..12 {
                let (piece, _) = match rng.below(3) {
                    0 => table(rng, wood),
                    1 => chair(rng, other),
                    _ => cabinet(rng, other),
                };
                let origin = DVec2::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
                let turn = [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y][rng.below(4)];
                if self.place(&piece, origin, turn, DVec2::new(-turn.y, turn.x)) {
                    break;
                }
            }
        }
        self.surfaces(first)
    }

    /// The horizontal tops of boxes `first..` that objects can stand on: boards (shelves, table
    /// tops) and the tops of cabinets up to 1.3 m, each with the free height above it.
    fn surfaces(&self, first: usize) -> Vec<Surface> {
        let mut out = Vec::new();
        for (k, b) in self.boxes.iter().enumerate().skip(first) {
            let size = b.max - b.min;
            let board = size.z <= 0.05;
            let low_top = size.z > 0.5 && b.max.z < 1.3;
            if !(board || low_top) || size.x < 0.2 || size.y < 0.2 || b.max.z < 0.3 {
                continue;
            }
            // Up to the lowest box above that overlaps the footprint.
            let free = self
                .boxes
                .iter()
                .enumerate()
                .filter(|&(j, o)| {
                    j != k
                        && o.min.z >= b.max.z - 1e-9
                        && rects_overlap(footprint(o), footprint(b), -1e-6)
                })
                .map(|(_, o)| o.min.z - b.max.z)
                .fold(0.8f64, f64::min);
            if free > 0.12 {
                out.push(Surface {
                    min: b.min.truncate(),
                    max: b.max.truncate(),
                    z: b.max.z,
                    free,
                });
            }
        }
        out
    }

    /// Objects along each surface: rows of books, boxes, vases, small plants and table lamps.
    fn add_clutter(&mut self, rng: &mut Rng, surfaces: &[Surface]) {
        let books = self.materials.len();
        for _ in 0..3 {
            self.materials.push(material::books(rng));
        }
        let objects = self.materials.len();
        for _ in 0..4 {
            self.materials.push(material::object(rng));
        }
        let leaves = self.materials.len();
        self.materials.push(material::leaves(rng));
        for s in surfaces {
            if !rng.chance(0.85) {
                continue;
            }
            let size = s.max - s.min;
            // Walk along the longer side.
            let (axis, length, depth) = if size.x >= size.y {
                (0, size.x, size.y)
            } else {
                (1, size.y, size.x)
            };
            let mut at = rng.range(0.0, 0.15);
            while at < length - 0.08 {
                let room_left = length - at - 0.02;
                let item_depth = (depth * rng.range(0.5, 0.85)).min(0.3);
                let offset = (depth - item_depth) * rng.unit();
                let (len, height, material, extra) = match rng.below(10) {
                    0..=3 => (
                        rng.range(0.12, 0.6),
                        rng.range(0.15, 0.32),
                        books + rng.below(3),
                        None,
                    ),
                    4 | 5 => (
                        rng.range(0.1, 0.35),
                        rng.range(0.06, 0.3),
                        objects + rng.below(4),
                        None,
                    ),
                    6 => (
                        rng.range(0.06, 0.14),
                        rng.range(0.15, 0.4),
                        objects + rng.below(4),
                        None,
                    ),
                    7 => (
                        rng.range(0.12, 0.22),
                        rng.range(0.1, 0.16),
                        objects,
                        Some(0),
                    ),
                    8 if s.free > 0.5 && s.z < 1.2 => {
                        (rng.range(0.12, 0.18), 0.05, objects + 1, Some(1))
                    }
                    _ => {
                        at += rng.range(0.1, 0.5);
                        continue;
                    }
                };
                let len = len.min(room_left);
                let height = height.min(s.free - 0.02);
                if len < 0.05 || height < 0.04 {
                    break;
                }
                let (lo, hi) = if axis == 0 {
                    (
                        DVec2::new(s.min.x + at, s.min.y + offset),
                        DVec2::new(
                            s.min.x + at + len,
                            s.min.y + offset + item_depth.min(len.max(0.1)),
                        ),
                    )
                } else {
                    (
                        DVec2::new(s.min.x + offset, s.min.y + at),
                        DVec2::new(
                            s.min.x + offset + item_depth.min(len.max(0.1)),
                            s.min.y + at + len,
                        ),
                    )
                };
                self.boxes.push(Cuboid {
                    min: lo.extend(s.z),
                    max: hi.extend(s.z + height),
                    material,
                });
                match extra {
                    // A plant: foliage above its pot.
                    Some(0) if s.free - height > 0.15 => {
                        let grow = 0.05;
                        let top = (s.z + height + rng.range(0.15, 0.4)).min(s.z + s.free - 0.02);
                        self.boxes.push(Cuboid {
                            min: (lo - DVec2::splat(grow)).extend(s.z + height),
                            max: (hi + DVec2::splat(grow)).extend(top),
                            material: leaves,
                        });
                    }
                    // A table lamp: a stem and a glowing shade with a light inside.
                    Some(1) => {
                        let c = (lo + hi) / 2.0;
                        let top = s.z + rng.range(0.35, 0.5).min(s.free - 0.02);
                        let r = rng.range(0.1, 0.16);
                        self.boxes.push(Cuboid {
                            min: (c - DVec2::splat(0.012)).extend(s.z + height),
                            max: (c + DVec2::splat(0.012)).extend(top - 0.18),
                            material: objects + 2,
                        });
                        let glow = self.materials.len();
                        self.materials.push(material::glow(rng, (1.5, 3.0)));
                        self.boxes.push(Cuboid {
                            min: (c - DVec2::splat(r)).extend(top - 0.2),
                            max: (c + DVec2::splat(r)).extend(top),
                            material: glow,
                        });
                        self.lights.push(Light {
                            position: c.extend(top - 0.1),
                            intensity: [0.5, 0.42, 0.3],
                            radius: 0.08,
                        });
                    }
                    _ => {}
                }
                at += len + rng.range(0.01, 0.2);
            }
        }
    }

    /// Floor plants and floor lamps, against the walls.
    fn add_floor_objects(&mut self, rng: &mut Rng, palette: &Palette) {
        let pot = self.materials.len();
        self.materials.push(material::object(rng));
        let leaves = self.materials.len();
        self.materials.push(material::leaves(rng));
        let metal = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let n = self.polygon.len();
        let v = DVec3::new;
        for _ in 0..rng.below(4) {
            for _attempt in 0..12 {
                let lamp = rng.chance(0.4);
                let piece: Piece = if lamp {
                    let (r, top) = (rng.range(0.17, 0.25), rng.range(1.35, 1.7));
                    let glow = self.materials.len();
                    self.materials.push(material::glow(rng, (1.5, 3.0)));
                    vec![
                        (v(0.0, 0.0, 0.0), v(2.0 * r, 2.0 * r, 0.03), metal),
                        (
                            v(r - 0.015, r - 0.015, 0.03),
                            v(r + 0.015, r + 0.015, top - 0.3),
                            metal,
                        ),
                        (v(0.0, 0.0, top - 0.3), v(2.0 * r, 2.0 * r, top), glow),
                    ]
                } else {
                    let (p, h) = (rng.range(0.25, 0.45), rng.range(0.25, 0.5));
                    let (f, top) = (rng.range(0.45, 0.9).max(p + 0.1), rng.range(0.9, 1.8));
                    let o = (f - p) / 2.0;
                    vec![
                        (v(o, o, 0.0), v(o + p, o + p, h), pot),
                        (v(0.0, 0.0, h), v(f, f, top), leaves),
                    ]
                };
                let size = piece.iter().fold(DVec2::ZERO, |m, b| m.max(b.1.truncate()));
                let k = rng.below(n);
                let (a, b) = self.wall_ends(k);
                let len = (b - a).length();
                if len < size.x + 0.1 {
                    continue;
                }
                let along = (b - a) / len;
                let inward = DVec2::new(-along.y, along.x);
                // Corners first: plants and lamps stand there.
                let s = if rng.chance(0.6) {
                    [0.05, len - size.x - 0.05][rng.below(2)]
                } else {
                    rng.range(0.05, len - size.x - 0.05)
                };
                let origin = a + along * s + inward * 0.05;
                if self.place(&piece, origin, along, inward) {
                    if lamp {
                        let shade = piece[2];
                        let c = origin
                            + along * (shade.0.x + shade.1.x) / 2.0
                            + inward * (shade.0.y + shade.1.y) / 2.0;
                        self.lights.push(Light {
                            position: c.extend(shade.1.z - 0.15),
                            intensity: [0.8, 0.68, 0.5],
                            radius: 0.1,
                        });
                    }
                    break;
                }
            }
        }
    }

    /// Curtains on both sides of some windows, ceiling (or rail) to floor or sill.
    fn add_curtains(&mut self, rng: &mut Rng, palette: &Palette) {
        let windows: Vec<Opening> = self
            .openings
            .iter()
            .filter(|o| o.kind == OpeningKind::Window)
            .copied()
            .collect();
        for o in windows {
            if !rng.chance(0.6) {
                continue;
            }
            let material = self.materials.len();
            self.materials.push(material::curtain(rng, palette));
            let (a, b) = self.wall_ends(o.wall);
            let len = (b - a).length();
            let along = (b - a) / len;
            let inward = DVec2::new(-along.y, along.x);
            let width = rng.range(0.2, 0.45);
            let top = (o.z[1] + rng.range(0.05, 0.3)).min(self.height - 0.02);
            let bottom = if rng.chance(0.6) {
                0.02
            } else {
                (o.z[0] - 0.1).max(0.02)
            };
            let v = DVec3::new;
            for s0 in [o.s[0] - width * 0.6, o.s[1] - width * 0.4] {
                if s0 < 0.02 || s0 + width > len - 0.02 {
                    continue;
                }
                let piece = vec![(
                    v(0.0, 0.0, bottom),
                    v(width, rng.range(0.06, 0.12), top),
                    material,
                )];
                self.place(&piece, a + along * s0 + inward * 0.02, along, inward);
            }
        }
    }

    fn add_rugs(&mut self, rng: &mut Rng) {
        let (lo, hi) = self.bounds();
        for _ in 0..rng.below(3) {
            for _attempt in 0..20 {
                let size = DVec2::new(rng.range(1.0, 2.5), rng.range(0.7, 2.0));
                let min = DVec2::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
                let max = min + size;
                let corners = [min, DVec2::new(max.x, min.y), max, DVec2::new(min.x, max.y)];
                let overlaps = self
                    .rugs
                    .iter()
                    .any(|r| rects_overlap((r.min, r.max), (min, max), 0.05));
                if corners
                    .iter()
                    .all(|&c| self.inside(c) && self.wall_distance(c) > 0.15)
                    && !self
                        .polygon
                        .iter()
                        .any(|p| p.x > min.x && p.x < max.x && p.y > min.y && p.y < max.y)
                    && !overlaps
                {
                    let material = self.materials.len();
                    self.materials.push(material::rug(rng));
                    self.rugs.push(Rug { min, max, material });
                    break;
                }
            }
        }
    }

    /// Ceiling lights (each a visible glowing fixture, flush or pendant) and daylight: a soft
    /// light inside every window.
    fn add_lights(&mut self, rng: &mut Rng, daylight: f64) {
        let (lo, hi) = self.bounds();
        let count = rng.below(4);
        let warmth = rng.range(0.0, 0.4);
        let power = rng.range(1.2, 3.2) / count.max(1) as f64;
        let mut placed = 0;
        for _attempt in 0..200 {
            if placed == count {
                break;
            }
            let p = DVec2::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y));
            if !(self.inside(p) && self.wall_distance(p) > 0.4) {
                continue;
            }
            placed += 1;
            let glow = self.materials.len();
            self.materials.push(material::glow(rng, (2.0, 4.0)));
            let r = rng.range(0.1, 0.3);
            let (bottom, top) = if rng.chance(0.3) {
                // A pendant on a cord.
                let z = self.height - rng.range(0.5, 0.8);
                self.boxes.push(Cuboid {
                    min: (p - DVec2::splat(0.006)).extend(z + 0.15),
                    max: (p + DVec2::splat(0.006)).extend(self.height),
                    material: self.ceiling_material,
                });
                (z, z + 0.15)
            } else {
                (self.height - rng.range(0.03, 0.08), self.height)
            };
            self.boxes.push(Cuboid {
                min: (p - DVec2::splat(r)).extend(bottom),
                max: (p + DVec2::splat(r)).extend(top),
                material: glow,
            });
            self.lights.push(Light {
                position: p.extend(bottom - 0.05),
                intensity: [power * (1.0 + warmth), power, power * (1.0 - warmth)],
                radius: r,
            });
        }
        for o in self.openings.clone() {
            if o.kind != OpeningKind::Window {
                continue;
            }
            let (a, b) = self.wall_ends(o.wall);
            let along = (b - a).normalize();
            let inward = DVec2::new(-along.y, along.x);
            let c = a + along * (o.s[0] + o.s[1]) / 2.0 + inward * 0.5;
            let area = (o.s[1] - o.s[0]) * (o.z[1] - o.z[0]);
            let k = 0.35 * daylight * area;
            self.lights.push(Light {
                position: c.extend((o.z[0] + o.z[1]) / 2.0),
                intensity: [0.9 * k, 0.97 * k, 1.05 * k],
                radius: 0.4,
            });
        }
        if self.lights.is_empty() {
            // A room without lamps or windows is lit from the middle of its ceiling.
            let p = self.anchor;
            self.lights.push(Light {
                position: p.extend(self.height - 0.3),
                intensity: [1.5; 3],
                radius: 0.3,
            });
        }
    }

    /// Whether a plan point (world frame) is strictly inside the room.
    fn inside(&self, p: DVec2) -> bool {
        self.plan.contains(p - self.anchor)
    }

    /// Distance from a plan point (world frame) to the nearest wall.
    pub(crate) fn wall_distance(&self, p: DVec2) -> f64 {
        self.plan.wall_distance(p - self.anchor)
    }

    /// The polygon's bounding box.
    #[must_use]
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let lo = self
            .polygon
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, &p| m.min(p));
        let hi = self
            .polygon
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, &p| m.max(p));
        (lo, hi)
    }

    /// Whether a camera at `p` is inside the room, at least `clearance` from every wall and every
    /// piece of furniture (in plan for what stands below 1 m, in 3D for what hangs higher: ceiling
    /// lights), and between 0.3 m above the floor and 0.3 m below the ceiling.
    #[must_use]
    pub fn camera_free(&self, p: DVec3, clearance: f64) -> bool {
        let xy = p.truncate();
        p.z > 0.3
            && p.z < self.height - 0.3
            && self.inside(xy)
            && self.wall_distance(xy) >= clearance
            && self.boxes.iter().all(|b| {
                let (lo, hi) = footprint(b);
                let d = (lo - xy).max(xy - hi).max(DVec2::ZERO);
                let dz = (b.min.z - p.z).max(p.z - b.max.z).max(0.0);
                if b.min.z < 1.0 {
                    d.length() >= clearance
                } else {
                    d.length().hypot(dz) >= clearance
                }
            })
    }

    /// The room seen from a camera at `p` (world frame): [`Room`] in that camera's frame.
    ///
    /// # Errors
    /// [`Error::CameraOutsideRoom`] when `p` is not inside the room.
    pub fn room_from(&self, p: DVec3) -> Result<Room, Error> {
        let xy = p.truncate();
        let local: Vec<DVec2> = self.polygon.iter().map(|&q| q - xy).collect();
        Room::new(&local, -p.z, self.height - p.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_are_valid_and_varied() {
        let mut shapes = std::collections::HashMap::new();
        let mut corner_counts = std::collections::BTreeSet::new();
        for seed in 0..300 {
            let s = Scene::generate(seed);
            assert!(
                s.polygon.len() >= 4 && s.polygon.len() <= 12,
                "seed {seed}: {}",
                s.polygon.len()
            );
            assert!((2.4..3.3).contains(&s.height));
            let (lo, hi) = s.bounds();
            let size = hi - lo;
            assert!(
                size.x >= 2.5 - 1e-9 && size.x <= 8.0 && size.y >= 2.5 - 1e-9 && size.y <= 8.0,
                "seed {seed}: {size}"
            );
            assert!(!s.boxes.is_empty(), "seed {seed}: no furniture");
            assert!(
                s.openings.iter().any(|o| o.kind == OpeningKind::Door),
                "seed {seed}: no door"
            );
            *shapes.entry(format!("{:?}", s.shape)).or_insert(0) += 1;
            corner_counts.insert(s.polygon.len());
            // Counter-clockwise and simple: Room::new accepts it around an inside point.
            let inside_point = (0..1000)
                .map(|k| {
                    DVec2::new(
                        lo.x + size.x * ((k * 37 % 100) as f64 + 0.5) / 100.0,
                        lo.y + size.y * ((k * 61 % 100) as f64 + 0.5) / 100.0,
                    )
                })
                .find(|&p| s.inside(p))
                .unwrap();
            s.room_from(inside_point.extend(1.5)).unwrap();
        }
        assert!(shapes.len() == 5, "{shapes:?}");
        assert!(
            corner_counts.contains(&4) && corner_counts.contains(&12),
            "{corner_counts:?}"
        );
    }
}
