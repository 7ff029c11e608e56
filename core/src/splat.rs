//! Forward splatting with a soft z-buffer: the paper's Eq. (4).
//!
//! Each source pixel — its centre direction `d(u_s, v_s)` and its depth `D_s` — is the point
//! `P = D_s·d`; moved into the target camera frame (`P − t`) it lands at a continuous target
//! position (the warp map of [`Warp`]). Its feature vector is splatted onto the four
//! target pixel centres around that position with bilinear weights `b`, each times a z-buffer
//! weight (a weight below `f32::MIN_POSITIVE` counts as zero: subnormals lack the precision the
//! normalization needs), and
//!
//! `F_t = Σ w·F_s / (Σ w + ε)`,  `w = b · z(D)`.
//!
//! - [`ZBuffer::Soft`] (the paper, default): `z(D) = exp(−D / d_max)`, `d_max = 10` m.
//! - [`ZBuffer::Softmax`]: `z(D) = exp(−max(D − D_near, 0) / τ)`, `D_near` the target pixel's
//!   z-buffer depth (below): softmax splatting relative to the surface that owns the pixel, so small
//!   temperatures neither underflow nor let a neighbour's bilinear tail outweigh the owner.
//! - [`ZBuffer::Hard`]: each point goes to its nearest target pixel only (`b = 1`) and only the
//!   nearest points there count (classic point z-buffer).
//!
//! The z-buffer depth of a target pixel is the smallest `D` among the points whose nearest target
//! pixel it is (a classic point z-buffer); [`splat`] returns it.
//!
//! `D` is the point's distance from the target camera `|P − t|` by default
//! ([`WeightDepth::Target`]: what decides occlusion in the new view) or the paper's literal source
//! depth `D_s` ([`WeightDepth::Source`]).
//!
//! Neighbours wrap horizontally across the seam; across a pole, row `−1` of column `i` is row `0`
//! of column `i + W/2 (mod W)` (and likewise below the last row). Source pixels with a non-finite or
//! non-positive depth, a feature that is not finite or exceeds [`MAX_FEATURE`] in magnitude, or
//! that land on the target camera are skipped and counted in [`SplatStats`]. Source and target grids are independent `W = 2H` sizes.
//!
//! Nothing allocates: the caller owns every buffer, and the work runs in tiles of up to 1024
//! source pixels of one row, so each channel is read and scattered with good locality.

use glam::DVec3;

use crate::error::{self, Buffer, Error, Param};
use crate::{FeatureMapMut, FeatureMapRef, Warp, math};

/// The z-buffer that resolves many source points landing on one target pixel.
///
/// # Examples
/// ```
/// use pnvs_core::{SplatOptions, ZBuffer};
/// assert_eq!(SplatOptions::default().zbuffer, ZBuffer::Soft { d_max: 10.0 });
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum ZBuffer {
    /// The paper's soft z-buffer `exp(−D / d_max)` (metres).
    Soft {
        /// Depth scale `d_max`, metres (the paper: 10).
        d_max: f32,
    },
    /// Softmax splatting `exp(−(D − D_min) / τ)`.
    Softmax {
        /// Temperature `τ`, metres.
        temperature: f32,
    },
    /// Nearest target pixel, nearest point wins.
    Hard,
}

/// Which depth the z-buffer weighs.
///
/// # Examples
/// ```
/// use pnvs_core::{SplatOptions, WeightDepth};
/// assert_eq!(SplatOptions::default().weight_depth, WeightDepth::Target);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum WeightDepth {
    /// Distance of the point from the target camera, `|P − t|` (default).
    #[default]
    Target,
    /// The source depth `D_s` (the paper's Eq. 4 as written).
    Source,
}

/// Options of [`splat`].
///
/// # Examples
/// ```
/// use pnvs_core::{SplatOptions, ZBuffer};
/// let hard = SplatOptions { zbuffer: ZBuffer::Hard, ..SplatOptions::default() };
/// assert_eq!(hard.epsilon, 1e-8);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SplatOptions {
    /// The z-buffer (default: soft, `d_max = 10` m).
    pub zbuffer: ZBuffer,
    /// Which depth the z-buffer weighs (default: target distance).
    pub weight_depth: WeightDepth,
    /// `ε` of the normalization (default `1e-8`).
    pub epsilon: f32,
}

impl Default for SplatOptions {
    fn default() -> Self {
        Self {
            zbuffer: ZBuffer::Soft { d_max: 10.0 },
            weight_depth: WeightDepth::Target,
            epsilon: 1e-8,
        }
    }
}

/// The caller's buffers that [`splat`] overwrites, all on the target grid.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, SplatOutput};
/// let mut features = FeatureMap::zeros(8, 4, 8).unwrap();
/// let (mut weights, mut depth) = (vec![0.0; 32], vec![0.0; 32]);
/// let out = SplatOutput { features: features.view_mut(), weights: &mut weights, depth: &mut depth };
/// assert_eq!(out.features.channels(), 8);
/// ```
#[derive(Debug)]
pub struct SplatOutput<'a> {
    /// `F_t`, with the source's channel count.
    pub features: FeatureMapMut<'a>,
    /// `Σ w` per target pixel (`H_t·W_t`): zero where nothing landed (the hole mask).
    pub weights: &'a mut [f32],
    /// Per target pixel (`H_t·W_t`), the z-buffer depth: the smallest `D` among the points whose
    /// nearest target pixel it is, metres; `0` where there is none (the on-disk "no reading").
    pub depth: &'a mut [f32],
}

/// What [`splat`] did with the source pixels.
///
/// # Examples
/// ```
/// use pnvs_core::{splat, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// let src = [1.0f32; 8];
/// let depth = [1.0, f32::NAN, 2.0, 0.0, 1.0, 1.0, 1.0, 1.0];
/// let mut out = FeatureMap::zeros(1, 2, 4).unwrap();
/// let (mut w, mut z) = (vec![0.0; 8], vec![0.0; 8]);
/// let stats = splat(FeatureMapRef::from_slice(&src, 1, 2, 4).unwrap(), &depth, glam::DVec3::ZERO,
///     SplatOutput { features: out.view_mut(), weights: &mut w, depth: &mut z }, SplatOptions::default()).unwrap();
/// assert_eq!((stats.splatted, stats.bad_depth), (6, 2));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SplatStats {
    /// Pixels splatted.
    pub splatted: usize,
    /// Pixels skipped for a non-finite or non-positive depth.
    pub bad_depth: usize,
    /// Pixels skipped for a feature value that is not finite or exceeds [`MAX_FEATURE`].
    pub bad_feature: usize,
    /// Pixels skipped because their point is at the target camera.
    pub at_camera: usize,
}

/// Source pixels per tile: a row segment of up to 1024 pixels. Its geometry is computed once,
/// then each channel is scattered for the whole tile, reading the channel's row contiguously (the
/// planes lie a power-of-two stride apart, and switching between them per point thrashes caches).
/// The tile's scratch takes about 62 KB of stack.
const TILE: usize = 1024;

/// Largest feature magnitude splatted: larger (or non-finite) values are skipped as bad, so sums
/// of many weighted features cannot overflow `f32`.
///
/// # Examples
/// ```
/// use pnvs_core::{splat, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput, MAX_FEATURE};
/// let src = [1.0f32, MAX_FEATURE * 2.0];
/// let mut out = FeatureMap::zeros(1, 1, 2).unwrap();
/// let (mut w, mut z) = (vec![0.0; 2], vec![0.0; 2]);
/// let stats = splat(FeatureMapRef::from_slice(&src, 1, 1, 2).unwrap(), &[1.0, 1.0], glam::DVec3::ZERO,
///     SplatOutput { features: out.view_mut(), weights: &mut w, depth: &mut z }, SplatOptions::default()).unwrap();
/// assert_eq!(stats.bad_feature, 1);
/// ```
pub const MAX_FEATURE: f32 = 1e30;

/// Per-tile scratch: where each source pixel of a tile goes.
struct Footprints {
    /// Source pixel index (row-major) of each tile point.
    source: [u32; TILE],
    index: [[u32; 4]; TILE],
    bilinear: [[f32; 4]; TILE],
    nearest: [u32; TILE],
    depth: [f32; TILE],
    ok: [bool; TILE],
}

/// The target pixels and bilinear weights around continuous position `(u, v)`.
#[inline]
fn neighbours(u: f64, v: f64, w: usize, h: usize) -> ([u32; 4], [f32; 4]) {
    let x = u - 0.5;
    let y = v - 0.5;
    let (fi, fj) = (math::floor(x), math::floor(y));
    let (fx, fy) = ((x - fi) as f32, (y - fj) as f32);
    let (i0, j0) = (fi as i64, fj as i64);
    let (wi, hi) = (w as i64, h as i64);
    let at = |i: i64, j: i64| -> u32 {
        let (i, j) = if j < 0 {
            (i + wi / 2, -1 - j)
        } else if j >= hi {
            (i + wi / 2, 2 * hi - 1 - j)
        } else {
            (i, j)
        };
        (j * wi + i.rem_euclid(wi)) as u32
    };
    (
        [
            at(i0, j0),
            at(i0 + 1, j0),
            at(i0, j0 + 1),
            at(i0 + 1, j0 + 1),
        ],
        [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ],
    )
}

/// The nearest target pixel of continuous position `(u, v)`.
#[inline]
fn nearest(u: f64, v: f64, w: usize, h: usize) -> u32 {
    let i = (math::floor(u) as i64).rem_euclid(w as i64) as usize;
    let j = (math::floor(v) as i64).clamp(0, h as i64 - 1) as usize;
    (j * w + i) as u32
}

fn check_options(options: &SplatOptions) -> Result<(), Error> {
    let positive = |x: f32, param| {
        if !x.is_finite() {
            Err(Error::NonFinite(param))
        } else if x <= 0.0 {
            Err(Error::OutOfRange(param))
        } else {
            Ok(())
        }
    };
    match options.zbuffer {
        ZBuffer::Soft { d_max } => positive(d_max, Param::DMax)?,
        ZBuffer::Softmax { temperature } => positive(temperature, Param::Temperature)?,
        ZBuffer::Hard => {}
    }
    if !options.epsilon.is_finite() {
        return Err(Error::NonFinite(Param::Epsilon));
    }
    if options.epsilon < 0.0 {
        return Err(Error::OutOfRange(Param::Epsilon));
    }
    Ok(())
}

/// Splats `source` (any channel count) with per-pixel depth `depth` (metres, `H_s·W_s`, the
/// distance from the source camera) into the view of a camera moved by `translation` (metres,
/// source camera frame). See the module docs for the formula and conventions.
///
/// All of `out` is overwritten. Returns what happened to the source pixels.
///
/// # Errors
/// [`Error::Grid`] unless both maps are `W = 2H`; [`Error::Channels`] for differing channel
/// counts; [`Error::BufferLength`] for a `depth`, `weights` or `depth` output of the wrong length;
/// [`Error::NonFinite`] for a non-finite translation; [`Error::NonFinite`] /
/// [`Error::OutOfRange`] for invalid options. Bad per-pixel values are skipped, not errors.
///
/// # Examples
/// ```
/// use pnvs_core::{splat, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// use glam::DVec3;
/// let (h, w) = (16, 32);
/// let image = vec![0.5f32; h * w];
/// let depth = vec![2.0f32; h * w];
/// let mut out = FeatureMap::zeros(1, h, w).unwrap();
/// let (mut weights, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
/// let stats = splat(
///     FeatureMapRef::from_slice(&image, 1, h, w).unwrap(),
///     &depth,
///     DVec3::ZERO,
///     SplatOutput { features: out.view_mut(), weights: &mut weights, depth: &mut zbuf },
///     SplatOptions::default(),
/// )
/// .unwrap();
/// assert_eq!(stats.splatted, h * w);
/// assert!(out.as_slice().iter().all(|&x| (x - 0.5).abs() < 1e-6));
/// assert!(zbuf.iter().all(|&d| (d - 2.0).abs() < 1e-6));
/// ```
pub fn splat(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    translation: DVec3,
    out: SplatOutput<'_>,
    options: SplatOptions,
) -> Result<SplatStats, Error> {
    let SplatOutput {
        features: mut target,
        weights,
        depth: zbuf,
    } = out;
    let src_grid = source.grid()?;
    let dst_grid = target.grid()?;
    error::channels(Buffer::SplatTarget, target.channels(), source.channels())?;
    error::length(Buffer::SourceDepth, depth.len(), source.plane_len())?;
    error::length(Buffer::SplatWeights, weights.len(), target.plane_len())?;
    error::length(Buffer::SplatDepth, zbuf.len(), target.plane_len())?;
    check_options(&options)?;
    let warp = Warp::new(src_grid, dst_grid, translation)?;

    target.as_mut_slice().fill(0.0);
    weights.fill(0.0);
    zbuf.fill(f32::INFINITY);

    let mut pass = Pass {
        source,
        depth,
        warp,
        options,
        target,
        weights,
        zbuf,
        stats: SplatStats::default(),
    };
    if !matches!(options.zbuffer, ZBuffer::Soft { .. }) {
        pass.run(Stage::NearestDepth);
    }
    pass.run(Stage::Accumulate);
    let Pass {
        mut target,
        weights,
        zbuf,
        stats,
        ..
    } = pass;

    let eps = options.epsilon;
    let n = weights.len();
    for plane in target.as_mut_slice().chunks_exact_mut(n) {
        for (x, &w) in plane.iter_mut().zip(weights.iter()) {
            let denom = w + eps;
            *x = if denom > 0.0 { *x / denom } else { 0.0 };
        }
    }
    for d in zbuf.iter_mut() {
        if *d == f32::INFINITY {
            *d = 0.0;
        }
    }
    Ok(stats)
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Stage {
    /// Only fill the z-buffer (first pass of the hard and softmax modes).
    NearestDepth,
    /// Accumulate weights and features (and, for the soft mode, the z-buffer).
    Accumulate,
}

struct Pass<'s, 't> {
    source: FeatureMapRef<'s>,
    depth: &'s [f32],
    warp: Warp,
    options: SplatOptions,
    target: FeatureMapMut<'t>,
    weights: &'t mut [f32],
    zbuf: &'t mut [f32],
    stats: SplatStats,
}

impl Pass<'_, '_> {
    fn run(&mut self, stage: Stage) {
        let (sw, sh) = (self.source.width(), self.source.height());
        let grid = self.warp.source();
        let mut sin_lon = [0.0; TILE];
        let mut cos_lon = [0.0; TILE];
        let mut fp = Footprints {
            source: [0; TILE],
            index: [[0; 4]; TILE],
            bilinear: [[0.0; 4]; TILE],
            nearest: [0; TILE],
            depth: [0.0; TILE],
            ok: [false; TILE],
        };
        for i0 in (0..sw).step_by(TILE) {
            let n = TILE.min(sw - i0);
            for k in 0..n {
                (sin_lon[k], cos_lon[k]) = math::sin_cos(grid.lon_of_u((i0 + k) as f64 + 0.5));
            }
            for j in 0..sh {
                let (st, ct) = math::sin_cos(grid.lat_of_v(j as f64 + 0.5));
                for k in 0..n {
                    let pixel = j * sw + i0 + k;
                    let dir = DVec3::new(ct * sin_lon[k], ct * cos_lon[k], st);
                    fp.source[k] = pixel as u32;
                    self.footprint(&mut fp, k, dir, self.depth[pixel], stage);
                }
                self.check_features(&mut fp, n, stage);
                match stage {
                    Stage::NearestDepth => self.nearest_depth(&fp, n),
                    Stage::Accumulate => self.accumulate(&mut fp, n),
                }
            }
        }
    }

    /// Where tile point `k` goes (sets `fp.ok[k] = false` when it is skipped).
    #[inline]
    fn footprint(&mut self, fp: &mut Footprints, k: usize, dir: DVec3, d: f32, stage: Stage) {
        let count = stage == Stage::Accumulate;
        fp.ok[k] = false;
        if !(d.is_finite() && d > 0.0) {
            self.stats.bad_depth += usize::from(count);
            return;
        }
        let Some(hit) = self.warp.map_point(dir * f64::from(d)) else {
            self.stats.at_camera += usize::from(count);
            return;
        };
        let (tw, th) = (self.target.width(), self.target.height());
        fp.depth[k] = match self.options.weight_depth {
            WeightDepth::Target => hit.distance as f32,
            WeightDepth::Source => d,
        };
        fp.nearest[k] = nearest(hit.uv.x, hit.uv.y, tw, th);
        if self.options.zbuffer == ZBuffer::Hard {
            fp.index[k] = [fp.nearest[k]; 4];
            fp.bilinear[k] = [1.0, 0.0, 0.0, 0.0];
        } else {
            (fp.index[k], fp.bilinear[k]) = neighbours(hit.uv.x, hit.uv.y, tw, th);
        }
        fp.ok[k] = true;
    }

    /// Drops the tile's points that have a feature outside `±MAX_FEATURE` (or NaN).
    fn check_features(&mut self, fp: &mut Footprints, n: usize, stage: Stage) {
        let src = self.source.as_slice();
        let plane = self.source.plane_len();
        for c in 0..self.source.channels() {
            let values = &src[c * plane..][..plane];
            for (ok, &pixel) in fp.ok[..n].iter_mut().zip(&fp.source[..n]) {
                let x = values[pixel as usize];
                if *ok && (x.is_nan() || x.abs() > MAX_FEATURE) {
                    *ok = false;
                    self.stats.bad_feature += usize::from(stage == Stage::Accumulate);
                }
            }
        }
    }

    fn nearest_depth(&mut self, fp: &Footprints, n: usize) {
        for k in (0..n).filter(|&k| fp.ok[k]) {
            let z = &mut self.zbuf[fp.nearest[k] as usize];
            *z = z.min(fp.depth[k]);
        }
    }

    fn accumulate(&mut self, fp: &mut Footprints, n: usize) {
        // Turn the bilinear weights into the full weights w = b·z(D).
        for k in (0..n).filter(|&k| fp.ok[k]) {
            self.stats.splatted += 1;
            let d = fp.depth[k];
            if let ZBuffer::Soft { .. } = self.options.zbuffer {
                let z = &mut self.zbuf[fp.nearest[k] as usize];
                *z = z.min(d);
            }
            // The soft weight depends on the point alone: one exponential for its four pixels.
            let soft = match self.options.zbuffer {
                ZBuffer::Soft { d_max } => math::expf(-d / d_max),
                _ => 0.0,
            };
            for (&index, b) in fp.index[k].iter().zip(fp.bilinear[k].iter_mut()) {
                if *b <= 0.0 {
                    continue;
                }
                *b *= match self.options.zbuffer {
                    ZBuffer::Soft { .. } => soft,
                    ZBuffer::Softmax { temperature } => {
                        math::expf(-(d - self.zbuf[index as usize]).max(0.0) / temperature)
                    }
                    ZBuffer::Hard => f32::from(u8::from(d <= self.zbuf[index as usize])),
                };
                // Subnormal weights have too few bits for the ratio Σw·F / Σw to stay exact.
                if *b < f32::MIN_POSITIVE {
                    *b = 0.0;
                }
                self.weights[index as usize] += *b;
            }
        }
        // Consecutive points often share their four target pixels (the source is usually denser
        // than the target): sum such runs in registers and write each run once, instead of a
        // read-modify-write chain through memory per point.
        let mut runs = [(0u16, 0u16); TILE];
        let mut count = 0;
        for k in (0..n).filter(|&k| fp.ok[k]) {
            if count > 0 && fp.index[usize::from(runs[count - 1].0)] == fp.index[k] {
                runs[count - 1].1 = k as u16 + 1;
            } else {
                runs[count] = (k as u16, k as u16 + 1);
                count += 1;
            }
        }
        let runs = &runs[..count];
        let plane = self.source.plane_len();
        let target_plane = self.target.plane_len();
        let src = self.source.as_slice();
        let dst = self.target.as_mut_slice();
        for c in 0..self.source.channels() {
            let values = &src[c * plane..][..plane];
            let out = &mut dst[c * target_plane..][..target_plane];
            for &(start, end) in runs {
                let mut sum = [0.0f32; 4];
                for k in (usize::from(start)..usize::from(end)).filter(|&k| fp.ok[k]) {
                    let x = values[fp.source[k] as usize];
                    for (s, &w) in sum.iter_mut().zip(&fp.bilinear[k]) {
                        *s += w * x;
                    }
                }
                for (&index, s) in fp.index[usize::from(start)].iter().zip(sum) {
                    out[index as usize] += s;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pole_neighbours_cross_to_the_opposite_column() {
        // Position just above the first row centre in column 1 of an 8×4 grid.
        let (index, b) = neighbours(1.5, 0.25, 8, 4);
        assert_eq!(index[0], 5, "row −1, column 1 is row 0, column 5");
        assert_eq!(index[2], 1);
        assert!((b.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let (index, _) = neighbours(7.9, 3.9, 8, 4);
        assert_eq!(index, [3 * 8 + 7, 3 * 8, 3 * 8 + 3, 3 * 8 + 4]);
    }

    #[test]
    fn options_are_validated() {
        let bad = [
            (
                SplatOptions {
                    zbuffer: ZBuffer::Soft { d_max: 0.0 },
                    ..Default::default()
                },
                Error::OutOfRange(Param::DMax),
            ),
            (
                SplatOptions {
                    zbuffer: ZBuffer::Softmax {
                        temperature: f32::NAN,
                    },
                    ..Default::default()
                },
                Error::NonFinite(Param::Temperature),
            ),
            (
                SplatOptions {
                    epsilon: -1.0,
                    ..Default::default()
                },
                Error::OutOfRange(Param::Epsilon),
            ),
        ];
        for (options, error) in bad {
            assert_eq!(check_options(&options), Err(error), "{options:?}");
        }
    }
}
