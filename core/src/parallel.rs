//! Threads for the hot paths (feature `rayon`, which needs `std`): the splat and the layout maps
//! on the current [rayon](https://docs.rs/rayon) pool, with the single-threaded functions'
//! results bit for bit — the work is shared out so that every output value is computed by the
//! same operations in the same order (run them inside `ThreadPool::install` to choose the
//! threads).
//!
//! - [`splat()`]: tiles of source pixels find their target pixels and weights in parallel, a block
//!   of tiles at a time, while the block before is scattered: `Σ w` and each group of 8 feature
//!   channels by their own task, tile after tile, so no two threads add into the same value. On a
//!   pool of one thread it is [`crate::splat()`] itself.
//! - [`draw_boundaries`] and [`draw_layout_maps`]: one task per map plane.
//! - [`rotate`]: the equirectangular rotation, rows of samples in parallel, then each plane's
//!   rows.

use std::cell::{Cell, RefCell};
use std::vec;
use std::vec::Vec;

use glam::DVec3;
use rayon::prelude::*;

use crate::draw::Outline;
use crate::splat::{self, Footprints, GROUP, Prepared, Rows, Stage};
use crate::{
    Error, FeatureMapMut, FeatureMapRef, Room, Sigma, SplatOptions, SplatOutput, SplatStats,
    draw_corners,
};

/// Tiles (source row segments of up to 1024 pixels) whose footprints are found in one parallel
/// step: two blocks of 64 take about 6 MB of scratch (kept per thread between calls). Fewer
/// tiles per block mean more steps, and each step wakes the threads; `docs/benchmarks.md`
/// ("Threaded splat: tiles per block") has the measured trade-off.
const BLOCK: usize = 64;

std::thread_local! {
    /// Footprint scratch, taken out while a splat runs (a nested call on the same thread, which
    /// rayon's work stealing allows, finds it empty and makes its own).
    static SCRATCH: Cell<Vec<Footprints>> = const { Cell::new(Vec::new()) };
    /// The geometry scratch of the tiles this thread finds the footprints of.
    static ROWS: RefCell<Rows> = const { RefCell::new(Rows::EMPTY) };
}

/// [`crate::splat()`] on the current rayon pool: the same checks, errors and results, bit for bit.
///
/// # Errors
/// As [`crate::splat()`].
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// use glam::DVec3;
/// let (h, w) = (32, 64);
/// let image: Vec<f32> = (0..3 * h * w).map(|k| (k % 7) as f32).collect();
/// let depth: Vec<f32> = (0..h * w).map(|k| 1.0 + (k % 5) as f32 * 0.3).collect();
/// let source = FeatureMapRef::from_slice(&image, 3, h, w).unwrap();
/// let t = DVec3::new(0.2, 0.1, 0.0);
/// let run = |parallel: bool| {
///     let mut out = FeatureMap::zeros(3, h, w).unwrap();
///     let (mut weights, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
///     let o = SplatOutput { features: out.view_mut(), weights: &mut weights, depth: &mut zbuf };
///     let stats = if parallel {
///         pnvs_core::parallel::splat(source, &depth, t, o, SplatOptions::default())
///     } else {
///         pnvs_core::splat(source, &depth, t, o, SplatOptions::default())
///     };
///     (stats.unwrap(), out.into_vec(), weights)
/// };
/// assert_eq!(run(true), run(false));
/// ```
pub fn splat(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    translation: DVec3,
    out: SplatOutput<'_>,
    options: SplatOptions,
) -> Result<SplatStats, Error> {
    run(splat::prepare(
        source,
        depth,
        translation,
        out,
        options,
        None,
    )?)
}

/// [`crate::splat::splat_supersampled`] on the current rayon pool: the same checks, errors and
/// results, bit for bit.
///
/// # Errors
/// As [`crate::splat::splat_supersampled`].
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, FeatureMapRef, SplatOptions, SplatOutput};
/// use pnvs_core::splat::{splat_supersampled, SUPERSAMPLE_SPACING};
/// let (h, w) = (32, 64);
/// let image: Vec<f32> = (0..3 * h * w).map(|k| (k % 7) as f32).collect();
/// let depth: Vec<f32> = (0..h * w).map(|k| 1.0 + (k % 5) as f32 * 0.3).collect();
/// let source = FeatureMapRef::from_slice(&image, 3, h, w).unwrap();
/// let t = glam::DVec3::new(0.2, 0.6, 0.0);
/// let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
/// let run = |parallel: bool| {
///     let mut out = FeatureMap::zeros(3, h, w).unwrap();
///     let (mut weights, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
///     let o = SplatOutput { features: out.view_mut(), weights: &mut weights, depth: &mut zbuf };
///     let options = SplatOptions::default();
///     let stats = if parallel {
///         pool.install(|| pnvs_core::parallel::splat_supersampled(source, &depth, t, o, options, SUPERSAMPLE_SPACING))
///     } else {
///         splat_supersampled(source, &depth, t, o, options, SUPERSAMPLE_SPACING)
///     };
///     (stats.unwrap(), out.into_vec(), weights)
/// };
/// assert_eq!(run(true), run(false));
/// ```
pub fn splat_supersampled(
    source: FeatureMapRef<'_>,
    depth: &[f32],
    translation: DVec3,
    out: SplatOutput<'_>,
    options: SplatOptions,
    spacing: f32,
) -> Result<SplatStats, Error> {
    run(splat::prepare(
        source,
        depth,
        translation,
        out,
        options,
        Some(spacing),
    )?)
}

/// Runs a prepared splat on the current pool; on a pool of one thread, as [`crate::splat()`]
/// runs it (nothing to share out: the pipelined steps would only add their hand-overs).
fn run(prepared: Prepared<'_, '_>) -> Result<SplatStats, Error> {
    if rayon::current_num_threads() == 1 {
        return splat::run(prepared);
    }
    let Prepared {
        pass,
        mut target,
        weights,
        zbuf,
    } = prepared;
    let epsilon = pass.epsilon();
    let mut scratch = SCRATCH.take();
    if scratch.len() < 2 * BLOCK {
        scratch.resize(2 * BLOCK, Footprints::EMPTY);
    }
    if pass.needs_nearest_depth() {
        pipeline(&pass, &mut scratch, &[], Stage::NearestDepth, |block| {
            for fp in block {
                pass.nearest_depth(fp, zbuf);
            }
        });
    }
    let mut stats = SplatStats::default();
    let mut accumulate = |block: &[Footprints], zbuf: Option<&mut [f32]>| {
        scatter_block(&pass, block, weights, zbuf, target.as_mut_slice());
        for fp in block {
            stats += fp.stats;
        }
    };
    if pass.needs_nearest_depth() {
        // The weights read the finished z-buffer.
        let read = &*zbuf;
        pipeline(&pass, &mut scratch, read, Stage::Accumulate, |block| {
            accumulate(block, None);
        });
    } else {
        // The soft mode's z-buffer is found along with the weights.
        pipeline(&pass, &mut scratch, &[], Stage::Accumulate, |block| {
            accumulate(block, Some(&mut *zbuf));
        });
    }
    SCRATCH.set(scratch);
    splat::finish(&mut target, weights, zbuf, epsilon);
    Ok(stats)
}

/// Runs `stage` over the source a block of tiles at a time: the footprints of the next block are
/// found (in parallel) while `consume` takes the block before it, and `consume` sees the blocks in
/// order. `scratch` holds two blocks.
fn pipeline(
    pass: &splat::Pass<'_>,
    scratch: &mut [Footprints],
    zbuf: &[f32],
    stage: Stage,
    mut consume: impl FnMut(&[Footprints]) + Send,
) {
    let tiles = pass.tiles();
    let find = |first: usize, block: &mut [Footprints]| {
        let block = &mut block[..BLOCK.min(tiles - first)];
        block.par_iter_mut().enumerate().for_each(|(k, fp)| {
            ROWS.with_borrow_mut(|rows| pass.footprints(first + k, fp, rows, zbuf, stage));
        });
    };
    let (mut ready, mut next) = scratch.split_at_mut(BLOCK);
    find(0, ready);
    for first in (0..tiles).step_by(BLOCK) {
        let len = BLOCK.min(tiles - first);
        let then = first + BLOCK;
        rayon::join(
            || {
                if then < tiles {
                    find(then, next);
                }
            },
            || consume(&ready[..len]),
        );
        core::mem::swap(&mut ready, &mut next);
    }
}

/// Adds a block of tiles to `Σ w` (and the soft mode's z-buffer, when given) and to the
/// features: each group of [`GROUP`] channels in its own task, tile after tile, with `Σ w` in a
/// spare lane of the last group or in a task of its own.
fn scatter_block(
    pass: &splat::Pass<'_>,
    block: &[Footprints],
    weights: &mut [f32],
    zbuf: Option<&mut [f32]>,
    target: &mut [f32],
) {
    let plane = weights.len();
    let channels = target.len() / plane;
    let (alone, along) = if splat::weights_ride_along(channels) {
        (None, Some(weights))
    } else {
        (Some(weights), None)
    };
    let last = (channels - 1) / GROUP;
    let (head, tail) = target.split_at_mut(last * GROUP * plane);
    rayon::join(
        || {
            let (mut zbuf, mut alone) = (zbuf, alone);
            for fp in block {
                if let Some(zbuf) = zbuf.as_deref_mut() {
                    pass.nearest_depth(fp, zbuf);
                }
                if let Some(weights) = alone.as_deref_mut() {
                    splat::scatter_group(pass, fp, 0, &mut [], Some(weights));
                }
            }
        },
        || {
            rayon::join(
                || {
                    head.par_chunks_mut(GROUP * plane)
                        .enumerate()
                        .for_each(|(k, planes)| {
                            for fp in block {
                                splat::scatter_group(pass, fp, k, planes, None);
                            }
                        });
                },
                || {
                    let mut along = along;
                    for fp in block {
                        splat::scatter_group(pass, fp, last, tail, along.as_deref_mut());
                    }
                },
            );
        },
    );
}

/// [`crate::draw_boundaries`] with one task per plane: the same map, bit for bit.
///
/// # Errors
/// As [`crate::draw_boundaries`].
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, Room, Sigma};
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -1.0), DVec2::new(2.0, -1.0), DVec2::new(2.0, 3.0), DVec2::new(-2.0, 3.0)];
/// let room = Room::new(&square, -1.5, 1.0).unwrap();
/// let (mut a, mut b) = (FeatureMap::zeros(3, 64, 128).unwrap(), FeatureMap::zeros(3, 64, 128).unwrap());
/// pnvs_core::draw_boundaries(&room, a.view_mut(), Sigma::default()).unwrap();
/// pnvs_core::parallel::draw_boundaries(&room, b.view_mut(), Sigma::default()).unwrap();
/// assert_eq!(a.as_slice(), b.as_slice());
/// ```
pub fn draw_boundaries(room: &Room, mut out: FeatureMapMut<'_>, sigma: Sigma) -> Result<(), Error> {
    let outline = Outline::of(room, &out)?;
    let plane = out.plane_len();
    out.as_mut_slice()
        .par_chunks_exact_mut(plane)
        .enumerate()
        .for_each(|(channel, p)| outline.draw(room, channel, p, sigma));
    Ok(())
}

/// The boundary map B (3 channels) and corner map C (1 channel) of `room`, all four planes drawn
/// in parallel: as [`crate::draw_boundaries`] and [`crate::draw_corners`], bit for bit.
///
/// # Errors
/// As [`crate::draw_boundaries`] and [`crate::draw_corners`].
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, Room, Sigma};
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -1.0), DVec2::new(2.0, -1.0), DVec2::new(2.0, 3.0), DVec2::new(-2.0, 3.0)];
/// let room = Room::new(&square, -1.5, 1.0).unwrap();
/// let (mut b, mut c) = (FeatureMap::zeros(3, 64, 128).unwrap(), FeatureMap::zeros(1, 64, 128).unwrap());
/// pnvs_core::parallel::draw_layout_maps(&room, b.view_mut(), c.view_mut(), Sigma::default()).unwrap();
/// let mut c1 = FeatureMap::zeros(1, 64, 128).unwrap();
/// pnvs_core::draw_corners(&room, c1.view_mut(), Sigma::default()).unwrap();
/// assert_eq!(c.as_slice(), c1.as_slice());
/// ```
pub fn draw_layout_maps(
    room: &Room,
    boundary: FeatureMapMut<'_>,
    corner: FeatureMapMut<'_>,
    sigma: Sigma,
) -> Result<(), Error> {
    let (b, c) = rayon::join(
        || draw_boundaries(room, boundary, sigma),
        || draw_corners(room, corner, sigma),
    );
    b.and(c)
}

/// [`crate::fill::push_pull`] with the channels of each pyramid level on the current rayon pool: the same
/// result, bit for bit.
///
/// # Errors
/// As [`crate::fill::push_pull`].
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// let data: Vec<f32> = (0..3 * 16 * 32).map(|k| (k % 11) as f32 / 11.0).collect();
/// let holes: Vec<bool> = (0..16 * 32).map(|k| k % 7 < 3).collect();
/// let mut a = FeatureMap::from_vec(data.clone(), 3, 16, 32).unwrap();
/// let mut b = FeatureMap::from_vec(data, 3, 16, 32).unwrap();
/// pnvs_core::fill::push_pull(&mut a, &holes).unwrap();
/// pnvs_core::parallel::push_pull(&mut b, &holes).unwrap();
/// assert_eq!(a.as_slice(), b.as_slice());
/// ```
pub fn push_pull(image: &mut crate::FeatureMap, holes: &[bool]) -> Result<(), Error> {
    crate::fill::fill(image, holes, true)
}

/// [`crate::upright::rotate`] on the current rayon pool: the same checks, errors and values,
/// bit for bit (each row's samples are found as the one-thread form finds them, then every
/// plane reads them).
///
/// # Errors
/// As [`crate::upright::rotate`].
///
/// # Examples
/// ```
/// use pnvs_core::{DVec3, FeatureMap, upright::{Rotation, rotate}};
/// let src = FeatureMap::from_vec((0..3 * 32 * 64).map(|k| (k % 13) as f32).collect(), 3, 32, 64).unwrap();
/// let r = Rotation::about_axis(DVec3::new(0.3, 1.0, 0.2), 0.4).unwrap();
/// let (mut a, mut b) = (FeatureMap::zeros(3, 32, 64).unwrap(), FeatureMap::zeros(3, 32, 64).unwrap());
/// rotate(src.view(), a.view_mut(), &r).unwrap();
/// pnvs_core::parallel::rotate(src.view(), b.view_mut(), &r).unwrap();
/// assert_eq!(a.as_slice(), b.as_slice());
/// ```
pub fn rotate(
    src: FeatureMapRef<'_>,
    mut dst: FeatureMapMut<'_>,
    rotation: &crate::upright::Rotation,
) -> Result<(), Error> {
    let Some(resampler) = crate::upright::Resampler::new(src, dst.reborrow(), rotation)? else {
        return Ok(());
    };
    let w = dst.width();
    let mut samples = vec![resampler.blank(); w * dst.height()];
    samples
        .par_chunks_mut(w)
        .enumerate()
        .for_each(|(j, row)| resampler.row(j, row));
    let planes = src.as_slice().chunks_exact(src.plane_len());
    for (plane, out) in planes.zip(dst.as_mut_slice().chunks_exact_mut(samples.len())) {
        out.par_chunks_mut(w)
            .zip(samples.par_chunks(w))
            .for_each(|(line, row)| {
                for (o, sample) in line.iter_mut().zip(row) {
                    *o = sample.of(plane);
                }
            });
    }
    Ok(())
}
