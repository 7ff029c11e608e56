//! Lights: ceiling lights and daylight through the windows.

use pnvs_core::DVec2;

use super::*;

impl Scene {
    /// Ceiling lights (each a visible glowing fixture, flush or pendant) and daylight: a soft
    /// light inside every window.
    pub(super) fn add_lights(&mut self, rng: &mut Rng, daylight: f64) {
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
}
