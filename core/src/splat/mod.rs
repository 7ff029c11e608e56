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
//! **Supersampling** ([`splat_supersampled`]). A point per source pixel leaves cracks where the
//! move magnifies the surface: neighbours land two or more target pixels apart. The paper splats
//! the 2× upsampled source, four points per pixel (at `±¼` pixel, each of the pixel's depth and
//! features), which costs four times the points everywhere. The supersampled splat takes the
//! source as it is and splits a pixel into those two points along an axis only where it lands
//! more than `spacing` target pixels from its neighbours along that axis (the nearer one of the
//! two, so a depth edge beside it does not count; across rows, the other row of its pair of
//! rows). Unsplit, the points merge into one at the pixel's centre that carries their weights:
//! every pixel weighs as its four points, `4·b·z(D)` in all, so the result is the 2× splat's where
//! every pixel is split, and sums of weight (the holes) keep its scale.
//!
//! Nothing allocates: the caller owns every buffer, and the work runs in tiles of up to 1024
//! source pixels of one row (two rows of up to 128 pixels when supersampled), so each channel is
//! read and scattered with good locality.

use glam::DVec3;

use crate::error::{self, Buffer, Error, Param};
use crate::{Equirect, FeatureMapMut, FeatureMapRef, Warp, math};

#[cfg(feature = "alloc")]
pub mod ods;
mod tiles;
mod visibility;

pub(crate) use tiles::{Footprints, Pass, Rows, Stage, neighbours, scatter_all};
#[cfg(feature = "rayon")]
pub(crate) use tiles::{GROUP, scatter_group, weights_ride_along};
pub use visibility::{FILL_TOLERANCE, SEEN_TOLERANCE, fill_from_source, seen_by_source};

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

/// Target pixels whose summed splat weight `Σw` is at most this are holes: the one threshold of
/// the preview, the composite, the hole masks and the evaluation's missing rates.
///
/// # Examples
/// ```
/// use pnvs_core::{splat, splat::HOLE_WEIGHT, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// let src = vec![0.5f32; 8 * 4];
/// let mut out = FeatureMap::zeros(1, 4, 8).unwrap();
/// let (mut w, mut z) = (vec![0.0; 32], vec![0.0; 32]);
/// // An unmoved camera: every pixel lands on itself, weight exp(−2/10) ≈ 0.82.
/// splat(FeatureMapRef::from_slice(&src, 1, 4, 8).unwrap(), &[2.0; 32], glam::DVec3::ZERO,
///     SplatOutput { features: out.view_mut(), weights: &mut w, depth: &mut z }, SplatOptions::default()).unwrap();
/// assert_eq!(w.iter().filter(|&&w| w <= HOLE_WEIGHT).count(), 0);
/// ```
pub const HOLE_WEIGHT: f32 = 0.01;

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

impl core::ops::AddAssign for SplatStats {
    fn add_assign(&mut self, other: Self) {
        self.splatted += other.splatted;
        self.bad_depth += other.bad_depth;
        self.bad_feature += other.bad_feature;
        self.at_camera += other.at_camera;
    }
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

/// The spacing that [`splat_supersampled`] splits pixels beyond, target pixels: `1.5`. Below it
/// the bilinear footprints of neighbouring points overlap by at least half a pixel, so no crack
/// opens; the composite of `pnvs-pipeline` loses no measurable quality against splitting every
/// pixel, with about a quarter of the pixels split (`docs/benchmarks.md`).
///
/// # Examples
/// ```
/// assert!(pnvs_core::splat::SUPERSAMPLE_SPACING > 1.0);
/// ```
pub const SUPERSAMPLE_SPACING: f32 = 1.5;

fn check_spacing(spacing: f32) -> Result<f64, Error> {
    if !spacing.is_finite() {
        Err(Error::NonFinite(Param::Spacing))
    } else if spacing <= 0.0 {
        Err(Error::OutOfRange(Param::Spacing))
    } else {
        Ok(f64::from(spacing))
    }
}

/// The checked inputs of a splat and its cleared outputs.
pub(crate) struct Prepared<'s, 't> {
    pub(crate) pass: Pass<'s>,
    pub(crate) target: FeatureMapMut<'t>,
    pub(crate) weights: &'t mut [f32],
    pub(crate) zbuf: &'t mut [f32],
}

/// Checks what every splat takes: both maps panoramas with the same channels, a depth per source
/// pixel, weights and z-buffer per target pixel, valid options; returns both grids.
pub(crate) fn check_inputs(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    target: &FeatureMapMut<'_>,
    weights: &[f32],
    zbuf: &[f32],
    options: &SplatOptions,
) -> Result<(Equirect, Equirect), Error> {
    let src_grid = source.grid()?;
    let dst_grid = target.grid()?;
    error::channels(Buffer::SplatTarget, target.channels(), source.channels())?;
    error::length(Buffer::SourceDepth, depth.len(), source.plane_len())?;
    error::length(Buffer::SplatWeights, weights.len(), target.plane_len())?;
    error::length(Buffer::SplatDepth, zbuf.len(), target.plane_len())?;
    check_options(options)?;
    Ok((src_grid, dst_grid))
}

/// Checks the inputs of [`splat`] (with a `spacing`, of [`splat_supersampled`]) and clears its
/// outputs.
pub(crate) fn prepare<'s, 't>(
    source: FeatureMapRef<'s>,
    depth: &'s [f32],
    translation: DVec3,
    out: SplatOutput<'t>,
    options: SplatOptions,
    spacing: Option<f32>,
) -> Result<Prepared<'s, 't>, Error> {
    let SplatOutput {
        features: mut target,
        weights,
        depth: zbuf,
    } = out;
    let (src_grid, dst_grid) = check_inputs(source, depth, &target, weights, zbuf, &options)?;
    let spacing = spacing.map(check_spacing).transpose()?;
    let warp = Warp::new(src_grid, dst_grid, translation)?;

    target.as_mut_slice().fill(0.0);
    weights.fill(0.0);
    zbuf.fill(f32::INFINITY);
    let pass = Pass {
        source,
        depth,
        warp,
        options,
        target_width: target.width(),
        target_height: target.height(),
        spacing,
    };
    Ok(Prepared {
        pass,
        target,
        weights,
        zbuf,
    })
}

/// Normalizes the accumulated features by `Σ w + ε` and marks empty z-buffer pixels `0`.
pub(crate) fn finish(target: &mut FeatureMapMut<'_>, weights: &[f32], zbuf: &mut [f32], eps: f32) {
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
    run(prepare(source, depth, translation, out, options, None)?)
}

/// [`splat`] supersampled where the move magnifies (module docs): each source pixel is one, two
/// or four points, split along an axis where it lands more than `spacing` target pixels
/// ([`SUPERSAMPLE_SPACING`]) from its neighbours. [`SplatStats::bad_depth`] and
/// [`SplatStats::bad_feature`] count source pixels, [`SplatStats::splatted`] and
/// [`SplatStats::at_camera`] points.
///
/// # Errors
/// As [`splat`]; [`Error::NonFinite`] / [`Error::OutOfRange`] with [`Param::Spacing`] for a
/// `spacing` that is not finite and positive.
///
/// # Examples
/// ```
/// use pnvs_core::splat::{splat_supersampled, SUPERSAMPLE_SPACING};
/// use pnvs_core::{splat, upsample_nearest_2x, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// let (h, w) = (32, 64);
/// let image: Vec<f32> = (0..h * w).map(|k| (k % 5) as f32).collect();
/// let depth = vec![1.5f32; h * w];
/// let source = FeatureMapRef::from_slice(&image, 1, h, w).unwrap();
/// let t = glam::DVec3::new(0.0, 0.9, 0.0); // the wall ahead comes 2.5× closer
/// let run = |spacing: Option<f32>| {
///     let mut out = FeatureMap::zeros(1, h, w).unwrap();
///     let (mut weights, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
///     let o = SplatOutput { features: out.view_mut(), weights: &mut weights, depth: &mut zbuf };
///     let stats = match spacing {
///         Some(s) => splat_supersampled(source, &depth, t, o, SplatOptions::default(), s).unwrap(),
///         None => {
///             // The paper's way: the source and its depth 2× upsampled.
///             let (mut image2, mut depth2) = (FeatureMap::zeros(1, 2 * h, 2 * w).unwrap(), FeatureMap::zeros(1, 2 * h, 2 * w).unwrap());
///             upsample_nearest_2x(source, image2.view_mut()).unwrap();
///             upsample_nearest_2x(FeatureMapRef::from_slice(&depth, 1, h, w).unwrap(), depth2.view_mut()).unwrap();
///             splat(image2.view(), depth2.as_slice(), t, o, SplatOptions::default()).unwrap()
///         }
///     };
///     (stats.splatted, weights)
/// };
/// let (all, w2) = run(None);
/// // Every pixel split: the 2× splat's points (summed in another order).
/// let (split, w_split) = run(Some(1e-3));
/// assert_eq!(split, all);
/// assert!(w_split.iter().zip(&w2).all(|(a, b)| (a - b).abs() <= 1e-5 * b));
/// // Split only where needed: fewer points, and no pixel that the 2× splat covers is a hole,
/// // but in the rows at the target's poles (where the quarter pixel that a split point reaches
/// // further can cover a pixel the centre does not).
/// let (some, w_some) = run(Some(SUPERSAMPLE_SPACING));
/// assert!(some < all / 2);
/// let lost = (2 * w..(h - 2) * w).filter(|&k| w_some[k] <= 0.01 && w2[k] > 0.01).count();
/// assert_eq!(lost, 0);
/// ```
pub fn splat_supersampled(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    translation: DVec3,
    out: SplatOutput<'_>,
    options: SplatOptions,
    spacing: f32,
) -> Result<SplatStats, Error> {
    run(prepare(
        source,
        depth,
        translation,
        out,
        options,
        Some(spacing),
    )?)
}

/// Runs a prepared splat on the calling thread.
pub(crate) fn run(prepared: Prepared<'_, '_>) -> Result<SplatStats, Error> {
    let Prepared {
        pass,
        mut target,
        weights,
        zbuf,
    } = prepared;
    let epsilon = pass.epsilon();
    let mut fp = Footprints::EMPTY;
    let mut rows = Rows::EMPTY;
    let mut stats = SplatStats::default();
    if pass.needs_nearest_depth() {
        for tile in 0..pass.tiles() {
            pass.footprints(tile, &mut fp, &mut rows, zbuf, Stage::NearestDepth);
            pass.nearest_depth(&fp, zbuf);
        }
    }
    for tile in 0..pass.tiles() {
        pass.footprints(tile, &mut fp, &mut rows, zbuf, Stage::Accumulate);
        if !pass.needs_nearest_depth() {
            pass.nearest_depth(&fp, zbuf);
        }
        scatter_all(&pass, &fp, target.as_mut_slice(), weights);
        stats += fp.stats;
    }
    finish(&mut target, weights, zbuf, epsilon);
    Ok(stats)
}
