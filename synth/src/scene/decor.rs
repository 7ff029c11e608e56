//! Decor: the clutter of real rooms on the furniture's surfaces and the floor, curtains, rugs.

use pnvs_core::{DVec2, DVec3};

use super::furniture::{Piece, Surface, rects_overlap};
use super::*;

impl Scene {
    /// Objects along each surface: rows of books, boxes, vases, small plants and table lamps.
    pub(super) fn add_clutter(&mut self, rng: &mut Rng, surfaces: &[Surface]) {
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
    pub(super) fn add_floor_objects(&mut self, rng: &mut Rng, palette: &Palette) {
        let pot = self.materials.len();
        self.materials.push(material::object(rng));
        let leaves = self.materials.len();
        self.materials.push(material::leaves(rng));
        let metal = self.materials.len();
        self.materials.push(material::furniture(rng, palette));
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
                let Some((a, along, inward, len)) = self.random_wall(rng, size.x + 0.1) else {
                    continue;
                };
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
    pub(super) fn add_curtains(&mut self, rng: &mut Rng, palette: &Palette) {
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

    pub(super) fn add_rugs(&mut self, rng: &mut Rng) {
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
}
