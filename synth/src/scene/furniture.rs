//! The furniture catalogue (beds, tables, sofas, cabinets, shelves, chairs; kitchen runs,
//! wardrobes and stools with [`super::Furnishing::WithKitchens`], built from boxes) and where
//! pieces stand: against the walls, clear of each other and of the openings.

use pnvs_core::{DVec2, DVec3};

use super::*;

/// Footprint rectangle (min, max) of a cuboid.
pub(super) fn footprint(b: &Cuboid) -> (DVec2, DVec2) {
    (b.min.truncate(), b.max.truncate())
}

pub(super) fn rects_overlap(a: (DVec2, DVec2), b: (DVec2, DVec2), gap: f64) -> bool {
    a.0.x < b.1.x + gap && b.0.x < a.1.x + gap && a.0.y < b.1.y + gap && b.0.y < a.1.y + gap
}

/// A horizontal surface objects can stand on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Surface {
    pub(super) min: DVec2,
    pub(super) max: DVec2,
    /// Height of the surface above the floor.
    pub(super) z: f64,
    /// Free height above it.
    pub(super) free: f64,
}

/// A piece of furniture in its local frame: x along the wall, y away from it, z up.
pub(super) type Piece = Vec<(DVec3, DVec3, usize)>;

/// Four square legs of side `leg` and height `h`, `inset` from the corners of a `w × d`
/// footprint.
fn legs(w: f64, d: f64, inset: f64, leg: f64, h: f64, material: usize) -> Piece {
    [
        (inset, inset),
        (w - inset - leg, inset),
        (inset, d - inset - leg),
        (w - inset - leg, d - inset - leg),
    ]
    .into_iter()
    .map(|(x, y)| {
        (
            DVec3::new(x, y, 0.0),
            DVec3::new(x + leg, y + leg, h),
            material,
        )
    })
    .collect()
}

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
    piece.extend(legs(w, d, 0.03, leg, h - 0.04, wood));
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
    piece.extend(legs(w, w, 0.0, leg, h, wood));
    (piece, DVec2::new(w, w))
}

/// A kitchen run against a wall: a recessed plinth, base units, a worktop with a small
/// overhang and, in most, wall units above. The run hides the floor–wall line along its whole
/// length, as kitchens do in real panoramas.
fn kitchen(rng: &mut Rng, body: usize, top: usize, ceiling: f64) -> (Piece, DVec2) {
    let (w, d) = (rng.range(1.2, 3.2), rng.range(0.58, 0.65));
    let v = DVec3::new;
    let mut piece = vec![
        (v(0.0, 0.0, 0.0), v(w, d - 0.07, 0.1), body),
        (v(0.0, 0.0, 0.1), v(w, d, 0.87), body),
        (v(0.0, 0.0, 0.87), v(w, d + 0.03, 0.91), top),
    ];
    if rng.chance(0.7) {
        let bottom = rng.range(1.42, 1.56);
        let high = (ceiling - rng.range(0.25, 0.5)).min(2.25);
        if high > bottom + 0.4 {
            piece.push((v(0.0, 0.0, bottom), v(w, rng.range(0.3, 0.37), high), body));
        }
    }
    (piece, DVec2::new(w, d + 0.03))
}

/// A wardrobe against a wall, its two doors split by a dark gap.
fn wardrobe(rng: &mut Rng, wood: usize, gap: usize, ceiling: f64) -> (Piece, DVec2) {
    let (w, d) = (rng.range(0.9, 2.0), rng.range(0.55, 0.65));
    let h = rng.range(1.9, 2.3).min(ceiling - 0.1);
    let v = DVec3::new;
    (
        vec![
            (v(0.0, 0.0, 0.0), v(w, d, h), wood),
            (
                v(0.5 * w - 0.006, d, 0.05),
                v(0.5 * w + 0.006, d + 0.004, h - 0.05),
                gap,
            ),
        ],
        DVec2::new(w, d + 0.004),
    )
}

/// A bar stool: a seat on four thin legs with a footrest.
fn stool(rng: &mut Rng, wood: usize) -> (Piece, DVec2) {
    let (w, h) = (rng.range(0.32, 0.4), rng.range(0.6, 0.78));
    let v = DVec3::new;
    let leg = 0.03;
    let mut piece = vec![
        (v(0.0, 0.0, h), v(w, w, h + 0.05), wood),
        (v(0.0, 0.0, 0.3), v(w, leg, 0.33), wood),
        (v(0.0, w - leg, 0.3), v(w, w, 0.33), wood),
    ];
    piece.extend(legs(w, w, 0.0, leg, h, wood));
    (piece, DVec2::new(w, w))
}

impl Scene {
    /// Kitchen runs, wardrobes and bar stools ([`super::Furnishing::WithKitchens`]): the pieces
    /// that hide the floor–wall line in real rooms, labelled, as all furniture is, with the
    /// true boundary behind them. Placed before the other furniture; returns the surfaces
    /// clutter can stand on.
    pub(super) fn add_kitchen(&mut self, rng: &mut Rng, palette: &Palette) -> Vec<Surface> {
        let first = self.boxes.len();
        let body = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let top = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let gap = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let ceiling = self.height;
        let pieces = [
            (0.6, kitchen(rng, body, top, ceiling)),
            (0.5, wardrobe(rng, top, gap, ceiling)),
        ];
        let mut run = None;
        for (chance, (piece, size)) in pieces {
            if !rng.chance(chance) {
                continue;
            }
            for _attempt in 0..12 {
                let Some((a, along, inward, len)) = self.random_wall(rng, size.x + 0.1) else {
                    continue;
                };
                let origin = a + along * rng.range(0.05, len - size.x - 0.05) + inward * 0.01;
                if self.place(&piece, origin, along, inward) {
                    run = run.or(Some((origin, along, inward, size)));
                    break;
                }
            }
        }
        // Stools in front of the first piece placed (the kitchen run when there is one), or in
        // the open.
        let (lo, hi) = self.bounds();
        for _ in 0..rng.below(4) {
            for _attempt in 0..12 {
                let (piece, size) = stool(rng, top);
                let origin = match run {
                    Some((o, along, inward, s)) => {
                        o + along * rng.range(0.0, (s.x - size.x).max(0.0))
                            + inward * (s.y + rng.range(0.15, 0.5))
                    }
                    None => DVec2::new(rng.range(lo.x, hi.x), rng.range(lo.y, hi.y)),
                };
                let turn = [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y][rng.below(4)];
                if self.place(&piece, origin, turn, DVec2::new(-turn.y, turn.x)) {
                    break;
                }
            }
        }
        self.surfaces(first)
    }
}

impl Scene {
    /// Whether an axis-aligned footprint is inside the room, clear of other furniture and of
    /// doors.
    pub(super) fn footprint_free(&self, lo: DVec2, hi: DVec2) -> bool {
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
    pub(super) fn place(
        &mut self,
        piece: &Piece,
        origin: DVec2,
        along: DVec2,
        inward: DVec2,
    ) -> bool {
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
    pub(super) fn add_furniture(&mut self, rng: &mut Rng, palette: &Palette) -> Vec<Surface> {
        let wood = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let fabric = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let other = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
        let cushions = self.materials.len();
        self.materials.push(material::cloth(rng, palette));
        let first = self.boxes.len();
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
                let Some((a, along, inward, len)) = self.random_wall(rng, size.x + 0.1) else {
                    continue;
                };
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
    pub(super) fn surfaces(&self, first: usize) -> Vec<Surface> {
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
}
