//! Cycle consistency of the learned pipeline on a panorama without ground truth: synthesize the
//! view at `t`, then from it the view back at the source, and compare with the source where both
//! moves see.

use anyhow::Result;
use pnvs_core::{DVec3, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput, splat};
use pnvs_wasm::{DepthInput, LayoutInput, Models, Synthesis};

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
