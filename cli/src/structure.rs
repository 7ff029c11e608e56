//! `pnvs eval-structure`: the quality of the learned pipeline's depth (G_D) and layout (G_L
//! through the post-processing) estimates on a PNVS-format dataset, per source and summarized.

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, CornerOptions, Room, layout_metrics};
use pnvs_wasm::Models;

use crate::{files, samples};

/// Depth and layout quality of one source view.
#[derive(Clone, Debug)]
pub struct StructureScore {
    /// Source name.
    pub name: String,
    /// Mean |D − D*| / D* over pixels with a reading.
    pub abs_rel: f64,
    /// √ mean (D − D*)², metres.
    pub rmse: f64,
    /// Median corner error of the fitted room's visible corners, pixels of the network grid;
    /// `None` when no room fits.
    pub corner_error: Option<f64>,
    /// 3D IoU of the fitted room with the true room (0 when no room fits).
    pub iou_3d: f64,
    /// Whether the post-processing fell back to a cuboid.
    pub cuboid_fallback: bool,
}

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
    let mut sources = files::read_split(dir, split)?;
    sources.dedup_by(|a, b| (&a.scene, &a.room) == (&b.scene, &b.room));
    if let Some(limit) = limit {
        sources.truncate(limit);
    }
    let mut out = Vec::new();
    for (n, entry) in sources.iter().enumerate() {
        let source = &entry.source();
        let mut sample = samples::read_sample(dir, source, entry.index)?;
        sample.downsample(factor)?;
        let image = models.fit_image(&sample.source)?;
        let encoded = models.encode(&image)?;
        let (mut rel, mut sq, mut count) = (0.0, 0.0, 0usize);
        for (&p, &g) in encoded.depth.as_slice().iter().zip(&sample.source_depth) {
            if g > 0.0 {
                let (p, g) = (f64::from(p), f64::from(g));
                rel += (p - g).abs() / g;
                sq += (p - g) * (p - g);
                count += 1;
            }
        }
        let count = count.max(1) as f64;
        let height = CameraHeight::new(sample.camera_height())?;
        let grid = image.grid()?;
        let truth = Room::from_corners(
            grid,
            &sample.source_layout,
            height,
            CornerOptions::default(),
        )
        .with_context(|| format!("{source}: the true layout is not a room"))?;
        let fit = pnvs_core::fit_layout(
            encoded.boundary.view(),
            encoded.corner.view(),
            height,
            pnvs_core::FitOptions::default(),
        );
        let (corner_error, iou_3d, cuboid_fallback) = match &fit {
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
            abs_rel: rel / count,
            rmse: (sq / count).sqrt(),
            corner_error,
            iou_3d,
            cuboid_fallback,
        });
        eprint!("\r{}: {}/{} sources", dir.display(), n + 1, sources.len());
    }
    eprintln!();
    Ok(out)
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
        "| set | sources | depth AbsRel | depth RMSE (m) | corner error median (px) | 3D IoU mean | 3D IoU median | no fit | cuboid |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for (set, s) in rows {
        let _ = writeln!(
            out,
            "| {set} | {} | {:.4} | {:.4} | {:.2} | {:.4} | {:.4} | {} | {} |",
            s.sources,
            s.abs_rel,
            s.rmse,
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
        assert_eq!(
            (s.iou_median, s.no_fit, s.cuboid, s.sources),
            (0.6, 1, 1, 3)
        );
        let table = table(&[("hard".into(), s)]);
        assert!(
            table
                .lines()
                .nth(2)
                .unwrap()
                .starts_with("| hard | 3 | 0.2000 | 0.4000 | 9.00 |")
        );
        assert!(StructureSummary::of(&[]).corner_error.is_nan());
    }
}
