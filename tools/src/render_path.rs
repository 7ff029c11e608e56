//! `pnvs render-path`: the frames of a walk along a camera path ([`pnvs_formats::path`]), each
//! the learned full-resolution view at its position, written as equirectangular panoramas or
//! perspective frames (`OUT/frame_00000.png`, …) for a video.
//!
//! The path is sampled as the page's fly-through samples it (`web/video.js`): Catmull–Rom
//! through the keyframes' positions and angles (the yaw unwrapped, so the camera turns the short
//! way), each leg as long in time as it is in space at `speed`, a leg that only turns one
//! second. Frames are written through a temporary file and renamed, so a stopped run resumes
//! where it was: frames already there are skipped. Every position is checked against the room
//! before anything is rendered.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use pnvs_core::perspective::{self, Pinhole};
use pnvs_core::{Clearance, DVec3, FeatureMap};
use pnvs_formats::path::CameraPath;
use pnvs_pipeline::{Models, Scene};
use rayon::prelude::*;

use crate::batch::save_atomically;
use crate::progress;

/// Where the camera is and where it looks, radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Position, metres, source camera frame.
    pub position: DVec3,
    /// Heading, radians: 0 looks along +Y, π/2 along +X.
    pub yaw: f64,
    /// Elevation, radians, up positive.
    pub pitch: f64,
}

/// The poses of every frame of `path` at `fps` frames per second and `speed` metres per second
/// (module docs), the last keyframe included.
///
/// # Examples
/// ```
/// let path = pnvs_formats::path::parse(b"0 0 0\n0 1 0\n0 0 0\n", &pnvs_core::Limits::DEFAULT).unwrap();
/// let frames = pnvs_tools::render_path::sample(&path, 30.0, 0.5);
/// // Two 1 m legs at 0.5 m/s: 2 × 60 frames and the last pose.
/// assert_eq!(frames.len(), 121);
/// assert!((frames[60].position.y - 1.0).abs() < 1e-12 && frames[120].position.y == 0.0);
/// ```
#[must_use]
pub fn sample(path: &CameraPath, fps: f64, speed: f64) -> Vec<Pose> {
    let mut points: Vec<[f64; 5]> = path
        .keyframes
        .iter()
        .map(|k| {
            let p = k.position;
            [p.x, p.y, p.z, k.yaw.to_radians(), k.pitch.to_radians()]
        })
        .collect();
    for k in 1..points.len() {
        let d = (points[k][3] - points[k - 1][3] + 3.0 * std::f64::consts::PI)
            .rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        points[k][3] = points[k - 1][3] + d;
    }
    let n = points.len();
    if n == 0 {
        return Vec::new();
    }
    let at = |k: isize| -> [f64; 5] {
        if path.closed {
            points[k.rem_euclid(n as isize) as usize]
        } else {
            points[k.clamp(0, n as isize - 1) as usize]
        }
    };
    let legs = if path.closed { n } else { n - 1 };
    let pose = |v: [f64; 5]| Pose {
        position: DVec3::new(v[0], v[1], v[2]),
        yaw: v[3],
        pitch: v[4],
    };
    let mut frames = Vec::new();
    for s in 0..legs as isize {
        let (p0, p1, p2, p3) = (at(s - 1), at(s), at(s + 1), at(s + 2));
        let length =
            ((p2[0] - p1[0]).powi(2) + (p2[1] - p1[1]).powi(2) + (p2[2] - p1[2]).powi(2)).sqrt();
        let seconds = if length > 1e-6 { length / speed } else { 1.0 };
        let count = ((seconds * fps).round() as usize).max(1);
        for f in 0..count {
            let u = f as f64 / count as f64;
            let mut v = [0.0; 5];
            for i in 0..5 {
                v[i] = catmull_rom(p0[i], p1[i], p2[i], p3[i], u);
            }
            frames.push(pose(v));
        }
    }
    frames.push(pose(if path.closed {
        points[0]
    } else {
        points[n - 1]
    }));
    frames
}

fn catmull_rom(p0: f64, p1: f64, p2: f64, p3: f64, u: f64) -> f64 {
    let (u2, u3) = (u * u, u * u * u);
    0.5 * (2.0 * p1
        + (p2 - p0) * u
        + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * u2
        + (3.0 * p1 - p0 - 3.0 * p2 + p3) * u3)
}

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
