//! Omnidirectional stereo (ODS): the panorama each eye of a person turning on the spot sees.
//!
//! In an ODS panorama every column has its own eye: looking along longitude `φ` (forward
//! `f(φ) = (sin φ, cos φ, 0)`, right `r(φ) = (cos φ, −sin φ, 0)`), the left eye is at
//! `−(ipd / 2)·r(φ)` and the right eye at `+(ipd / 2)·r(φ)`, on a circle of radius `ipd / 2`
//! around the camera — the format VR photo and video players take, one eye above the other.
//!
//! A point at horizontal distance `ρ` and longitude `β` (height `z`) is seen by the left eye at
//! `φ = β + asin(ipd / 2ρ)` and by the right eye at `φ = β − asin(ipd / 2ρ)`, at latitude
//! `atan(z / √(ρ² − ipd²/4))` and distance `√(ρ² − ipd²/4 + z²)`: the disparity between the eyes
//! is `2·asin(ipd / 2ρ)`. [`splat_ods`] splats a source with its depth into one eye this way,
//! with the weights of [`splat`](super::splat) (bilinear footprints, the same z-buffers); points
//! inside the eye circle are not seen by either eye.

use alloc::vec::Vec;

use super::tiles::{nearest, neighbours};
use super::{
    MAX_FEATURE, SplatOptions, SplatOutput, SplatStats, WeightDepth, ZBuffer, check_inputs, finish,
};
use crate::error::{self, Error, Param};
use crate::{FeatureMapRef, math};

/// Which eye of an ODS pair.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Eye {
    /// The left eye (on top in a top-bottom panorama).
    Left,
    /// The right eye.
    Right,
}

/// The usual interpupillary distance, metres.
pub const DEFAULT_IPD: f64 = 0.064;

/// Splats `source` with its depth (metres, the source camera's distance, `H_s·W_s`) into `eye`'s
/// ODS panorama for an interpupillary distance `ipd` (metres, `(0, 1]`) (module docs). The
/// z-buffer weighs the distance from the eye ([`WeightDepth::Target`]) or the source depth.
///
/// # Errors
/// As [`splat`](super::splat), and [`Error::OutOfRange`] with [`Param::Distance`] for an `ipd`
/// outside `(0, 1]` (or [`Error::NonFinite`]).
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// use pnvs_core::splat::ods::{Eye, splat_ods};
/// // A cylinder 1 m away, bright in one column: the left eye sees it to the right of where the
/// // right eye does, by 2·asin(0.032) of the 2π the width covers.
/// let (h, w) = (512, 1024);
/// let mut image = vec![0.0f32; h * w];
/// for j in 0..h { image[j * w + 512] = 1.0; }
/// let lat = |j: usize| (0.5 - (j as f64 + 0.5) / h as f64) * std::f64::consts::PI;
/// let depth: Vec<f32> = (0..h * w).map(|k| (1.0 / lat(k / w).cos()) as f32).collect();
/// let column = |eye| {
///     let mut out = FeatureMap::zeros(1, h, w).unwrap();
///     let (mut s, mut z) = (vec![0.0; h * w], vec![0.0; h * w]);
///     splat_ods(FeatureMapRef::from_slice(&image, 1, h, w).unwrap(), &depth, 0.064, eye,
///         SplatOutput { features: out.view_mut(), weights: &mut s, depth: &mut z }, SplatOptions::default()).unwrap();
///     let row = &out.as_slice()[256 * w..257 * w];
///     // The centroid of the bright column, in pixels.
///     row.iter().enumerate().map(|(i, &x)| i as f64 * x as f64).sum::<f64>() / row.iter().map(|&x| x as f64).sum::<f64>()
/// };
/// let disparity = column(Eye::Left) - column(Eye::Right);
/// let expected = 2.0 * (0.032f64).asin() / (2.0 * std::f64::consts::PI) * w as f64;
/// assert!((disparity - expected).abs() < 0.5, "{disparity} px, expected {expected}");
/// ```
pub fn splat_ods(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    ipd: f64,
    eye: Eye,
    out: SplatOutput<'_>,
    options: SplatOptions,
) -> Result<SplatStats, Error> {
    let SplatOutput {
        features: mut target,
        weights,
        depth: zbuf,
    } = out;
    let (src_grid, dst_grid) = check_inputs(source, depth, &target, weights, zbuf, &options)?;
    let ipd = error::finite(ipd, Param::Distance)?;
    if !(ipd > 0.0 && ipd <= 1.0) {
        return Err(Error::OutOfRange(Param::Distance));
    }
    let r = ipd / 2.0;
    let side = match eye {
        Eye::Left => 1.0,
        Eye::Right => -1.0,
    };
    let (sh, sw) = (source.height(), source.width());
    let (th, tw) = (target.height(), target.width());
    let plane = sh * sw;
    let channels = source.channels();
    let src = source.as_slice();
    let mut stats = SplatStats::default();
    // Where each source pixel lands: (u, v, distance), or None.
    let mut landed: Vec<Option<(f64, f64, f32)>> = Vec::with_capacity(plane);
    for k in 0..plane {
        let (i, j) = (k % sw, k / sw);
        let d = depth[k];
        if !(d.is_finite() && d > 0.0) {
            stats.bad_depth += 1;
            landed.push(None);
            continue;
        }
        let feature_ok = |x: f32| x.is_finite() && x.abs() <= MAX_FEATURE;
        if (0..channels).any(|c| !feature_ok(src[c * plane + k])) {
            stats.bad_feature += 1;
            landed.push(None);
            continue;
        }
        let lon = src_grid.lon_of_u(i as f64 + 0.5);
        let lat = src_grid.lat_of_v(j as f64 + 0.5);
        let (sl, cl) = math::sin_cos(lat);
        let rho = f64::from(d) * cl;
        let z = f64::from(d) * sl;
        if rho <= r {
            stats.at_camera += 1;
            landed.push(None);
            continue;
        }
        let along = math::sqrt(rho * rho - r * r);
        let phi = lon + side * math::asin(r / rho);
        let u = dst_grid.u_of_lon(phi);
        let v = dst_grid.v_of_lat(math::atan2(z, along));
        let distance = match options.weight_depth {
            WeightDepth::Target => math::hypot(along, z) as f32,
            WeightDepth::Source => d,
        };
        landed.push(Some((u, v, distance)));
    }
    let out = target.as_mut_slice();
    out.fill(0.0);
    weights.fill(0.0);
    zbuf.fill(f32::INFINITY);
    for &(u, v, distance) in landed.iter().flatten() {
        let n = nearest(u, v, tw, th) as usize;
        zbuf[n] = zbuf[n].min(distance);
    }
    let tplane = th * tw;
    for (k, spot) in landed.iter().enumerate() {
        let Some((u, v, distance)) = *spot else {
            continue;
        };
        stats.splatted += 1;
        let (index, bilinear) = neighbours(u, v, tw, th);
        for (&t, &b) in index.iter().zip(&bilinear) {
            let t = t as usize;
            let w = match options.zbuffer {
                ZBuffer::Soft { d_max } => b * math::expf(-distance / d_max),
                ZBuffer::Softmax { temperature } => {
                    b * math::expf(-(distance - zbuf[t]).max(0.0) / temperature)
                }
                ZBuffer::Hard => {
                    let n = nearest(u, v, tw, th) as usize;
                    if t == n && distance <= zbuf[n] {
                        1.0
                    } else {
                        0.0
                    }
                }
            };
            if w < f32::MIN_POSITIVE {
                continue;
            }
            weights[t] += w;
            for c in 0..channels {
                out[c * tplane + t] += w * src[c * plane + k];
            }
        }
    }
    finish(&mut target, weights, zbuf, options.epsilon);
    Ok(stats)
}
