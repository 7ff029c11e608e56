//! `pnvs eval`: methods run over a split of a PNVS-format dataset, scored with PSNR and SSIM as
//! in the paper, printed as a table and written per image as CSV.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, CornerOptions, DVec3, FeatureMap, Room};
use pnvs_formats::dataset::Axes;
use pnvs_pipeline::{DepthInput, Estimate, FullSource, LayoutInput, Models};
use rayon::prelude::*;

use crate::metrics::{psnr, ssim};
use crate::samples::{self, BadSample, Sample};
use crate::warp::{WarpSettings, hole_fraction, splat_view};
use pnvs_core::fill::push_pull;
use pnvs_pipeline::scene::composite_zbuffer;

/// A view synthesis method (`pnvs eval --methods` takes their names).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// Splat of the source with its ground-truth depth (2× upsampled), holes black.
    Geometry,
    /// The same, holes filled by push–pull across the seam.
    GeometryFill,
    /// `geometry-fill` at the renders' resolution, scored after area-averaging to the
    /// evaluation size: what the `-full` methods are to be compared with.
    GeometryFillFull,
    /// What a user without the learned depth and synthesis would run: the room fitted to G_L's
    /// layout → its layout depth → splat → push–pull.
    LayoutFill,
    /// The learned pipeline without G_S: G_D's depth over the fitted room → splat → push–pull.
    DepthFill,
    /// `depth-fill` at the renders' resolution, G_D's depth sharpened and upsampled as the
    /// composite's (`FullSource::estimated`), holes filled by push–pull there: `pnvs-full`
    /// without G_S, scored after area-averaging to the evaluation size.
    DepthFillFull,
    /// The learned pipeline with its own depth and layout (the paper's "ours").
    Pnvs,
    /// The learned pipeline with the ground-truth depth as input.
    PnvsGtDepth,
    /// The learned pipeline with the ground-truth depth and layout as input.
    PnvsGtDepthLayout,
    /// `pnvs` composited at the renders' resolution with the splat of the source
    /// (with the network's depth), scored after area-averaging to the evaluation size.
    PnvsFull,
    /// `pnvs-gt-depth` composited with the splat of the source with its ground-truth
    /// depth.
    PnvsGtDepthFull,
}

impl Method {
    /// The name used in tables and CSV.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Geometry => "geometry",
            Self::GeometryFill => "geometry-fill",
            Self::GeometryFillFull => "geometry-fill-full",
            Self::LayoutFill => "layout-fill",
            Self::DepthFill => "depth-fill",
            Self::DepthFillFull => "depth-fill-full",
            Self::Pnvs => "pnvs",
            Self::PnvsGtDepth => "pnvs-gt-depth",
            Self::PnvsGtDepthLayout => "pnvs-gt-depth-layout",
            Self::PnvsFull => "pnvs-full",
            Self::PnvsGtDepthFull => "pnvs-gt-depth-full",
        }
    }

    /// Whether the method runs the learned synthesis.
    #[must_use]
    pub const fn is_learned(self) -> bool {
        !matches!(
            self,
            Self::Geometry
                | Self::GeometryFill
                | Self::GeometryFillFull
                | Self::LayoutFill
                | Self::DepthFill
                | Self::DepthFillFull
        )
    }

    /// Whether the method needs the networks at all.
    #[must_use]
    pub const fn needs_models(self) -> bool {
        self.is_learned()
            || matches!(
                self,
                Self::LayoutFill | Self::DepthFill | Self::DepthFillFull
            )
    }

    /// Whether the method splats G_D's depth (the one [`EvalSpec::depth_oracle`] corrects).
    #[must_use]
    pub const fn uses_estimated_depth(self) -> bool {
        matches!(
            self,
            Self::DepthFill | Self::DepthFillFull | Self::Pnvs | Self::PnvsFull
        )
    }

    /// Whether the method composites at the renders' full resolution.
    #[must_use]
    pub const fn is_full_resolution(self) -> bool {
        matches!(
            self,
            Self::GeometryFillFull | Self::DepthFillFull | Self::PnvsFull | Self::PnvsGtDepthFull
        )
    }

    /// Synthesizes the target view of `sample` with the networks (`source`: the encoder's
    /// outputs and G_D's depth for the sample's source); returns the image and the hole
    /// fraction of the splat.
    ///
    /// # Errors
    /// When the move leaves the room or a network fails.
    pub fn run_learned(
        self,
        models: &Models,
        source: &Estimate,
        sample: &Sample,
        t: DVec3,
        hole_threshold: f32,
    ) -> Result<(FeatureMap, f64)> {
        let height = CameraHeight::new(sample.camera_height()).context("camera height")?;
        // The ground-truth depth on the networks' grid (the lower median of whole blocks).
        let gt_depth =
            pnvs_core::resample::fit_depth(&sample.source_depth_map()?, models.info().height)?;
        let depth = match self {
            Self::Pnvs | Self::PnvsFull => DepthInput::Given(source.depth.as_slice()),
            _ => DepthInput::Given(gt_depth.as_slice()),
        };
        let room;
        let layout = if self == Self::PnvsGtDepthLayout {
            room = Room::from_corners(
                sample.source.grid()?,
                &sample.source_layout,
                height,
                CornerOptions::default(),
            )
            .context("the ground-truth layout is not a room")?;
            LayoutInput::Room(&room)
        } else {
            LayoutInput::NetworkIfFits(height)
        };
        let out = models.synthesize_encoded(&source.encoded, t, depth, layout)?;
        let holes = out
            .coverage
            .iter()
            .filter(|&&w| w <= hole_threshold)
            .count();
        Ok((out.image, holes as f64 / out.coverage.len() as f64))
    }

    /// Synthesizes the target view of `sample` by splatting (`estimate`: the source's layout
    /// depth for [`Method::LayoutFill`], G_D's depth for [`Method::DepthFill`], on the sample's
    /// grid).
    ///
    /// # Errors
    /// When the splat refuses the sample's data.
    pub fn run(
        self,
        sample: &Sample,
        t: DVec3,
        settings: &WarpSettings,
        estimate: Option<&FeatureMap>,
    ) -> Result<(FeatureMap, f64)> {
        let depth = match (self, estimate) {
            (Self::LayoutFill | Self::DepthFill, Some(d)) => d.as_slice(),
            (Self::LayoutFill | Self::DepthFill, None) => {
                anyhow::bail!("{} needs the estimated depth", self.name())
            }
            _ => &sample.source_depth,
        };
        let splatted = splat_view(&sample.source, depth, t, settings)?;
        let missing = hole_fraction(&splatted.holes);
        let mut image = splatted.image;
        if matches!(
            self,
            Self::GeometryFill | Self::GeometryFillFull | Self::LayoutFill | Self::DepthFill
        ) {
            push_pull(&mut image, &splatted.holes)?;
        }
        Ok((image, missing))
    }
}

/// One scored image.
#[derive(Clone, Debug)]
pub struct Score {
    /// The dataset's label (its folder name).
    pub set: String,
    /// Sample name.
    pub name: String,
    /// Method label (the method's name, plus the models' tag).
    pub method: String,
    /// Translation length, metres.
    pub distance: f64,
    /// Fraction of target pixels nothing was splatted onto.
    pub missing: f64,
    /// PSNR, dB.
    pub psnr: f64,
    /// SSIM.
    pub ssim: f64,
    /// Squared error summed over the target pixels the source sees and over those it does not
    /// ([`Sample::seen`]; mean over the channels per pixel), with the pixel counts; zero counts
    /// without a target depth map.
    pub split: SplitError,
}

/// A view's squared error over the target pixels the source sees and over the rest.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SplitError {
    /// Σ over the seen pixels of the channels' mean squared error.
    pub seen: f64,
    /// Seen pixels.
    pub seen_pixels: usize,
    /// The same over the pixels the source does not see.
    pub unseen: f64,
    /// Pixels the source does not see.
    pub unseen_pixels: usize,
}

impl SplitError {
    /// The error of `image` against `target` split by `seen` (per pixel).
    ///
    /// # Errors
    /// When the maps or the mask differ in size.
    pub fn of(image: &FeatureMap, target: &FeatureMap, seen: &[bool]) -> Result<Self> {
        let plane = target.plane_len();
        anyhow::ensure!(
            image.as_slice().len() == target.as_slice().len() && seen.len() == plane,
            "the view, the target and the visibility mask differ in size"
        );
        let channels = target.channels();
        let mut split = Self::default();
        for (k, &seen) in seen.iter().enumerate() {
            let e: f64 = (0..channels)
                .map(|c| {
                    let d = f64::from(image.as_slice()[c * plane + k])
                        - f64::from(target.as_slice()[c * plane + k]);
                    d * d
                })
                .sum::<f64>()
                / channels as f64;
            if seen {
                split.seen += e;
                split.seen_pixels += 1;
            } else {
                split.unseen += e;
                split.unseen_pixels += 1;
            }
        }
        Ok(split)
    }

    /// PSNR (peak 1) of a sum of squared errors over `pixels`; `None` for no pixels.
    #[must_use]
    pub fn psnr(sum: f64, pixels: usize) -> Option<f64> {
        (pixels > 0).then(|| -10.0 * (sum / pixels as f64).max(1e-12).log10())
    }
}

/// How to evaluate.
#[derive(Clone, Debug)]
pub struct EvalSpec {
    /// Dataset folders (each one set: easy, hard, …), labelled by their last path component.
    pub data: Vec<PathBuf>,
    /// Split file name without `.txt`.
    pub split: String,
    /// Methods.
    pub methods: Vec<Method>,
    /// World-to-camera axis mapping of the dataset's camera files.
    pub axes: Axes,
    /// Stop at the first bad sample instead of reporting it and going on.
    pub strict: bool,
    /// Evaluate at most this many targets per set.
    pub limit: Option<usize>,
    /// Downsample every panorama by this integer factor first (2: 512×1024 → 256×512).
    pub downsample: usize,
    /// Splat settings.
    pub settings: WarpSettings,
    /// The networks of the learned methods.
    pub models: Option<std::sync::Arc<Models>>,
    /// Appended to the learned methods' names in tables and CSV (e.g. `-no-prior`).
    pub tag: String,
    /// An oracle analysis: the worst fraction of G_D's readings replaced by the true depth
    /// ([`depth_oracle`]) for the methods that splat G_D's depth; `None` for the plain scores.
    pub depth_oracle: Option<f64>,
}

impl EvalSpec {
    /// The label of `method` in tables and CSV.
    #[must_use]
    pub fn label(&self, method: Method) -> String {
        let mut label = method.name().to_owned();
        if method.is_learned() {
            label.push_str(&self.tag);
        }
        if let (Some(fraction), true) = (self.depth_oracle, method.uses_estimated_depth()) {
            write!(label, "-oracle{}%", 100.0 * fraction).expect("a String takes any write");
        }
        label
    }

    /// What the networks make of one source, once for all its targets and methods: encoded,
    /// its room fitted with the true camera height, and G_D's depth over it (with the oracle
    /// analysis applied, [`EvalSpec::depth_oracle`]).
    ///
    /// # Errors
    /// When a network fails or the camera height is invalid.
    pub fn estimate(&self, models: &Models, sample: &Sample) -> Result<Estimate> {
        let height = CameraHeight::new(sample.camera_height()).context("camera height")?;
        let mut estimate = models.estimate(&sample.source, height)?;
        if let Some(fraction) = self.depth_oracle {
            depth_oracle(&mut estimate.depth, sample, fraction)?;
        }
        Ok(estimate)
    }
}

/// Replaces the worst `fraction` of `depth`'s readings (a distance map of any 2:1 size, metres),
/// ranked by their error relative to the true depth of `sample`'s source reduced to `depth`'s
/// grid (the lower median of whole blocks, as the networks' ground truth), with that true depth.
/// Scored, it tells how much of the gap between an estimate and the true depth lies in its worst
/// readings (whole objects missed, silhouettes) and how much in the small errors everywhere.
///
/// # Errors
/// For a `fraction` outside `(0, 1]`, a `depth` that is not a one-channel 2:1 map, or one the
/// true depth cannot be reduced to.
pub fn depth_oracle(depth: &mut FeatureMap, sample: &Sample, fraction: f64) -> Result<()> {
    anyhow::ensure!(
        fraction > 0.0 && fraction <= 1.0,
        "an oracle fraction of {fraction}: it must be in (0, 1]"
    );
    anyhow::ensure!(
        depth.channels() == 1 && depth.width() == 2 * depth.height(),
        "a depth map of {} × {} × {}: one channel, twice as wide as high",
        depth.channels(),
        depth.height(),
        depth.width()
    );
    let truth = pnvs_core::resample::fit_depth(&sample.source_depth_map()?, depth.height())?;
    let truth = truth.as_slice();
    let depth = depth.as_mut_slice();
    // A true distance is positive wherever the renderer hit a surface; the floor on it only
    // keeps a degenerate reading from dividing by zero.
    let error: Vec<f32> = depth
        .iter()
        .zip(truth)
        .map(|(d, t)| (d - t).abs() / t.max(1e-3))
        .collect();
    let mut order: Vec<usize> = (0..error.len()).collect();
    order.sort_unstable_by(|&a, &b| error[b].total_cmp(&error[a]));
    let worst = ((fraction * error.len() as f64).round() as usize).min(error.len());
    for &k in &order[..worst] {
        depth[k] = truth[k];
    }
    Ok(())
}

/// The learned view of `method` (its name without `-full`) for `sample`, at the networks' size.
fn learned_view(
    spec: &EvalSpec,
    method: Method,
    cache: &mut Option<Estimate>,
    sample: &Sample,
    t: DVec3,
) -> Result<(FeatureMap, f64)> {
    let models = spec
        .models
        .as_deref()
        .context("the learned methods need --models")?;
    let encoded = cached_estimate(spec, models, cache, sample)?;
    let base = match method {
        Method::PnvsFull => Method::Pnvs,
        Method::PnvsGtDepthFull => Method::PnvsGtDepth,
        m => m,
    };
    base.run_learned(models, encoded, sample, t, spec.settings.hole_threshold)
}

/// The networks' estimate of `sample`'s source, made once per sample into `cache`
/// ([`EvalSpec::estimate`]).
fn cached_estimate<'a>(
    spec: &EvalSpec,
    models: &Models,
    cache: &'a mut Option<Estimate>,
    sample: &Sample,
) -> Result<&'a Estimate> {
    if cache.is_none() {
        *cache = Some(spec.estimate(models, sample)?);
    }
    cache.as_ref().context("the encoder ran")
}

/// The composite's source for the learned pipeline: `original`'s panorama with the networks'
/// depth `estimate` of it, sharpened and upsampled ([`FullSource::estimated`]).
fn estimated_source(original: &Sample, estimate: &Estimate) -> Result<FullSource> {
    Ok(FullSource::estimated(
        &original.source,
        &estimate.depth,
        estimate.room(),
        &estimate.encoded.image,
    )?)
}

/// Brings a view to the evaluation size: area averages down, bilinear up.
fn to_size(image: FeatureMap, height: usize) -> Result<FeatureMap> {
    Ok(if image.height() == height {
        image
    } else {
        pnvs_core::resample::fit(&image, height)?
    })
}

/// Scores one split entry with every method.
fn score(spec: &EvalSpec, dir: &Path, set: &str, source: &str, index: usize) -> Result<Vec<Score>> {
    let mut sample = samples::read_sample(dir, source, index)?;
    let original = spec
        .methods
        .iter()
        .any(|m| m.is_full_resolution())
        .then(|| sample.clone());
    sample.downsample(spec.downsample)?;
    let t = sample.translation(&spec.axes);
    let size = sample.target.height();
    let seen = sample.seen(&spec.axes)?;
    let mut out = Vec::new();
    let mut cache = None;
    for &method in &spec.methods {
        let (image, missing) = if method == Method::GeometryFillFull {
            let original = original
                .as_ref()
                .context("kept for the full-resolution methods")?;
            let (image, missing) = Method::GeometryFill.run(original, t, &spec.settings, None)?;
            (to_size(image, size)?, missing)
        } else if method == Method::DepthFillFull {
            let original = original
                .as_ref()
                .context("kept for the full-resolution methods")?;
            let models = spec
                .models
                .as_deref()
                .context("depth-fill-full needs --models")?;
            let estimate = cached_estimate(spec, models, &mut cache, &sample)?;
            let full = estimated_source(original, estimate)?;
            let (mut image, holes) = full.geometry(t, composite_zbuffer(false))?;
            push_pull(&mut image, &holes)?;
            (to_size(image, size)?, hole_fraction(&holes))
        } else if method.is_full_resolution() {
            let original = original
                .as_ref()
                .context("kept for the full-resolution methods")?;
            let (learned, _) = learned_view(spec, method, &mut cache, &sample, t)?;
            let full = if method == Method::PnvsFull {
                estimated_source(original, cache.as_ref().context("the encoder ran")?)?
            } else {
                let depth = original.source_depth_map()?;
                let room = cache.as_ref().and_then(Estimate::room);
                FullSource::new(&original.source, &depth, composite_zbuffer(true))?.with_room(room)
            };
            let composite = full.composite(&learned, t)?;
            (
                to_size(composite.image, size)?,
                hole_fraction(&composite.holes),
            )
        } else if method.is_learned() {
            let (image, missing) = learned_view(spec, method, &mut cache, &sample, t)?;
            (to_size(image, size)?, missing)
        } else if matches!(method, Method::LayoutFill | Method::DepthFill) {
            let models = spec
                .models
                .as_deref()
                .with_context(|| format!("{} needs --models", method.name()))?;
            let source = cached_estimate(spec, models, &mut cache, &sample)?;
            let grid = sample.source.grid()?;
            let depth = if method == Method::DepthFill {
                pnvs_core::resample::fit_depth(&source.depth, grid.height() as usize)?
            } else {
                pnvs_pipeline::pipeline::prior_depth(source.room(), grid.height() as usize)?
            };
            method.run(&sample, t, &spec.settings, Some(&depth))?
        } else {
            method.run(&sample, t, &spec.settings, None)?
        };
        out.push(Score {
            set: set.to_owned(),
            name: sample.name.clone(),
            method: spec.label(method),
            distance: t.length(),
            missing,
            psnr: psnr(sample.target.view(), image.view())?,
            ssim: ssim(sample.target.view(), image.view())?,
            split: match &seen {
                Some(seen) => SplitError::of(&image, &sample.target, seen)?,
                None => SplitError::default(),
            },
        });
    }
    Ok(out)
}

/// Runs the evaluation on `threads` threads; returns the scores (in split order) and the samples
/// that could not be read.
///
/// # Errors
/// When a split file is unreadable, or with `strict`, at the first bad sample (in split order).
pub fn run(spec: &EvalSpec, threads: usize) -> Result<(Vec<Score>, Vec<BadSample>)> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .build()
        .context("cannot start the worker threads")?;
    let mut scores = Vec::new();
    let mut bad = Vec::new();
    for dir in &spec.data {
        let set = samples::set_label(dir);
        let entries = samples::entries(dir, &spec.split, samples::Per::Target, spec.limit)?;
        // With --strict the first failure stops the samples not started yet; the scores come
        // back in split order however the pool shares the work.
        let stop = AtomicBool::new(false);
        let bar = crate::progress::bar(entries.len(), "targets", set.clone());
        let results: Vec<Option<Result<Vec<Score>>>> = pool.install(|| {
            entries
                .par_iter()
                .map(|entry| {
                    if stop.load(Ordering::Relaxed) {
                        return None;
                    }
                    let result = score(spec, dir, &set, &entry.source(), entry.index);
                    if result.is_err() && spec.strict {
                        stop.store(true, Ordering::Relaxed);
                    }
                    bar.inc(1);
                    Some(result)
                })
                .collect()
        });
        bar.finish_and_clear();
        for (entry, result) in entries.iter().zip(results) {
            match result {
                Some(Ok(s)) => scores.extend(s),
                Some(Err(error)) => {
                    let name = format!("{}/{}", dir.display(), entry.target());
                    if spec.strict {
                        return Err(error.context(name));
                    }
                    eprintln!("bad sample {name}: {error:#}");
                    bad.push(BadSample { name, error });
                }
                None => {}
            }
        }
    }
    Ok((scores, bad))
}

/// The paper-style table: one row per method, PSNR and SSIM per set (means over targets).
#[must_use]
pub fn table(scores: &[Score], sets: &[String], methods: &[String]) -> String {
    let mut out = per_set_table(scores, sets, methods, ["PSNR", "SSIM", "missing"], |rows| {
        let n = rows.len().max(1) as f64;
        let mean = |f: fn(&Score) -> f64| rows.iter().map(|s| f(s)).sum::<f64>() / n;
        format!(
            "{:.2} | {:.4} | {:.2}%",
            mean(|s| s.psnr),
            mean(|s| s.ssim),
            100.0 * mean(|s| s.missing)
        )
    });
    let counts: Vec<String> = sets
        .iter()
        .map(|set| {
            format!(
                "{set}: {}",
                scores
                    .iter()
                    .filter(|s| &s.set == set && s.method == methods[0])
                    .count()
            )
        })
        .collect();
    writeln!(out, "\ntargets per set: {}", counts.join(", ")).unwrap();
    if scores.iter().any(|s| s.split.unseen_pixels > 0) {
        // PSNR over the target pixels the source sees and over those it does not (the squared
        // error pooled over each set's targets), and the share of the pixels not seen.
        out.push_str(
            "\nPSNR over the target pixels the source sees / does not see (pooled over the set):\n\n",
        );
        out.push_str(&per_set_table(
            scores,
            sets,
            methods,
            ["seen", "unseen", "unseen share"],
            |rows| {
                let mut total = SplitError::default();
                for s in rows {
                    total.seen += s.split.seen;
                    total.seen_pixels += s.split.seen_pixels;
                    total.unseen += s.split.unseen;
                    total.unseen_pixels += s.split.unseen_pixels;
                }
                let show = |x: Option<f64>| x.map_or_else(|| "—".to_owned(), |x| format!("{x:.2}"));
                let pixels = (total.seen_pixels + total.unseen_pixels).max(1);
                format!(
                    "{} | {} | {:.2}%",
                    show(SplitError::psnr(total.seen, total.seen_pixels)),
                    show(SplitError::psnr(total.unseen, total.unseen_pixels)),
                    100.0 * total.unseen_pixels as f64 / pixels as f64
                )
            },
        ));
    }
    out
}

/// A Markdown table with one row per method and three `columns` per set, whose cells `cells`
/// writes from the set's scores of the method.
fn per_set_table(
    scores: &[Score],
    sets: &[String],
    methods: &[String],
    columns: [&str; 3],
    cells: impl Fn(&[&Score]) -> String,
) -> String {
    let mut out = String::from("| method |");
    for set in sets {
        for column in columns {
            write!(out, " {set} {column} |").unwrap();
        }
    }
    writeln!(out).unwrap();
    writeln!(out, "|---|{}", "---|---|---|".repeat(sets.len())).unwrap();
    for m in methods {
        write!(out, "| {m} |").unwrap();
        for set in sets {
            let rows: Vec<&Score> = scores
                .iter()
                .filter(|s| &s.set == set && &s.method == m)
                .collect();
            write!(out, " {} |", cells(&rows)).unwrap();
        }
        writeln!(out).unwrap();
    }
    out
}

/// Per-image CSV.
#[must_use]
pub fn csv(scores: &[Score]) -> String {
    let mut out = String::from(
        "set,name,method,distance_m,missing,psnr_db,ssim,unseen,psnr_seen_db,psnr_unseen_db\n",
    );
    for s in scores {
        let p = &s.split;
        let pixels = (p.seen_pixels + p.unseen_pixels).max(1);
        let show = |x: Option<f64>| x.map_or_else(String::new, |x| format!("{x:.4}"));
        writeln!(
            out,
            "{},{},{},{:.4},{:.6},{:.4},{:.6},{:.6},{},{}",
            s.set,
            s.name,
            s.method,
            s.distance,
            s.missing,
            s.psnr,
            s.ssim,
            p.unseen_pixels as f64 / pixels as f64,
            show(SplitError::psnr(p.seen, p.seen_pixels)),
            show(SplitError::psnr(p.unseen, p.unseen_pixels))
        )
        .unwrap();
    }
    out
}
