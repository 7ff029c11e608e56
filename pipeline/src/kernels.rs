//! The core's hot paths as the pipeline runs them: with the `rayon` feature (native builds) on
//! the current rayon pool, with the single-threaded functions' results bit for bit; without it
//! (the browser) on the calling thread.

use pnvs_core::{DVec3, Error, FeatureMap, FeatureMapMut, FeatureMapRef, Room, Sigma};
use pnvs_core::{SplatOptions, SplatOutput, SplatStats};

use crate::PipelineError;

#[cfg(feature = "rayon")]
use pnvs_core::parallel::{splat as plain_splat, splat_supersampled};
#[cfg(not(feature = "rayon"))]
use pnvs_core::{splat as plain_splat, splat::splat_supersampled};

/// [`pnvs_core::splat`], or with a `spacing` [`pnvs_core::splat::splat_supersampled`].
pub(crate) fn splat(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    translation: DVec3,
    out: SplatOutput<'_>,
    options: SplatOptions,
    spacing: Option<f32>,
) -> Result<SplatStats, Error> {
    match spacing {
        Some(s) => splat_supersampled(source, depth, translation, out, options, s),
        None => plain_splat(source, depth, translation, out, options),
    }
}

/// [`pnvs_core::draw_boundaries`] and [`pnvs_core::draw_corners`].
pub(crate) fn draw_layout_maps(
    room: &Room,
    boundary: FeatureMapMut<'_>,
    corner: FeatureMapMut<'_>,
    sigma: Sigma,
) -> Result<(), Error> {
    #[cfg(feature = "rayon")]
    return pnvs_core::parallel::draw_layout_maps(room, boundary, corner, sigma);
    #[cfg(not(feature = "rayon"))]
    pnvs_core::draw_boundaries(room, boundary, sigma)
        .and(pnvs_core::draw_corners(room, corner, sigma))
}

/// `a` and `b`, with the `rayon` feature side by side (`rayon::join`), without it one after the
/// other.
///
/// ```
/// assert_eq!(pnvs_pipeline::join(|| 1 + 1, || "two"), (2, "two"));
/// ```
pub fn join<A: Send, B: Send>(
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B + Send,
) -> (A, B) {
    #[cfg(feature = "rayon")]
    return rayon::join(a, b);
    #[cfg(not(feature = "rayon"))]
    (a(), b())
}

/// [`pnvs_core::fill::push_pull`].
pub(crate) fn push_pull(image: &mut FeatureMap, holes: &[bool]) -> Result<(), PipelineError> {
    #[cfg(feature = "rayon")]
    return Ok(pnvs_core::parallel::push_pull(image, holes)?);
    #[cfg(not(feature = "rayon"))]
    Ok(pnvs_core::fill::push_pull(image, holes)?)
}
