//! `pnvs eval-structure`: the quality of the learned pipeline's depth (G_D) and layout (G_L
//! through the post-processing) estimates on a PNVS-format dataset, per source and summarized.
//! G_D refines a layout depth; it is scored over the room fitted to G_L's maps (what the
//! pipeline runs) and over the true room given as a layout file is, next to the bare layout
//! depths it starts from.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, CornerOptions, ProjectedCorner, Room, layout_metrics};
use pnvs_pipeline::{Models, RoomTrust};

use crate::samples;

/// Depth and layout quality of one source view.
#[derive(Clone, Debug)]
pub struct StructureScore {
    /// Source name.
    pub name: String,
    /// Mean |D − D*| / D* over pixels with a reading, G_D over the fitted room.
    pub abs_rel: f64,
    /// √ mean (D − D*)², metres, G_D over the fitted room.
    pub rmse: f64,
    /// AbsRel of G_D over the true room, given ([`RoomTrust::Given`]).
    pub abs_rel_true_layout: f64,
    /// AbsRel of the fitted room's bare layout depth (G_D's input).
    pub prior_abs_rel: f64,
    /// AbsRel of the true room's bare layout depth.
    pub true_prior_abs_rel: f64,
    /// AbsRel of G_D over the fitted room on the object pixels: where the true depth is at
    /// least [`OBJECT_MARGIN`] in front of the true room's layout depth (furniture, clutter);
    /// `None` when the view has none.
    pub object_abs_rel: Option<f64>,
    /// The fitted room's bare layout depth on the same pixels.
    pub object_prior_abs_rel: Option<f64>,
    /// Median corner error of the fitted room's visible corners, pixels of the network grid;
    /// `None` when no room fits.
    pub corner_error: Option<f64>,
    /// 3D IoU of the fitted room with the true room (0 when no room fits).
    pub iou_3d: f64,
    /// Whether the post-processing fell back to a cuboid.
    pub cuboid_fallback: bool,
}

/// How far in front of the true room's layout depth a true reading must be to count as an
/// object pixel (a fraction of the layout depth).
pub const OBJECT_MARGIN: f64 = 0.05;

/// Scores G_D and G_L (through the post-processing) on the sources of a split.
///
/// # Errors
/// When the split or a sample cannot be read, or the networks fail.
pub fn structure_scores(
    models: &Models,
    dir: &Path,
    split: &str,
    factor: usize,
    limit: Option<usize>,
) -> Result<Vec<StructureScore>> {
    let sources = samples::entries(dir, split, samples::Per::Source, limit)?;
    let mut out = Vec::new();
    let bar = crate::progress::bar(sources.len(), "sources", dir.display().to_string());
    for entry in &sources {
        let source = &entry.source();
        let mut sample = samples::read_sample(dir, source, entry.index)?;
        sample.downsample(factor)?;
        let height = CameraHeight::new(sample.camera_height())?;
        let estimate = models.estimate(&sample.source, height)?;
        let encoded = &estimate.encoded;
        let grid = encoded.image.grid()?;
        let truth = Room::from_corners(
            grid,
            &sample.source_layout,
            height,
            CornerOptions::default(),
        )
        .with_context(|| format!("{source}: the true layout is not a room"))?;
        let fit = &estimate.fitted;
        let fitted_room = estimate.room();
        let gt = &sample.source_depth;
        let (abs_rel, rmse) = depth_errors(estimate.depth.as_slice(), gt);
        let (abs_rel_true_layout, _) = depth_errors(
            models
                .estimate_depth(encoded, Some(&truth), RoomTrust::Given)?
                .as_slice(),
            gt,
        );
        let (prior_abs_rel, _) = depth_errors(models.layout_depth(fitted_room)?.as_slice(), gt);
        let true_layout = models.layout_depth(Some(&truth))?;
        let (true_prior_abs_rel, _) = depth_errors(true_layout.as_slice(), gt);
        let objects: Vec<f32> = gt
            .iter()
            .zip(true_layout.as_slice())
            .map(|(&g, &l)| {
                if f64::from(g) < (1.0 - OBJECT_MARGIN) * f64::from(l) {
                    g
                } else {
                    0.0
                }
            })
            .collect();
        let on_objects = |depth: &[f32]| {
            objects
                .iter()
                .any(|&g| g > 0.0)
                .then(|| depth_errors(depth, &objects).0)
        };
        let object_abs_rel = on_objects(estimate.depth.as_slice());
        let object_prior_abs_rel = on_objects(models.layout_depth(fitted_room)?.as_slice());
        let (corner_error, iou_3d, cuboid_fallback) = match fit {
            Ok(fit) => {
                let mut errors = layout_metrics::corner_errors(&truth, &fit.room, grid)?;
                errors.sort_by(f64::total_cmp);
                let median = errors.get(errors.len() / 2).copied();
                (
                    median,
                    layout_metrics::layout_iou(&truth, &fit.room, 256)?.1,
                    fit.cuboid_fallback,
                )
            }
            Err(_) => (None, 0.0, false),
        };
        out.push(StructureScore {
            name: source.clone(),
            abs_rel,
            rmse,
            abs_rel_true_layout,
            prior_abs_rel,
            true_prior_abs_rel,
            object_abs_rel,
            object_prior_abs_rel,
            corner_error,
            iou_3d,
            cuboid_fallback,
        });
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(out)
}

/// The estimates on one panorama against a reference layout (a real panorama has no depth to
/// score against: the reference room's layout depth stands in for it where furniture rarely
/// stands, the upper half of the image: ceiling and upper walls).
#[derive(Clone, Debug)]
pub struct ReferenceScore {
    /// Median corner error of the fitted room's visible corners, pixels of the panorama's own
    /// grid; `None` when no room fits.
    pub corner_error: Option<f64>,
    /// 3D IoU of the fitted room with the reference room (0 when no room fits).
    pub iou_3d: f64,
    /// AbsRel of G_D (over the fitted room) against the reference layout depth, upper half.
    pub depth_abs_rel: f64,
    /// AbsRel of G_D over the reference room itself, upper half.
    pub depth_abs_rel_reference: f64,
    /// AbsRel of the fitted room's bare layout depth, upper half.
    pub prior_abs_rel: f64,
    /// The fitted room, if one fits.
    pub room: Option<Room>,
    /// How much the layout network's readings agree on the fitted room
    /// ([`pnvs_core::FittedLayout::agreement`]).
    pub agreement: Option<f64>,
    /// Each visible reference corner's errors, in the reference room's order (empty when no
    /// room fits): which corners make the median.
    pub corners: Vec<CornerError>,
}

/// One reference corner's distance to the fitted room's nearest corner points.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerError {
    /// The corner's column on the panorama's grid, pixels.
    pub column: f64,
    /// Its ceiling point's error, pixels.
    pub ceiling: f64,
    /// Its floor point's error, pixels.
    pub floor: f64,
}

/// Scores G_L (through the post-processing) and G_D on `image` against the reference layout
/// `points` (on the image's grid, file order) with the camera height `height`.
///
/// # Errors
/// When the reference is not a room around the camera or a network fails.
pub fn reference_scores(
    models: &Models,
    image: &pnvs_core::FeatureMap,
    points: &[pnvs_core::DVec2],
    height: CameraHeight,
) -> Result<ReferenceScore> {
    let truth_full = Room::from_corners(image.grid()?, points, height, CornerOptions::default())
        .context("the reference layout is not a room around the camera")?;
    let estimate = models.estimate(image, height)?;
    let fitted = estimate.room();
    let (corner_error, iou_3d, corners) = match fitted {
        Some(room) => {
            let mut errors = layout_metrics::corner_errors(&truth_full, room, image.grid()?)?;
            let mut projected = vec![ProjectedCorner::default(); truth_full.corners().len()];
            truth_full.project_corners(image.grid()?, &mut projected)?;
            // `corner_errors` gives a ceiling and a floor error per visible corner, in order.
            let corners = projected
                .iter()
                .filter(|c| c.visible)
                .zip(errors.chunks_exact(2))
                .map(|(c, e)| CornerError {
                    column: c.ceiling.x,
                    ceiling: e[0],
                    floor: e[1],
                })
                .collect();
            errors.sort_by(f64::total_cmp);
            (
                errors.get(errors.len() / 2).copied(),
                layout_metrics::layout_iou(&truth_full, room, 256)?.1,
                corners,
            )
        }
        None => (None, 0.0, Vec::new()),
    };
    let reference = models.layout_depth(Some(&truth_full))?;
    let upper = reference.as_slice().len() / 2;
    let score = |d: &pnvs_core::FeatureMap| {
        depth_errors(&d.as_slice()[..upper], &reference.as_slice()[..upper]).0
    };
    Ok(ReferenceScore {
        corner_error,
        iou_3d,
        depth_abs_rel: score(&estimate.depth),
        depth_abs_rel_reference: score(&models.estimate_depth(
            &estimate.encoded,
            Some(&truth_full),
            RoomTrust::Given,
        )?),
        prior_abs_rel: score(&models.layout_depth(fitted)?),
        room: fitted.cloned(),
        agreement: estimate.fitted.as_ref().ok().and_then(|f| f.agreement),
        corners,
    })
}

/// AbsRel and RMSE (metres) of `depth` against `truth` over the pixels with a reading.
fn depth_errors(depth: &[f32], truth: &[f32]) -> (f64, f64) {
    let (mut rel, mut sq, mut count) = (0.0, 0.0, 0usize);
    for (&p, &g) in depth.iter().zip(truth) {
        if g > 0.0 {
            let (p, g) = (f64::from(p), f64::from(g));
            rel += (p - g).abs() / g;
            sq += (p - g) * (p - g);
            count += 1;
        }
    }
    let count = count.max(1) as f64;
    (rel / count, (sq / count).sqrt())
}

/// The summary of one set's [`StructureScore`]s: the row of `pnvs eval-structure`'s table.
#[derive(Clone, Debug, PartialEq)]
pub struct StructureSummary {
    /// Sources scored.
    pub sources: usize,
    /// Mean depth AbsRel.
    pub abs_rel: f64,
    /// Mean depth RMSE, metres.
    pub rmse: f64,
    /// Mean AbsRel of G_D over the true room.
    pub abs_rel_true_layout: f64,
    /// Mean AbsRel of the fitted room's layout depth.
    pub prior_abs_rel: f64,
    /// Mean AbsRel of the true room's layout depth.
    pub true_prior_abs_rel: f64,
    /// Mean over the sources with object pixels of G_D's AbsRel on them.
    pub object_abs_rel: f64,
    /// The same for the fitted room's bare layout depth.
    pub object_prior_abs_rel: f64,
    /// Median over sources of the per-source median corner error, pixels (`NaN` when no room
    /// fitted anywhere).
    pub corner_error: f64,
    /// Mean 3D IoU.
    pub iou_mean: f64,
    /// Median 3D IoU.
    pub iou_median: f64,
    /// Sources where no room fitted.
    pub no_fit: usize,
    /// Sources where the cuboid fallback was used.
    pub cuboid: usize,
}

/// The mean of the values that exist (`NaN` for none).
fn mean_some(values: impl Iterator<Item = Option<f64>>) -> f64 {
    let (sum, n) = values
        .flatten()
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { f64::NAN } else { sum / n as f64 }
}

/// The upper median of `values` (`NaN` for none).
fn median(mut values: Vec<f64>) -> f64 {
    values.sort_by(f64::total_cmp);
    values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
}

impl StructureSummary {
    /// Summarizes per-source scores.
    #[must_use]
    pub fn of(scores: &[StructureScore]) -> Self {
        let n = scores.len().max(1) as f64;
        let mean = |f: fn(&StructureScore) -> f64| scores.iter().map(f).sum::<f64>() / n;
        Self {
            sources: scores.len(),
            abs_rel: mean(|s| s.abs_rel),
            rmse: mean(|s| s.rmse),
            abs_rel_true_layout: mean(|s| s.abs_rel_true_layout),
            prior_abs_rel: mean(|s| s.prior_abs_rel),
            true_prior_abs_rel: mean(|s| s.true_prior_abs_rel),
            object_abs_rel: mean_some(scores.iter().map(|s| s.object_abs_rel)),
            object_prior_abs_rel: mean_some(scores.iter().map(|s| s.object_prior_abs_rel)),
            corner_error: median(scores.iter().filter_map(|s| s.corner_error).collect()),
            iou_mean: mean(|s| s.iou_3d),
            iou_median: median(scores.iter().map(|s| s.iou_3d).collect()),
            no_fit: scores.iter().filter(|s| s.corner_error.is_none()).count(),
            cuboid: scores.iter().filter(|s| s.cuboid_fallback).count(),
        }
    }
}

/// The Markdown table of `pnvs eval-structure`: one row per `(set label, summary)`.
#[must_use]
pub fn table(rows: &[(String, StructureSummary)]) -> String {
    let mut out = String::from(
        "| set | sources | depth AbsRel | depth RMSE (m) | AbsRel, true room | layout depth AbsRel | true layout depth AbsRel | object AbsRel (layout depth) | corner error median (px) | 3D IoU mean | 3D IoU median | no fit | cuboid |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for (set, s) in rows {
        let _ = writeln!(
            out,
            "| {set} | {} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} | {:.4} ({:.4}) | {:.2} | {:.4} | {:.4} | {} | {} |",
            s.sources,
            s.abs_rel,
            s.rmse,
            s.abs_rel_true_layout,
            s.prior_abs_rel,
            s.true_prior_abs_rel,
            s.object_abs_rel,
            s.object_prior_abs_rel,
            s.corner_error,
            s.iou_mean,
            s.iou_median,
            s.no_fit,
            s.cuboid
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn score(abs_rel: f64, corner_error: Option<f64>, iou_3d: f64) -> StructureScore {
        StructureScore {
            name: String::new(),
            abs_rel,
            rmse: 2.0 * abs_rel,
            abs_rel_true_layout: abs_rel / 2.0,
            prior_abs_rel: abs_rel * 2.0,
            true_prior_abs_rel: abs_rel,
            object_abs_rel: corner_error.map(|_| abs_rel * 3.0),
            object_prior_abs_rel: Some(abs_rel * 4.0),
            corner_error,
            iou_3d,
            cuboid_fallback: corner_error.is_some_and(|e| e > 5.0),
        }
    }

    #[test]
    fn summary_means_medians_and_counts() {
        let scores = [
            score(0.1, Some(1.0), 0.9),
            score(0.2, None, 0.0),
            score(0.3, Some(9.0), 0.6),
        ];
        let s = StructureSummary::of(&scores);
        assert!((s.abs_rel - 0.2).abs() < 1e-12 && (s.rmse - 0.4).abs() < 1e-12);
        // Corner errors of the sources that fitted: [1, 9], upper median 9.
        assert_eq!(s.corner_error, 9.0);
        assert!((s.iou_mean - 0.5).abs() < 1e-12);
        // Object AbsRel over the two sources that have one: 3 × (0.1 + 0.3) / 2.
        assert!((s.object_abs_rel - 0.6).abs() < 1e-12);
        assert!((s.object_prior_abs_rel - 0.8).abs() < 1e-12);
        assert_eq!(
            (s.iou_median, s.no_fit, s.cuboid, s.sources),
            (0.6, 1, 1, 3)
        );
        let table = table(&[("hard".into(), s)]);
        assert!(table.lines().nth(2).unwrap().starts_with(
            "| hard | 3 | 0.2000 | 0.4000 | 0.1000 | 0.4000 | 0.2000 | 0.6000 (0.8000) | 9.00 |"
        ));
        assert!(StructureSummary::of(&[]).corner_error.is_nan());
    }
}
