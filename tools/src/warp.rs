//! The geometric view synthesis path without networks: room from the layout and camera height,
//! depth from the layout (or a depth map), 2× nearest upsampling, splat into the moved camera, the
//! moved layout drawn over the result.

use anyhow::{Context, Result, ensure};
use pnvs_core::{
    CameraHeight, CornerOptions, DVec2, DVec3, FeatureMap, FeatureMapRef, Room, Sigma,
    SplatOptions, SplatOutput, SplatStats, draw_boundaries, draw_corners, splat,
    upsample_nearest_2x,
};

/// What to warp.
#[derive(Clone, Copy, Debug)]
pub struct WarpInput<'a> {
    /// The source panorama, `3 × H × W`, values in `[0, 1]`.
    pub image: &'a FeatureMap,
    /// Per-pixel distance from the camera, metres (`H·W`); `None` uses the layout depth.
    pub depth: Option<&'a [f32]>,
    /// Layout corner points on the image's grid, file order (ceiling, floor per corner).
    pub layout: &'a [DVec2],
    /// Camera height above the floor.
    pub camera_height: CameraHeight,
    /// Camera translation, metres, camera frame (X right, Y forward, Z up).
    pub translation: DVec3,
}

/// How to warp.
#[derive(Clone, Copy, Debug)]
pub struct WarpSettings {
    /// Splat the 2× nearest-upsampled source (four points per pixel, fewer holes).
    pub upsample: bool,
    /// Splat options (z-buffer, depth, ε).
    pub splat: SplatOptions,
    /// σ of the drawn layout curves, pixels.
    pub sigma: Sigma,
    /// Target pixels whose splat weight `Σw` is at most this are holes.
    pub hole_threshold: f32,
}

impl Default for WarpSettings {
    fn default() -> Self {
        Self {
            upsample: true,
            splat: SplatOptions::default(),
            sigma: Sigma::default(),
            hole_threshold: pnvs_core::splat::HOLE_WEIGHT,
        }
    }
}

/// The result of [`warp`].
#[derive(Clone, Debug)]
pub struct WarpOutput {
    /// The room built from the layout, in the source camera frame.
    pub room: Room,
    /// The target view, `3 × H × W`, holes black.
    pub image: FeatureMap,
    /// `true` where the target pixel is a hole (`H·W`).
    pub holes: Vec<bool>,
    /// The target view with the moved layout drawn over it.
    pub overlay: FeatureMap,
    /// What the splat did with the source pixels.
    pub stats: SplatStats,
}

impl WarpOutput {
    /// The fraction of target pixels that are holes.
    #[must_use]
    pub fn hole_fraction(&self) -> f64 {
        hole_fraction(&self.holes)
    }
}

/// The fraction of `holes` that are `true` (NaN for an empty mask).
#[must_use]
pub fn hole_fraction(holes: &[bool]) -> f64 {
    holes.iter().filter(|&&h| h).count() as f64 / holes.len() as f64
}

/// Warps the panorama into the view of the moved camera (module docs).
///
/// # Errors
/// When the layout does not make a valid room, the moved camera leaves the room, or the inputs
/// disagree in size.
pub fn warp(input: WarpInput<'_>, settings: &WarpSettings) -> Result<WarpOutput> {
    let image = input.image;
    let grid = image.grid()?;
    ensure!(image.channels() == 3, "the panorama must have 3 channels");
    let room = Room::from_corners(
        grid,
        input.layout,
        input.camera_height,
        CornerOptions::default(),
    )
    .context("the layout does not describe a room around the camera")?;
    let moved = pnvs_pipeline::pipeline::move_in(&room, input.translation)?;

    let layout_depth;
    let depth = match input.depth {
        Some(d) => d,
        None => {
            layout_depth = pnvs_pipeline::pipeline::prior_depth(Some(&room), image.height())?;
            layout_depth.as_slice()
        }
    };

    let Splatted {
        image: target,
        holes,
        stats,
    } = splat_view(image, depth, input.translation, settings)?;
    let overlay = overlay_layout(&moved, target.view(), settings.sigma)?;
    Ok(WarpOutput {
        room,
        image: target,
        holes,
        overlay,
        stats,
    })
}

/// A panorama splatted into a moved camera.
#[derive(Clone, Debug)]
pub struct Splatted {
    /// The target view, `C × H × W`, holes zero.
    pub image: FeatureMap,
    /// `true` where the target pixel is a hole (`H·W`).
    pub holes: Vec<bool>,
    /// What the splat did with the source pixels.
    pub stats: SplatStats,
}

/// Splats `image` with per-pixel distance `depth` (metres) into the camera moved by `translation`,
/// onto the same grid; upsampled 2× (nearest) first when the settings say so. Target pixels with
/// `Σw ≤ hole_threshold` are holes and set to zero.
///
/// # Errors
/// When the depth does not match the image or the splat refuses its input.
pub fn splat_view(
    image: &FeatureMap,
    depth: &[f32],
    translation: DVec3,
    settings: &WarpSettings,
) -> Result<Splatted> {
    let (c, h, w) = (image.channels(), image.height(), image.width());
    ensure!(
        depth.len() == h * w,
        "the depth map has {} pixels, the image {}",
        depth.len(),
        h * w
    );
    let (mut target, mut weights, mut zbuf) = (
        FeatureMap::zeros(c, h, w)?,
        vec![0.0; h * w],
        vec![0.0; h * w],
    );
    let output = SplatOutput {
        features: target.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let stats = if settings.upsample {
        let mut image2 = FeatureMap::zeros(c, 2 * h, 2 * w)?;
        upsample_nearest_2x(image.view(), image2.view_mut())?;
        let mut depth2 = FeatureMap::zeros(1, 2 * h, 2 * w)?;
        upsample_nearest_2x(
            FeatureMapRef::from_slice(depth, 1, h, w)?,
            depth2.view_mut(),
        )?;
        splat(
            image2.view(),
            depth2.as_slice(),
            translation,
            output,
            settings.splat,
        )?
    } else {
        splat(image.view(), depth, translation, output, settings.splat)?
    };
    let holes: Vec<bool> = weights
        .iter()
        .map(|&s| s <= settings.hole_threshold)
        .collect();
    let plane = h * w;
    for (k, _) in holes.iter().enumerate().filter(|(_, hole)| **hole) {
        for ch in 0..c {
            target.as_mut_slice()[ch * plane + k] = 0.0;
        }
    }
    Ok(Splatted {
        image: target,
        holes,
        stats,
    })
}

/// The image with the room's layout, seen from its camera, drawn over it: wall–wall red,
/// ceiling–wall green, floor–wall blue (the paper's colours), corners yellow.
///
/// # Errors
/// When the image is not a 3-channel 2:1 map.
pub fn overlay_layout(room: &Room, image: FeatureMapRef<'_>, sigma: Sigma) -> Result<FeatureMap> {
    let colours = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.4, 1.0],
        [1.0, 1.0, 0.0],
    ];
    overlay_layout_in(room, image, sigma, colours)
}

/// [`overlay_layout`] in the given colours (RGB in `[0, 1]`): wall–wall, ceiling–wall,
/// floor–wall, corners.
///
/// # Errors
/// When the image is not a 3-channel 2:1 map.
pub fn overlay_layout_in(
    room: &Room,
    image: FeatureMapRef<'_>,
    sigma: Sigma,
    colours: [[f32; 3]; 4],
) -> Result<FeatureMap> {
    ensure!(image.channels() == 3, "the image must have 3 channels");
    let (h, w) = (image.height(), image.width());
    let mut boundary = FeatureMap::zeros(3, h, w)?;
    let mut corners = FeatureMap::zeros(1, h, w)?;
    draw_boundaries(room, boundary.view_mut(), sigma)?;
    draw_corners(room, corners.view_mut(), sigma)?;
    let mut out = FeatureMap::from_vec(image.as_slice().to_vec(), 3, h, w)?;
    let plane = h * w;
    let b = boundary.as_slice();
    let data = out.as_mut_slice();
    for k in 0..plane {
        let alphas = [b[k], b[plane + k], b[2 * plane + k], corners.as_slice()[k]];
        for (alpha, colour) in alphas.iter().zip(&colours) {
            let a = 0.9 * alpha;
            for c in 0..3 {
                data[c * plane + k] = data[c * plane + k] * (1.0 - a) + colour[c] * a;
            }
        }
    }
    Ok(out)
}

/// The files [`save`] wrote.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WarpFiles {
    /// The view, holes black.
    pub image: std::path::PathBuf,
    /// The hole mask (white = hole): `image`'s stem + `_mask.png`.
    pub mask: std::path::PathBuf,
    /// The view with the moved layout drawn over it: `image`'s stem + `_layout.png`.
    pub overlay: std::path::PathBuf,
}

/// Writes a warp's view to `out`, its hole mask and its layout overlay beside it (PNG),
/// creating `out`'s folder.
///
/// # Errors
/// When a folder or a file cannot be written.
pub fn save(result: &WarpOutput, out: &std::path::Path) -> Result<WarpFiles> {
    use crate::{files, image_io};
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let files = WarpFiles {
        image: out.to_path_buf(),
        mask: files::sibling(out, "mask"),
        overlay: files::sibling(out, "layout"),
    };
    let (w, h) = (result.image.width(), result.image.height());
    let mask = image::GrayImage::from_vec(
        u32::try_from(w)?,
        u32::try_from(h)?,
        result
            .holes
            .iter()
            .map(|&hole| if hole { 255 } else { 0 })
            .collect(),
    )
    .context("the hole mask has one value per pixel")?;
    image_io::save(
        &image_io::to_rgb8(result.image.view())?.into(),
        &files.image,
    )?;
    image_io::save(&mask.into(), &files.mask)?;
    image_io::save(
        &image_io::to_rgb8(result.overlay.view())?.into(),
        &files.overlay,
    )?;
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn save_writes_the_view_its_hole_mask_and_the_overlay_into_a_new_folder() {
        // A 4 m square room seen from its centre, moved 1 m forward.
        let image = FeatureMap::from_vec(
            (0..3 * 64 * 128).map(|k| (k % 7) as f32 / 7.0).collect(),
            3,
            64,
            128,
        )
        .unwrap();
        let layout: Vec<DVec2> = [16.0, 48.0, 80.0, 112.0]
            .iter()
            .flat_map(|&u| [DVec2::new(u, 16.0), DVec2::new(u, 48.0)])
            .collect();
        let input = WarpInput {
            image: &image,
            depth: None,
            layout: &layout,
            camera_height: CameraHeight::new(1.5).unwrap(),
            translation: DVec3::new(0.0, 1.0, 0.0),
        };
        let result = warp(input, &WarpSettings::default()).unwrap();
        let dir = std::env::temp_dir().join(format!("pnvs-warp-save-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let files = save(&result, &dir.join("new/view.png")).unwrap();
        assert_eq!(files.mask, dir.join("new/view_mask.png"));
        assert_eq!(files.overlay, dir.join("new/view_layout.png"));
        let mask = image::open(&files.mask).unwrap().into_luma8();
        assert_eq!(mask.dimensions(), (128, 64));
        for (pixel, &hole) in mask.pixels().zip(&result.holes) {
            assert_eq!(pixel.0[0], if hole { 255 } else { 0 });
        }
        assert!(result.holes.iter().any(|&h| h) && result.holes.iter().any(|&h| !h));
        for path in [&files.image, &files.overlay] {
            assert_eq!(
                image::open(path).unwrap().into_rgb8().dimensions(),
                (128, 64)
            );
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
