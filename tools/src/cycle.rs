//! Cycle consistency of the learned pipeline on a panorama without ground truth: synthesize the
//! view at `t`, then from it the view back at the source, and compare with the source where both
//! moves see.

use anyhow::Result;
use pnvs_core::splat::HOLE_WEIGHT;
use pnvs_core::{DVec3, FeatureMap, FeatureMapRef, SplatOptions, SplatOutput, splat};
use pnvs_pipeline::{DepthInput, LayoutInput, Models, Scene, Synthesis};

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

impl Cycle {
    /// The fraction of source pixels visible both ways.
    #[must_use]
    pub fn visible_fraction(&self) -> f64 {
        self.visible.iter().filter(|&&v| v).count() as f64 / self.visible.len().max(1) as f64
    }
}

/// [`cycle`] for a panorama of any size opened as `scene`: its image fitted to the networks'
/// grid, the networks' own depth, and the scene's room (fitted or given), as
/// `pnvs synthesize --cycle` runs it.
///
/// # Errors
/// As [`cycle`].
pub fn of_scene(models: &Models, full: &FeatureMap, scene: &Scene, t: DVec3) -> Result<Cycle> {
    let image = models.fit_image(full)?;
    cycle(
        models,
        &image,
        t,
        DepthInput::Network,
        LayoutInput::Room(scene.room()),
    )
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
        .map(|&c| f32::from(u8::from(c > HOLE_WEIGHT)))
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
        .map(|(&c, &w)| c > 0.99 && w > HOLE_WEIGHT)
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

#[cfg(test)]
mod tests {
    use super::*;
    use pnvs_core::CameraHeight;
    use pnvs_pipeline::SceneLayout;

    #[test]
    fn a_scene_goes_there_and_back_with_most_pixels_seen_both_ways() {
        let models = Models::shipped().unwrap();
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures");
        let full = crate::image_io::read_panorama(&dir.join("synthetic_90000_627665.png")).unwrap();
        let points = crate::files::read_layout(
            &dir.join("synthetic_90000_627665.layout.txt"),
            full.grid().unwrap(),
        )
        .unwrap()
        .points;
        let height = CameraHeight::new(1.3463).unwrap();
        let scene = Scene::new(&models, &full, SceneLayout::Points(&points), height).unwrap();
        let c = of_scene(&models, &full, &scene, DVec3::new(0.0, 0.3, 0.0)).unwrap();
        assert_eq!(c.back.image.height(), models.info().height);
        assert!(c.visible_fraction() > 0.5, "{}", c.visible_fraction());
        assert!(c.psnr > 15.0 && c.psnr.is_finite(), "{}", c.psnr);
    }
}
