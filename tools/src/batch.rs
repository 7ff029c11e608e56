//! Batch synthesis: every panorama of a folder (or of a PNVS split's `source_image/`) seen from
//! one or more camera translations, panoramas in parallel on the rayon pool.
//!
//! - Outputs are `OUT/{stem}_x{X}_y{Y}_z{Z}.png` (metres, two decimals); each is written to a
//!   hidden temporary file in `OUT` and renamed into place, so a crash leaves no partial image
//!   under a final name, and a rerun skips the outputs that exist (resumable).
//! - `shard` ([`Shard`]) takes the panoramas `i` (in sorted order) with `i mod m = k − 1`, the scheme
//!   of `pnvs dataset`: `m` jobs of a batch scheduler split the work with no overlap.
//! - A panorama that cannot be read or prepared (or whose given depth map cannot be read), or a
//!   move that leaves its room, is reported with its path and skipped; with `strict` the first
//!   failure stops the run (views already written stay).

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use pnvs_core::{CameraHeight, DVec3, FeatureMap};
use pnvs_pipeline::{Models, Scene, SceneLayout};
use rayon::prelude::*;

use crate::image_io;
use crate::shard::Shard;

/// What to synthesize.
#[derive(Clone, Debug)]
pub struct BatchSpec {
    /// The panoramas, in the order shards are cut.
    pub inputs: Vec<PathBuf>,
    /// Camera translations, metres (source camera frame).
    pub translations: Vec<DVec3>,
    /// Output folder.
    pub out: PathBuf,
    /// This shard.
    pub shard: Shard,
    /// Stop at the first failure instead of reporting it and going on.
    pub strict: bool,
    /// Write the full-resolution composite instead of the networks' view.
    pub full_resolution: bool,
    /// Camera height above the floor assumed for every panorama.
    pub camera_height: CameraHeight,
    /// Panoramas synthesized at once.
    pub threads: usize,
    /// Distance maps in place of the depth network's: a folder of 16-bit PNGs in millimetres
    /// named like the panoramas (`{stem}.png`, as a PNVS split's `source_depth/`), or the one
    /// map of a single panorama.
    pub depth: Option<PathBuf>,
    /// How each panorama's tilt is treated ([`crate::upright::prepare`]; with `depth` every
    /// panorama is taken as upright, as its distance map describes it).
    pub upright: crate::upright::Mode,
    /// Write the views upright instead of turned back into each input's orientation.
    pub keep_upright: bool,
}

/// What a batch did.
#[derive(Clone, Debug, Default)]
pub struct BatchReport {
    /// Panoramas of this shard.
    pub panoramas: usize,
    /// Views written now.
    pub written: usize,
    /// Views already there, skipped.
    pub existing: usize,
    /// Failures: the panorama and what went wrong (with the translation when only that view
    /// failed).
    pub failed: Vec<(PathBuf, String)>,
    /// Wall-clock seconds.
    pub seconds: f64,
}

impl BatchReport {
    /// Views written per second.
    #[must_use]
    pub fn views_per_second(&self) -> f64 {
        self.written as f64 / self.seconds.max(1e-9)
    }
}

/// The panoramas under `path`: the file itself, the PNG and JPEG files of a folder, or those of
/// its `source_image/` when it is a PNVS split; sorted by name.
///
/// # Errors
/// When `path` cannot be read or holds no panorama.
pub fn list_inputs(path: &Path) -> Result<Vec<PathBuf>> {
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    let dir = if path.join("source_image").is_dir() {
        path.join("source_image")
    } else {
        path.to_path_buf()
    };
    let entries = std::fs::read_dir(&dir)
        .with_context(|| format!("cannot read the folder {}", dir.display()))?;
    let mut inputs = Vec::new();
    for entry in entries {
        let p = entry
            .with_context(|| format!("cannot read the folder {}", dir.display()))?
            .path();
        let image = p
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| matches!(e.to_ascii_lowercase().as_str(), "png" | "jpg" | "jpeg"));
        if image && p.is_file() {
            inputs.push(p);
        }
    }
    inputs.sort();
    ensure!(
        !inputs.is_empty(),
        "no PNG or JPEG panorama in {}",
        dir.display()
    );
    Ok(inputs)
}

/// The output file name of panorama `input` moved by `t`.
///
/// # Examples
/// ```
/// use pnvs_core::DVec3;
/// let name = pnvs_tools::batch::output_name(std::path::Path::new("in/room 1.jpg"), DVec3::new(0.5, -0.25, 0.0));
/// assert_eq!(name, "room 1_x0.50_y-0.25_z0.00.png");
/// ```
#[must_use]
pub fn output_name(input: &Path, t: DVec3) -> String {
    let stem = input
        .file_stem()
        .map_or_else(|| "panorama".into(), |s| s.to_string_lossy().into_owned());
    // -0.00 reads as 0.00.
    let f = |x: f64| format!("{:.2}", if x.abs() < 0.005 { 0.0 } else { x });
    format!("{stem}_x{}_y{}_z{}.png", f(t.x), f(t.y), f(t.z))
}

/// Writes `image` to `path` through a hidden temporary file in the same folder.
pub(crate) fn save_atomically(image: &FeatureMap, path: &Path) -> Result<()> {
    let name = path
        .file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
    let partial = path.with_file_name(format!(".{name}.partial.png"));
    let rgb = image::DynamicImage::ImageRgb8(image_io::to_rgb8(image.view())?);
    image_io::save(&rgb, &partial)?;
    std::fs::rename(&partial, path)
        .with_context(|| format!("cannot move {} to {}", partial.display(), path.display()))
}

/// Counters shared by the workers, and the progress bar.
struct Progress {
    started: Instant,
    written: AtomicUsize,
    existing: AtomicUsize,
    bar: indicatif::ProgressBar,
}

impl Progress {
    fn panorama_done(&self) {
        let written = self.written.load(Ordering::Relaxed);
        self.bar.set_message(format!("{written} views"));
        self.bar.inc(1);
    }
}

/// Synthesizes the views of one panorama that are not there yet; returns the failed views.
fn one(
    spec: &BatchSpec,
    models: &Models,
    input: &Path,
    progress: &Progress,
) -> Result<Vec<String>> {
    let todo: Vec<(DVec3, PathBuf)> = spec
        .translations
        .iter()
        .map(|&t| (t, spec.out.join(output_name(input, t))))
        .filter(|(_, path)| {
            let exists = path.is_file();
            if exists {
                progress.existing.fetch_add(1, Ordering::Relaxed);
            }
            !exists
        })
        .collect();
    if todo.is_empty() {
        return Ok(Vec::new());
    }
    let (image, metadata) = image_io::read_panorama_with_metadata(input)?;
    let mode = if spec.depth.is_some() && spec.upright == crate::upright::Mode::Auto {
        crate::upright::Mode::Off
    } else {
        spec.upright
    };
    // Views are written as 8-bit images: an HDR panorama's tone-mapped copy is enough.
    let panorama = image_io::Panorama {
        image,
        metadata,
        known: None,
        hdr: None,
    };
    let prepared = crate::upright::prepare(panorama, mode)?;
    let full = prepared.image;
    let turn_back = (!spec.keep_upright && !prepared.rotation.is_identity())
        .then(|| prepared.rotation.inverse());
    let depth = match &spec.depth {
        None => None,
        Some(path) if path.is_file() => Some(read_depth(path, &full)?),
        Some(dir) => {
            let stem = input.file_stem().unwrap_or_default().to_string_lossy();
            Some(read_depth(&dir.join(format!("{stem}.png")), &full)?)
        }
    };
    let scene = scene(
        models,
        &full,
        SceneLayout::Estimated,
        depth.as_ref(),
        spec.camera_height,
    )
    .context("cannot prepare the panorama")?;
    let mut failed = Vec::new();
    for (t, path) in todo {
        let view = if spec.full_resolution {
            scene.view(models, t).map(|v| v.composite.image)
        } else {
            scene.learned(models, t).map(|s| s.image)
        };
        match view {
            Ok(image) => {
                let image = match &turn_back {
                    Some(r) => crate::upright::rotated(&image, r)?,
                    None => image,
                };
                save_atomically(&image, &path)?;
                progress.written.fetch_add(1, Ordering::Relaxed);
            }
            Err(e) if spec.strict => bail!("moved by {}: {e}", pnvs_core::Metres(t)),
            Err(e) => failed.push(format!("moved by {}: {e}", pnvs_core::Metres(t))),
        }
    }
    Ok(failed)
}

/// A 16-bit distance map in millimetres of `panorama`'s size, in metres.
///
/// # Errors
/// An unreadable file, or one that is not a 16-bit PNG of the panorama's size (naming it).
pub fn read_depth(path: &Path, panorama: &FeatureMap) -> Result<FeatureMap> {
    let (w, h) = (panorama.width(), panorama.height());
    Ok(FeatureMap::from_vec(
        image_io::read_depth_mm(path, w, h)?,
        1,
        h,
        w,
    )?)
}

/// The scene of one panorama: encoded, its room fitted (or given by `layout`), and its depth
/// estimated over that room — or `depth`, when given.
///
/// # Errors
/// As [`Scene::new`].
pub fn scene(
    models: &Models,
    full: &FeatureMap,
    layout: SceneLayout<'_>,
    depth: Option<&FeatureMap>,
    height: CameraHeight,
) -> Result<Scene, pnvs_pipeline::PipelineError> {
    match depth {
        None => Scene::new(models, full, layout, height),
        Some(depth) => {
            let encoded = models.encode(&models.fit_image(full)?)?;
            Scene::from_encoded(models, full, encoded, Some(depth), layout, height)
        }
    }
}

/// Runs the batch (module docs), with a progress line on stderr.
///
/// # Errors
/// An output folder that cannot be created, or with `strict` the first
/// failure (naming the panorama).
pub fn run(spec: &BatchSpec, models: &Models) -> Result<BatchReport> {
    ensure!(!spec.translations.is_empty(), "no translation given");
    std::fs::create_dir_all(&spec.out)
        .with_context(|| format!("cannot create {}", spec.out.display()))?;
    let inputs: Vec<&PathBuf> = spec
        .inputs
        .iter()
        .enumerate()
        .filter(|&(i, _)| spec.shard.holds(i))
        .map(|(_, p)| p)
        .collect();
    let progress = Progress {
        started: Instant::now(),
        written: AtomicUsize::new(0),
        existing: AtomicUsize::new(0),
        bar: crate::progress::bar(inputs.len(), "panoramas", "synthesize"),
    };
    let stop = AtomicBool::new(false);
    let failed = Mutex::new(Vec::new());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(spec.threads.max(1))
        .build()
        .context("cannot start the worker threads")?;
    let first_error = pool.install(|| {
        inputs
            .par_iter()
            .with_max_len(1)
            .try_for_each(|input| -> Result<()> {
                if stop.load(Ordering::Relaxed) {
                    return Ok(());
                }
                let result = one(spec, models, input, &progress);
                let mut failed = failed
                    .lock()
                    .unwrap_or_else(std::sync::PoisonError::into_inner);
                match result {
                    Ok(views) => failed.extend(views.into_iter().map(|e| ((*input).clone(), e))),
                    Err(e) if spec.strict => {
                        stop.store(true, Ordering::Relaxed);
                        return Err(e.context(input.display().to_string()));
                    }
                    Err(e) => failed.push(((*input).clone(), format!("{e:#}"))),
                }
                drop(failed);
                progress.panorama_done();
                Ok(())
            })
    });
    progress.bar.finish_and_clear();
    first_error?;
    let mut failed = failed
        .into_inner()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    failed.sort();
    Ok(BatchReport {
        panoramas: inputs.len(),
        written: progress.written.into_inner(),
        existing: progress.existing.into_inner(),
        failed,
        seconds: progress.started.elapsed().as_secs_f64(),
    })
}
