//! Procedural surface materials: albedo as a function of surface coordinates in metres.
//!
//! Every pattern has its colours, scale and layout randomized per scene, so no two rooms look
//! alike: wood planks, tiles and carpet for floors; paint, wallpaper (stripes, damask-like blots,
//! checks) and plaster for walls and ceilings; wood, fabric and lacquer for furniture; book
//! spines, leaves, curtain folds and lamp glow for the clutter; windows that show an exterior.
//! Palettes range from neutral and pastel to bold and dark rooms. A material may be glossy
//! (specular highlights of the lights) or emissive (window glass, lamp shades, ceiling lights).

use crate::rng::{Rng, fbm, hash3, value_noise};

/// Linear RGB in `[0, 1]`.
pub type Rgb = [f64; 3];

/// The kind of pattern a material draws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pattern {
    /// Floor planks: `width` across, `length` along, staggered, with grain and dark joints.
    Planks {
        /// Plank width, metres.
        width: f64,
        /// Plank length, metres.
        length: f64,
    },
    /// Square tiles of `size` with grout lines.
    Tiles {
        /// Tile edge, metres.
        size: f64,
    },
    /// Carpet: fine high-frequency noise.
    Carpet,
    /// Painted surface: almost flat, a faint roller texture.
    Paint,
    /// Vertical stripes of period `period`.
    Stripes {
        /// Stripe period, metres.
        period: f64,
    },
    /// Repeating soft blots on a grid of `period` (a damask-like wallpaper).
    Blots {
        /// Motif spacing, metres.
        period: f64,
    },
    /// Plaster: low-frequency mottling.
    Plaster,
    /// Wood grain along the first coordinate.
    Wood,
    /// Woven fabric: a fine cross-hatch.
    Fabric,
    /// A door leaf: wood with two recessed panels drawn as dark outlines.
    Door,
    /// A window: sky gradient (emissive) behind a frame with mullions.
    Window,
    /// A framed picture: colourful abstract noise inside a frame, over `[0, 1]²`.
    Art,
    /// A row of book spines along the first coordinate, each a few centimetres wide with its own
    /// colour and a dark gap.
    Spines,
    /// Foliage: dark and light green blotches at leaf scale.
    Leaves,
    /// Curtain folds: a soft vertical shading of `period`.
    Curtain {
        /// Fold period, metres.
        period: f64,
    },
    /// A light source seen directly (a lamp shade, a ceiling light): emits `emission`.
    Glow,
}

/// A material: a pattern, two colours and a noise seed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    /// The pattern.
    pub pattern: Pattern,
    /// Main colour.
    pub base: Rgb,
    /// Second colour (joints, stripes, grain).
    pub accent: Rgb,
    /// Noise seed.
    pub seed: u64,
    /// Specular strength in `[0, 1]` (0: matte).
    pub gloss: f64,
    /// Radiance of the emissive parts (window glass, [`Pattern::Glow`]) relative to the albedo.
    pub emission: f64,
}

/// Frame and mullions of a window, over `[0, 1]²`.
fn window_frame(s: f64, t: f64) -> bool {
    !(0.05..=0.95).contains(&s)
        || !(0.06..=0.94).contains(&t)
        || (s - 0.5).abs() < 0.02
        || (t - 0.55).abs() < 0.02
}

fn mix(a: Rgb, b: Rgb, t: f64) -> Rgb {
    [
        a[0] + (b[0] - a[0]) * t,
        a[1] + (b[1] - a[1]) * t,
        a[2] + (b[2] - a[2]) * t,
    ]
}

fn scale(a: Rgb, k: f64) -> Rgb {
    [a[0] * k, a[1] * k, a[2] * k]
}

/// `1` inside `[0, period)` except within `line` of a multiple of `period`, where it is `0`.
fn line_mask(x: f64, period: f64, line: f64) -> f64 {
    let f = x.rem_euclid(period);
    if f < line || f > period - line {
        0.0
    } else {
        1.0
    }
}

impl Material {
    /// Albedo at surface coordinates `(s, t)` (metres; doors and windows: `[0, 1]²` over the
    /// opening), each channel in `[0, 1]`.
    #[must_use]
    pub fn albedo(&self, s: f64, t: f64) -> Rgb {
        self.pattern_albedo(s, t).map(|x| x.clamp(0.0, 1.0))
    }

    fn pattern_albedo(&self, s: f64, t: f64) -> Rgb {
        let seed = self.seed;
        match self.pattern {
            Pattern::Planks { width, length } => {
                let row = (t / width).floor();
                let offset = hash3(row as i64, 0, seed) * length;
                let col = ((s + offset) / length).floor();
                let tone = 0.8 + 0.4 * hash3(row as i64, col as i64, seed ^ 1);
                let grain = fbm(s * 3.0, t * 40.0, seed, 3);
                let c = mix(self.base, self.accent, 0.6 * grain);
                let joint = line_mask(t, width, 0.004) * line_mask(s + offset, length, 0.004);
                scale(c, tone * (0.35 + 0.65 * joint))
            }
            Pattern::Tiles { size } => {
                let (i, j) = ((s / size).floor() as i64, (t / size).floor() as i64);
                let tone = 0.9 + 0.2 * hash3(i, j, seed);
                let c = if (i + j) % 2 == 0 {
                    self.base
                } else {
                    mix(self.base, self.accent, 0.25)
                };
                let grout = line_mask(s, size, 0.006) * line_mask(t, size, 0.006);
                mix(scale(self.accent, 0.8), scale(c, tone), grout)
            }
            Pattern::Carpet => {
                let n = fbm(s * 60.0, t * 60.0, seed, 2);
                let m = value_noise(s * 2.0, t * 2.0, seed ^ 7);
                scale(mix(self.base, self.accent, 0.3 * m), 0.8 + 0.35 * n)
            }
            Pattern::Paint => scale(self.base, 0.95 + 0.08 * fbm(s * 8.0, t * 8.0, seed, 2)),
            Pattern::Stripes { period } => {
                let phase = (s / period).rem_euclid(1.0);
                let band = if phase < 0.5 { 0.0 } else { 1.0 };
                scale(
                    mix(self.base, self.accent, 0.5 * band),
                    0.95 + 0.08 * value_noise(s * 10.0, t * 10.0, seed),
                )
            }
            Pattern::Blots { period } => {
                let (fs, ft) = (
                    (s / period).rem_euclid(1.0) - 0.5,
                    (t / period).rem_euclid(1.0) - 0.5,
                );
                let d = (fs * fs + ft * ft * 0.6).sqrt();
                let blot = (1.0 - (d / 0.32).min(1.0)).powf(0.7);
                mix(self.base, self.accent, 0.6 * blot)
            }
            Pattern::Plaster => scale(self.base, 0.9 + 0.15 * fbm(s * 1.5, t * 1.5, seed, 4)),
            Pattern::Wood => {
                let ring = (fbm(s * 2.0, t * 12.0, seed, 3) * 12.0).sin() * 0.5 + 0.5;
                mix(self.base, self.accent, 0.5 * ring)
            }
            Pattern::Fabric => {
                let weave = ((s * 600.0).sin() * (t * 600.0).sin()).abs();
                scale(
                    mix(self.base, self.accent, 0.2 * fbm(s * 5.0, t * 5.0, seed, 2)),
                    0.85 + 0.15 * weave,
                )
            }
            Pattern::Door => {
                // (s, t) in [0, 1]² over the leaf: two recessed panels.
                let inset = |x: f64, lo: f64, hi: f64| x > lo && x < hi;
                let frame = !(0.03..=0.97).contains(&s) || t > 0.985;
                let edge =
                    |x: f64, lo: f64, hi: f64| (x - lo).abs() < 0.012 || (x - hi).abs() < 0.012;
                let in_cols = inset(s, 0.15, 0.85);
                let panel_line = in_cols
                    && ((inset(t, 0.08, 0.45) && (edge(t, 0.08, 0.45) || edge(s, 0.15, 0.85)))
                        || (inset(t, 0.52, 0.92) && (edge(t, 0.52, 0.92) || edge(s, 0.15, 0.85))));
                let wood = mix(
                    self.base,
                    self.accent,
                    0.3 * fbm(s * 3.0, t * 25.0, seed, 3),
                );
                let handle = (s - 0.88).abs() < 0.025 && (t - 0.48).abs() < 0.012;
                if handle {
                    [0.75, 0.7, 0.55]
                } else if frame || panel_line {
                    scale(wood, 0.55)
                } else {
                    wood
                }
            }
            Pattern::Art => {
                if !(0.04..=0.96).contains(&s) || !(0.04..=0.96).contains(&t) {
                    return self.accent;
                }
                let channel = |k: u64| fbm(s * 3.0, t * 3.0, seed.wrapping_add(k * 101), 4);
                let blob = [channel(0), channel(1), channel(2)]
                    .map(|x| ((x - 0.5) * 2.5 + 0.5).clamp(0.0, 1.0));
                mix(self.base, blob, 0.8)
            }
            Pattern::Window => {
                // (s, t) in [0, 1]²: frame and mullions around glass showing the outside: sky
                // and clouds above a horizon, trees or buildings below it.
                if window_frame(s, t) {
                    return self.accent;
                }
                let horizon = 0.25 + 0.25 * hash3(0, 0, seed);
                let skyline = horizon + 0.25 * fbm(s * 2.5, 0.0, seed ^ 3, 3);
                if t > skyline {
                    let sky = mix(self.base, [0.95, 0.97, 1.0], t);
                    let cloud = fbm(s * 3.0, t * 2.0, seed, 3);
                    mix(sky, [1.0, 1.0, 1.0], (cloud - 0.55).max(0.0) * 1.5)
                } else if seed % 2 == 0 {
                    // Trees.
                    let leaves = fbm(s * 18.0, t * 18.0, seed ^ 5, 3);
                    mix([0.06, 0.16, 0.05], [0.35, 0.5, 0.2], leaves)
                } else {
                    // Buildings: facades with rows of windows.
                    let block = hash3((s * 6.0).floor() as i64, 0, seed);
                    let facade = mix([0.45, 0.42, 0.4], [0.8, 0.75, 0.68], block);
                    let lit = line_mask(s * 6.0, 0.25, 0.06) * line_mask(t * 8.0, 1.0, 0.35);
                    mix(facade, [0.2, 0.25, 0.3], 0.7 * lit)
                }
            }
            Pattern::Spines => {
                // Books 2–6 cm wide, each its own colour.
                let mut edge = 0.0;
                let mut k = 0i64;
                let s = s.rem_euclid(8.0);
                loop {
                    let width = 0.02 + 0.04 * hash3(k, 1, seed);
                    if s < edge + width || k > 400 {
                        let c = colour(
                            hash3(k, 2, seed),
                            0.25 + 0.6 * hash3(k, 3, seed),
                            0.2 + 0.7 * hash3(k, 4, seed),
                        );
                        let gap = (s - edge).min(edge + width - s) < 0.002;
                        let band = (t * 40.0 + hash3(k, 5, seed) * 9.0).sin() > 0.92;
                        return if gap {
                            scale(c, 0.3)
                        } else if band {
                            mix(c, [0.85, 0.75, 0.4], 0.6)
                        } else {
                            c
                        };
                    }
                    edge += width;
                    k += 1;
                }
            }
            Pattern::Leaves => {
                let n = fbm(s * 25.0, t * 25.0, seed, 3);
                scale(
                    mix(self.base, self.accent, n),
                    0.6 + 0.6 * value_noise(s * 60.0, t * 60.0, seed ^ 9),
                )
            }
            Pattern::Curtain { period } => {
                let fold = 0.5 + 0.5 * (s / period * core::f64::consts::TAU).sin();
                scale(
                    mix(
                        self.base,
                        self.accent,
                        0.15 * fbm(s * 20.0, t * 3.0, seed, 2),
                    ),
                    0.65 + 0.35 * fold,
                )
            }
            Pattern::Glow => self.base,
        }
    }

    /// The radiance an emissive point sends out (window glass, [`Pattern::Glow`]), linear RGB;
    /// `None` where the material is lit instead.
    #[must_use]
    pub fn emitted(&self, s: f64, t: f64) -> Option<Rgb> {
        let glows = match self.pattern {
            Pattern::Window => !window_frame(s, t),
            Pattern::Glow => true,
            _ => false,
        };
        glows.then(|| scale(self.albedo(s, t), self.emission))
    }
}

fn colour(hue: f64, saturation: f64, value: f64) -> Rgb {
    // HSV to RGB, hue in [0, 1).
    let h = (hue.rem_euclid(1.0)) * 6.0;
    let c = value * saturation;
    let x = c * (1.0 - ((h % 2.0) - 1.0).abs());
    let m = value - c;
    let (r, g, b) = match h as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [
        (r + m).clamp(0.0, 1.0),
        (g + m).clamp(0.0, 1.0),
        (b + m).clamp(0.0, 1.0),
    ]
}

/// A matte material.
const fn matte(pattern: Pattern, base: Rgb, accent: Rgb, seed: u64) -> Material {
    Material {
        pattern,
        base,
        accent,
        seed,
        gloss: 0.0,
        emission: 0.0,
    }
}

/// The colour scheme of a room: the walls' and the furniture's saturation and value ranges.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Palette {
    /// Wall saturation range.
    pub wall_saturation: (f64, f64),
    /// Wall value range.
    pub wall_value: (f64, f64),
    /// Furniture saturation range.
    pub saturation: (f64, f64),
    /// Furniture value range.
    pub value: (f64, f64),
}

impl Palette {
    /// One of five schemes: neutral, pastel, bold, dark or white-modern.
    pub fn random(rng: &mut Rng) -> Self {
        let (wall_saturation, wall_value, saturation, value) = match rng.below(5) {
            0 => ((0.03, 0.2), (0.55, 0.9), (0.1, 0.5), (0.2, 0.8)),
            1 => ((0.1, 0.35), (0.75, 0.95), (0.15, 0.45), (0.5, 0.95)),
            2 => ((0.35, 0.85), (0.35, 0.85), (0.5, 0.95), (0.3, 0.9)),
            3 => ((0.1, 0.6), (0.12, 0.4), (0.2, 0.7), (0.08, 0.5)),
            _ => ((0.0, 0.04), (0.85, 0.97), (0.0, 0.3), (0.05, 0.95)),
        };
        Self {
            wall_saturation,
            wall_value,
            saturation,
            value,
        }
    }
}

/// A floor material: planks, tiles, stone or carpet; planks, tiles and stone may be glossy.
pub fn floor(rng: &mut Rng) -> Material {
    let seed = rng.next_u64();
    let gloss = if rng.chance(0.55) {
        rng.range(0.15, 0.6)
    } else {
        0.0
    };
    let mut m = match rng.below(4) {
        0 => {
            let base = colour(
                rng.range(0.04, 0.12),
                rng.range(0.3, 0.8),
                rng.range(0.12, 0.75),
            );
            let pattern = Pattern::Planks {
                width: rng.range(0.09, 0.22),
                length: rng.range(0.8, 2.0),
            };
            matte(pattern, base, scale(base, rng.range(0.45, 0.75)), seed)
        }
        1 => {
            let base = colour(rng.unit(), rng.range(0.0, 0.4), rng.range(0.2, 0.95));
            let pattern = Pattern::Tiles {
                size: rng.range(0.2, 0.8),
            };
            matte(
                pattern,
                base,
                colour(rng.unit(), 0.1, rng.range(0.15, 0.7)),
                seed,
            )
        }
        2 => {
            // Polished stone or concrete: mottled, no joints.
            let base = colour(rng.unit(), rng.range(0.0, 0.15), rng.range(0.25, 0.85));
            let accent = scale(base, rng.range(0.6, 0.9));
            matte(Pattern::Plaster, base, accent, seed)
        }
        _ => {
            let base = colour(rng.unit(), rng.range(0.1, 0.7), rng.range(0.15, 0.75));
            let m = matte(Pattern::Carpet, base, colour(rng.unit(), 0.3, 0.5), seed);
            return m;
        }
    };
    m.gloss = gloss;
    m
}

/// A wall material in `palette`: paint, stripes or blots (wallpaper).
pub fn wall(rng: &mut Rng, palette: &Palette) -> Material {
    let seed = rng.next_u64();
    let (s0, s1) = palette.wall_saturation;
    let (v0, v1) = palette.wall_value;
    let base = colour(rng.unit(), rng.range(s0, s1), rng.range(v0, v1));
    let accent = colour(rng.unit(), rng.range(0.1, 0.6), rng.range(0.2, 0.9));
    let pattern = match rng.below(5) {
        0..=2 => Pattern::Paint,
        3 => Pattern::Stripes {
            period: rng.range(0.08, 0.4),
        },
        _ => Pattern::Blots {
            period: rng.range(0.25, 0.6),
        },
    };
    matte(pattern, base, accent, seed)
}

/// A ceiling material: plaster or paint, light.
pub fn ceiling(rng: &mut Rng) -> Material {
    let seed = rng.next_u64();
    let base = colour(rng.unit(), rng.range(0.0, 0.08), rng.range(0.7, 0.97));
    let pattern = if rng.chance(0.6) {
        Pattern::Plaster
    } else {
        Pattern::Paint
    };
    matte(pattern, base, base, seed)
}

/// A furniture material in `palette`: wood, fabric or lacquer (glossy paint).
pub fn furniture(rng: &mut Rng, palette: &Palette) -> Material {
    let seed = rng.next_u64();
    let (s0, s1) = palette.saturation;
    let (v0, v1) = palette.value;
    match rng.below(3) {
        0 => {
            let base = colour(
                rng.range(0.04, 0.12),
                rng.range(0.35, 0.8),
                rng.range(0.12, 0.7),
            );
            let mut m = matte(Pattern::Wood, base, scale(base, 0.7), seed);
            m.gloss = rng.range(0.0, 0.3);
            m
        }
        1 => {
            let base = colour(rng.unit(), rng.range(s0, s1), rng.range(v0, v1));
            matte(Pattern::Fabric, base, scale(base, 0.8), seed)
        }
        _ => {
            let base = colour(rng.unit(), rng.range(s0, s1), rng.range(v0, v1));
            let mut m = matte(Pattern::Paint, base, base, seed);
            m.gloss = rng.range(0.1, 0.5);
            m
        }
    }
}

/// A cushion or curtain fabric in `palette`: plain, striped or blotched cloth.
pub fn cloth(rng: &mut Rng, palette: &Palette) -> Material {
    let (s0, s1) = palette.saturation;
    let (v0, v1) = palette.value;
    let base = colour(rng.unit(), rng.range(s0, s1), rng.range(v0, v1));
    let accent = colour(rng.unit(), rng.range(0.2, 0.8), rng.range(0.2, 0.9));
    matte(Pattern::Fabric, base, accent, rng.next_u64())
}

/// A curtain: folded cloth.
pub fn curtain(rng: &mut Rng, palette: &Palette) -> Material {
    let mut m = cloth(rng, palette);
    m.pattern = Pattern::Curtain {
        period: rng.range(0.06, 0.15),
    };
    m
}

/// A row of books.
pub fn books(rng: &mut Rng) -> Material {
    matte(Pattern::Spines, [0.5; 3], [0.5; 3], rng.next_u64())
}

/// Foliage of a plant.
pub fn leaves(rng: &mut Rng) -> Material {
    let dark = colour(
        rng.range(0.22, 0.38),
        rng.range(0.5, 0.9),
        rng.range(0.1, 0.3),
    );
    let light = colour(
        rng.range(0.2, 0.32),
        rng.range(0.4, 0.8),
        rng.range(0.35, 0.7),
    );
    matte(Pattern::Leaves, dark, light, rng.next_u64())
}

/// A small object: a box, a pot, a vase (glossy paint of any colour).
pub fn object(rng: &mut Rng) -> Material {
    let base = colour(rng.unit(), rng.range(0.0, 0.9), rng.range(0.1, 0.95));
    let mut m = matte(Pattern::Paint, base, base, rng.next_u64());
    m.gloss = rng.range(0.0, 0.7);
    m
}

/// A light seen directly: a warm or neutral glow, its brightness drawn from `brightness`.
pub fn glow(rng: &mut Rng, brightness: (f64, f64)) -> Material {
    let base = colour(rng.range(0.08, 0.14), rng.range(0.0, 0.35), 1.0);
    let mut m = matte(Pattern::Glow, base, base, rng.next_u64());
    m.emission = rng.range(brightness.0, brightness.1);
    m
}

/// A door leaf material.
pub fn door(rng: &mut Rng) -> Material {
    let base = colour(
        rng.range(0.05, 0.12),
        rng.range(0.0, 0.7),
        rng.range(0.2, 0.95),
    );
    let mut m = matte(Pattern::Door, base, scale(base, 0.75), rng.next_u64());
    m.gloss = rng.range(0.0, 0.3);
    m
}

/// A picture material (ground and frame colours).
pub fn art(rng: &mut Rng) -> Material {
    let base = colour(rng.unit(), rng.range(0.2, 0.9), rng.range(0.2, 0.95));
    let frame = colour(
        rng.range(0.05, 0.12),
        rng.range(0.0, 0.6),
        rng.range(0.05, 0.85),
    );
    let mut m = matte(Pattern::Art, base, frame, rng.next_u64());
    m.gloss = rng.range(0.0, 0.4);
    m
}

/// A mirror's frame: wood, black, white or brass, a little glossy.
pub fn frame(rng: &mut Rng) -> Material {
    let base = match rng.below(4) {
        0 => colour(
            rng.range(0.05, 0.1),
            rng.range(0.4, 0.7),
            rng.range(0.15, 0.55),
        ),
        1 => [0.03, 0.03, 0.03],
        2 => [0.8, 0.8, 0.78],
        _ => colour(0.12, 0.6, rng.range(0.45, 0.7)),
    };
    let mut m = matte(Pattern::Paint, base, scale(base, 0.8), rng.next_u64());
    m.gloss = rng.range(0.1, 0.5);
    m
}

/// A rug material: bold carpet, stripes or blots.
pub fn rug(rng: &mut Rng) -> Material {
    let base = colour(rng.unit(), rng.range(0.2, 0.9), rng.range(0.15, 0.85));
    let accent = colour(rng.unit(), rng.range(0.2, 0.9), rng.range(0.1, 0.9));
    let pattern = match rng.below(3) {
        0 => Pattern::Carpet,
        1 => Pattern::Stripes {
            period: rng.range(0.1, 0.4),
        },
        _ => Pattern::Blots {
            period: rng.range(0.2, 0.5),
        },
    };
    matte(pattern, base, accent, rng.next_u64())
}

/// A window material: the outside (sky, trees or buildings) `daylight` times brighter than
/// white paper, behind a frame.
pub fn window(rng: &mut Rng, daylight: f64) -> Material {
    let sky = colour(
        rng.range(0.55, 0.62),
        rng.range(0.15, 0.6),
        rng.range(0.75, 1.0),
    );
    let frame = colour(rng.unit(), rng.range(0.0, 0.2), rng.range(0.1, 0.95));
    let mut m = matte(Pattern::Window, sky, frame, rng.next_u64());
    m.emission = daylight;
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn albedo_stays_in_range_for_every_material() {
        let mut rng = Rng::new(5);
        for k in 0..200 {
            let palette = Palette::random(&mut rng);
            let m = match k % 13 {
                0 => floor(&mut rng),
                1 => wall(&mut rng, &palette),
                2 => ceiling(&mut rng),
                3 => furniture(&mut rng, &palette),
                4 => door(&mut rng),
                5 => window(&mut rng, 3.0),
                6 => art(&mut rng),
                7 => rug(&mut rng),
                8 => cloth(&mut rng, &palette),
                9 => curtain(&mut rng, &palette),
                10 => books(&mut rng),
                11 => leaves(&mut rng),
                _ => object(&mut rng),
            };
            for q in 0..50 {
                let (s, t) = (q as f64 * 0.0731, q as f64 * 0.0193);
                let c = m.albedo(s, t);
                assert!(
                    c.iter().all(|x| (0.0..=1.0).contains(x)),
                    "{m:?} at ({s}, {t}): {c:?}"
                );
            }
        }
    }
}
