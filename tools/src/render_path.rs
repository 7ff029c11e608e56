//! `pnvs render-path`: the frames of a walk along a camera path ([`pnvs_formats::path`]), each
//! the learned full-resolution view at its position, written as equirectangular panoramas or
//! perspective frames (`OUT/frame_00000.png`, …) for a video.
//!
//! The path is sampled by [`pnvs_formats::path::sample`], as the page's fly-through samples it.
//! Frames are written through a temporary file and renamed, so a stopped run resumes
//! where it was: frames already there are skipped. Every position is checked against the room
//! before anything is rendered.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use pnvs_core::perspective::{self, Pinhole};
use pnvs_core::{Clearance, FeatureMap};
use pnvs_formats::path::Pose;
use pnvs_pipeline::{Models, Scene};
use rayon::prelude::*;

use crate::batch::save_atomically;
use crate::progress;

/// What each frame is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// The moved panorama itself, at the source's resolution (at most 2048×1024).
    Equirect,
    /// A pinhole camera looking along the pose: `width × height`, vertical field of view in
    /// radians.
    Perspective {
        /// Frame width, pixels.
        width: usize,
        /// Frame height, pixels.
        height: usize,
        /// Vertical field of view, radians.
        fov_y: f64,
    },
}

/// What `render` did.
#[derive(Clone, Debug, Default)]
pub struct RenderReport {
    /// Frames of the path.
    pub frames: usize,
    /// Frames written now.
    pub written: usize,
    /// Frames already there, skipped.
    pub existing: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// The output file of frame `k`.
#[must_use]
pub fn frame_path(out: &Path, k: usize) -> PathBuf {
    out.join(format!("frame_{k:05}.png"))
}

/// Renders `poses` of `scene` into `out` on `threads` threads (module docs).
///
/// # Errors
/// A pose the camera may not take (outside the room or too near a wall, floor or ceiling, by
/// [`Clearance::VIEWER`]), naming its frame and second; an output folder or frame that cannot be
/// written; a network failure.
pub fn render(
    scene: &Scene,
    models: &Models,
    poses: &[Pose],
    projection: Projection,
    fps: f64,
    out: &Path,
    threads: usize,
) -> Result<RenderReport> {
    ensure!(!poses.is_empty(), "the path has no frames");
    for (k, pose) in poses.iter().enumerate() {
        if !scene.room().is_clear(pose.position, Clearance::VIEWER) {
            bail!(
                "the path leaves the room at frame {k} ({:.2} s, {}): move the keyframes inside",
                k as f64 / fps,
                pnvs_core::Metres(pose.position)
            );
        }
        Pinhole::new(pose.yaw, pose.pitch, 1.0).with_context(|| format!("frame {k}'s angles"))?;
    }
    if let Projection::Perspective {
        width,
        height,
        fov_y,
    } = projection
    {
        ensure!(
            (16..=8192).contains(&width) && (16..=8192).contains(&height),
            "a {width}×{height} frame: each side must be within 16..=8192 pixels"
        );
        Pinhole::new(0.0, 0.0, fov_y).context("the field of view")?;
    }
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let started = Instant::now();
    let todo: Vec<usize> = (0..poses.len())
        .filter(|&k| !frame_path(out, k).is_file())
        .collect();
    let existing = poses.len() - todo.len();
    let bar = progress::bar(poses.len(), "frames", "render-path");
    bar.inc(existing as u64);
    let written = AtomicUsize::new(0);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .context("cannot start the worker threads")?;
    pool.install(|| {
        todo.par_iter().try_for_each(|&k| -> Result<()> {
            let pose = poses[k];
            let view = scene
                .view(models, pose.position)
                .with_context(|| format!("frame {k}"))?;
            let image = match projection {
                Projection::Equirect => view.composite.image,
                Projection::Perspective {
                    width,
                    height,
                    fov_y,
                } => {
                    let mut frame = FeatureMap::zeros(3, height, width)?;
                    let camera = Pinhole::new(pose.yaw, pose.pitch, fov_y)?;
                    perspective::render(view.composite.image.view(), frame.view_mut(), camera)?;
                    frame
                }
            };
            save_atomically(&image, &frame_path(out, k))?;
            written.fetch_add(1, Ordering::Relaxed);
            bar.inc(1);
            Ok(())
        })
    })?;
    bar.finish_and_clear();
    Ok(RenderReport {
        frames: poses.len(),
        written: written.into_inner(),
        existing,
        seconds: started.elapsed().as_secs_f64(),
    })
}
