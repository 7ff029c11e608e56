//! Jobs of the learned pipeline (`pnvs-wasm`): quality of its depth and layout estimates on a
//! dataset, and cycle consistency (there and back again) on a panorama without ground truth.

use std::path::Path;

use anyhow::{Context, Result};
use pnvs_core::{
    CameraHeight, CornerOptions, DVec3, FeatureMap, FeatureMapRef, Room, SplatOptions, SplatOutput,
    postprocess, splat,
};
use pnvs_wasm::{DepthInput, LayoutInput, Models, Synthesis};

use crate::dataset;
use crate::eval::downsample;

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
    let mut sources: Vec<(String, usize)> = dataset::read_split(dir, split)?;
    sources.dedup_by(|a, b| a.0 == b.0);
    if let Some(limit) = limit {
        sources.truncate(limit);
    }
    let mut out = Vec::new();
    for (n, (source, index)) in sources.iter().enumerate() {
        let mut sample = dataset::read_sample(dir, source, *index)?;
        downsample(&mut sample, factor)?;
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
                let mut errors = postprocess::corner_errors(&truth, &fit.room, grid);
                errors.sort_by(f64::total_cmp);
                let median = errors.get(errors.len() / 2).copied();
                (
                    median,
                    postprocess::layout_iou(&truth, &fit.room, 256).1,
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

/// The outcome of [`cycle`].
#[derive(Clone, Debug)]
pub struct Cycle {
    /// The view from the moved camera.
    pub there: Synthesis,
    /// That view synthesized back at the source camera.
    pub back: Synthesis,
    /// `true` for source pixels visible in both directions.
    pub visible: Vec<bool>,
    /// PSNR of `back` against the source over `visible`, dB.
    pub psnr: f64,
}

/// Synthesizes the view at `t`, then from it the view back at the source, and compares the
/// result with the source where both directions see the surface. The way back uses the way
/// there's room (moved by `t`) and its splat depth, so the second half tests the synthesis and
/// not a second layout estimate.
///
/// # Errors
/// As [`Models::synthesize`]; also when no room fits the estimated layout (nothing to move
/// back with).
pub fn cycle(
    models: &Models,
    image: &FeatureMap,
    t: DVec3,
    depth: DepthInput<'_>,
    layout: LayoutInput<'_>,
) -> Result<Cycle> {
    let there = models.synthesize(image, t, depth, layout)?;
    let Some(room) = &there.room else {
        let why = there
            .layout_error
            .map_or_else(String::new, |e| e.to_string());
        anyhow::bail!("the estimated layout cannot be moved back with: {why}");
    };
    let room = room.moved(t)?;
    let back = models.synthesize(
        &there.image,
        -t,
        DepthInput::Given(&there.depth),
        LayoutInput::Room(&room),
    )?;
    // A source pixel is visible both ways when the target pixels the way there covered, carried
    // back with the same depth, cover it.
    let (h, w) = (image.height(), image.width());
    let covered: Vec<f32> = there
        .coverage
        .iter()
        .map(|&c| f32::from(u8::from(c > 0.01)))
        .collect();
    let mut carried = FeatureMap::zeros(1, h, w)?;
    let (mut weights, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
    splat(
        FeatureMapRef::from_slice(&covered, 1, h, w)?,
        &there.depth,
        -t,
        SplatOutput {
            features: carried.view_mut(),
            weights: &mut weights,
            depth: &mut zbuf,
        },
        SplatOptions::default(),
    )?;
    let visible: Vec<bool> = carried
        .as_slice()
        .iter()
        .zip(&weights)
        .map(|(&c, &w)| c > 0.99 && w > 0.01)
        .collect();
    let plane = h * w;
    let (a, b) = (image.as_slice(), back.image.as_slice());
    let (mut sq, mut n) = (0.0f64, 0usize);
    for (k, _) in visible.iter().enumerate().filter(|(_, v)| **v) {
        for c in 0..3 {
            let d = f64::from(a[c * plane + k] - b[c * plane + k]);
            sq += d * d;
        }
        n += 3;
    }
    let mse = sq / n.max(1) as f64;
    Ok(Cycle {
        there,
        back,
        visible,
        psnr: if mse > 0.0 {
            -10.0 * mse.log10()
        } else {
            f64::INFINITY
        },
    })
}
