//! Room shapes: Manhattan floor plans (rectangle, L, T, U and more) and the doors and windows in
//! their walls.

use pnvs_core::DVec2;

use super::furniture::rects_overlap;
use super::*;

/// A rectangle `[0, w] × [0, d]` with up to four corner notches and one edge notch, walked
/// counter-clockwise.
pub(super) fn manhattan_polygon(rng: &mut Rng, w: f64, d: f64) -> (Vec<DVec2>, ShapeKind) {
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

impl Scene {
    /// A wall drawn at random, if it is at least `length` long: its start, the unit direction
    /// along it, the inward normal, and its length.
    pub(super) fn random_wall(
        &self,
        rng: &mut Rng,
        length: f64,
    ) -> Option<(DVec2, DVec2, DVec2, f64)> {
        let (a, b) = self.wall_ends(rng.below(self.polygon.len()));
        let len = (b - a).length();
        if len < length {
            return None;
        }
        let along = (b - a) / len;
        Some((a, along, DVec2::new(-along.y, along.x), len))
    }

    pub(super) fn wall_ends(&self, k: usize) -> (DVec2, DVec2) {
        (self.polygon[k], self.polygon[(k + 1) % self.polygon.len()])
    }

    /// A span `width` long on wall `k` (`len` long), 0.2 m from its ends and from the openings
    /// already on it, if the draw finds one.
    fn free_span(&self, rng: &mut Rng, k: usize, len: f64, width: f64) -> Option<[f64; 2]> {
        if len < width + 0.4 {
            return None;
        }
        let s0 = rng.range(0.2, len - width - 0.2);
        let s = [s0, s0 + width];
        let taken = self
            .openings
            .iter()
            .any(|o| o.wall == k && o.s[0] < s[1] + 0.2 && s[0] < o.s[1] + 0.2);
        (!taken).then_some(s)
    }

    /// Whether furniture stands in front of the rectangle `s` along wall `k`, `z` above the
    /// floor (within 0.4 m of the wall and higher than its bottom edge).
    fn hidden(&self, k: usize, s: [f64; 2], z: [f64; 2]) -> bool {
        let (a, b) = self.wall_ends(k);
        let along = (b - a).normalize();
        let normal = DVec2::new(-along.y, along.x);
        let (p, q) = (a + along * s[0], a + along * s[1] + normal * 0.4);
        let front = (p.min(q), p.max(q));
        self.boxes.iter().any(|b| {
            rects_overlap(footprint(b), front, 0.0) && b.max.z > z[0] + 0.05 && b.min.z < z[1]
        })
    }

    /// Hangs one to three framed mirrors on free stretches of wall: full length, above a
    /// dresser's height, or wide, as bedrooms, halls and bathrooms have them.
    pub(super) fn add_mirrors(&mut self, rng: &mut Rng) {
        let n = self.polygon.len();
        for _ in 0..1 + rng.below(3) {
            for _attempt in 0..30 {
                let k = rng.below(n);
                let (a, b) = self.wall_ends(k);
                let len = (b - a).length();
                let kind = rng.unit();
                let (width, z) = if kind < 0.3 {
                    let bottom = rng.range(0.05, 0.3);
                    (rng.range(0.45, 0.8), [bottom, bottom + rng.range(1.4, 1.9)])
                } else if kind < 0.8 {
                    let bottom = rng.range(0.8, 1.2);
                    (rng.range(0.6, 1.5), [bottom, bottom + rng.range(0.7, 1.2)])
                } else {
                    let bottom = rng.range(0.8, 1.0);
                    (rng.range(1.5, 2.5), [bottom, bottom + rng.range(0.9, 1.2)])
                };
                let z = [z[0], z[1].min(self.height - 0.15)];
                let Some(s) = self.free_span(rng, k, len, width) else {
                    continue;
                };
                if self.hidden(k, s, z) {
                    continue;
                }
                let material = self.materials.len();
                self.materials.push(material::frame(rng));
                self.openings.push(Opening {
                    wall: k,
                    s,
                    z,
                    kind: OpeningKind::Mirror,
                    material,
                });
                break;
            }
        }
    }

    pub(super) fn add_openings(&mut self, rng: &mut Rng, daylight: f64) {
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
                        OpeningKind::Picture | OpeningKind::Mirror => {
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
                    let Some(s) = self.free_span(rng, k, len, width) else {
                        continue;
                    };
                    let material = self.materials.len();
                    self.materials.push(match kind {
                        OpeningKind::Door => material::door(rng),
                        OpeningKind::Window => material::window(rng, daylight),
                        OpeningKind::Picture | OpeningKind::Mirror => material::art(rng),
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
}
