//! Panoramas that cover only part of the sphere (a phone's 360° × 120°, its place given by its
//! GPano XMP): placed in the whole sphere, with the pixels outside unknown rather than black.
//!
//! The networks see the unknown pixels filled by push–pull from the nearest known ones (they
//! need a whole panorama); the layout fit ignores them (the boundary and corner maps are
//! cleared there before the room is fitted, so no wall is placed by what was made up); and
//! [`unseen`] marks, in any moved view, the pixels that show nothing the camera saw.

use pnvs_core::{CameraHeight, DVec3, FeatureMap, Limits, downsample_area};
use pnvs_formats::metadata::CroppedArea;

use crate::scene::{FullSource, SceneLayout};
use crate::{Models, PipelineError, Scene};

/// A per-pixel mask (row-major, `height × width`) as a `channels × height × width` map of ones
/// where it is set and zeros elsewhere: what the resampling and the splat take.
///
/// # Errors
/// [`PipelineError::Geometry`] when the mask is not `height × width`.
pub fn mask_map(
    mask: &[bool],
    channels: usize,
    height: usize,
    width: usize,
) -> Result<FeatureMap, PipelineError> {
    let values = (0..channels)
        .flat_map(|_| mask.iter().map(|&k| if k { 1.0 } else { 0.0 }))
        .collect();
    FeatureMap::from_vec(values, channels, height, width).map_err(PipelineError::Geometry)
}

/// A per-pixel mask of a `width × height` panorama brought to `rows × 2·rows` by the area
/// average every size change uses: a pixel is set where at least half of what it covers was.
///
/// # Errors
/// [`PipelineError::Geometry`] when the mask is not `height × width` or the size is not a
/// panorama's.
pub fn fit_mask(
    mask: &[bool],
    width: usize,
    height: usize,
    rows: usize,
) -> Result<Vec<bool>, PipelineError> {
    let map = mask_map(mask, 1, height, width)?;
    Ok(pnvs_core::resample::fit(&map, rows)?
        .as_slice()
        .iter()
        .map(|&v| v >= 0.5)
        .collect())
}

/// A partial panorama in its sphere.
#[derive(Clone, Debug)]
pub struct Placed {
    /// The whole panorama, `3 × H × W` (the full sphere's size), unknown pixels filled.
    pub image: FeatureMap,
    /// Per pixel of it, row-major: whether the camera saw it.
    pub known: Vec<bool>,
}

/// Places `image` (`C × h × w`, the cropped area's size) at `area` in its full sphere and fills
/// the rest by push–pull.
///
/// # Errors
/// [`PipelineError::Input`] when the image is not the area's size or the full sphere is over
/// [`Limits::DEFAULT`]; [`PipelineError::Geometry`] when it is not 2:1.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// use pnvs_formats::metadata::CroppedArea;
/// use pnvs_pipeline::placement::place;
/// let band = FeatureMap::from_vec(vec![0.5; 3 * 4 * 16], 3, 4, 16).unwrap();
/// let area = CroppedArea { full_width: 16, full_height: 8, left: 0, top: 2, width: 16, height: 4 };
/// let placed = place(&band, &area).unwrap();
/// assert_eq!((placed.image.width(), placed.image.height()), (16, 8));
/// assert_eq!(placed.known.iter().filter(|k| **k).count(), 4 * 16);
/// // Filled from what is known: here the one grey everywhere.
/// assert!(placed.image.as_slice().iter().all(|x| (x - 0.5).abs() < 1e-6));
/// ```
pub fn place(image: &FeatureMap, area: &CroppedArea) -> Result<Placed, PipelineError> {
    let (h, w) = (image.height(), image.width());
    if (w, h) != (area.width as usize, area.height as usize) {
        return Err(PipelineError::Input(format!(
            "the image is {w}×{h}, its cropped area {}×{}",
            area.width, area.height
        )));
    }
    Limits::DEFAULT
        .check_image(area.full_width, area.full_height)
        .map_err(|e| PipelineError::Input(format!("the full sphere: {e}")))?;
    let (fw, fh) = (area.full_width as usize, area.full_height as usize);
    let channels = image.channels();
    let mut full = FeatureMap::zeros(channels, fh, fw).map_err(PipelineError::Geometry)?;
    full.view().grid().map_err(PipelineError::Geometry)?;
    let mut known = vec![false; fw * fh];
    let (left, top) = (area.left as usize, area.top as usize);
    let src = image.as_slice();
    let out = full.as_mut_slice();
    for j in 0..h {
        for i in 0..w {
            // The area lies inside the sphere (checked by `GPano::cropped_area`); columns wrap
            // for one that a writer placed across the seam.
            let k = (top + j) * fw + (left + i) % fw;
            known[k] = true;
            for c in 0..channels {
                out[c * fw * fh + k] = src[c * w * h + j * w + i];
            }
        }
    }
    let holes: Vec<bool> = known.iter().map(|k| !k).collect();
    pnvs_core::fill::push_pull(&mut full, &holes).map_err(PipelineError::Geometry)?;
    Ok(Placed { image: full, known })
}

/// The scene of a placed panorama (`image` and its `known` pixels, as [`place`] gives them) with
/// its room estimated from what is known: the encoder sees the filled panorama, then its
/// boundary and corner maps are cleared where more than half a network pixel is unknown (the
/// known share by the area average every size change uses), and the room is fitted to the rest.
///
/// # Errors
/// As [`Scene::new`]; [`PipelineError::Geometry`] for a mask that is not the image's size.
pub fn scene(
    models: &Models,
    image: &FeatureMap,
    known: &[bool],
    height: CameraHeight,
) -> Result<Scene, PipelineError> {
    let mut encoded = models.encode(&models.fit_image(image)?)?;
    let (h, w) = (encoded.boundary.height(), encoded.boundary.width());
    let share = mask_map(known, 1, image.height(), image.width())?;
    let mut seen = FeatureMap::zeros(1, h, w).map_err(PipelineError::Geometry)?;
    downsample_area(share.view(), seen.view_mut()).map_err(PipelineError::Geometry)?;
    for map in [&mut encoded.boundary, &mut encoded.corner] {
        for channel in map.as_mut_slice().chunks_exact_mut(h * w) {
            for (x, &s) in channel.iter_mut().zip(seen.as_slice()) {
                if s < 0.5 {
                    *x = 0.0;
                }
            }
        }
    }
    Scene::from_encoded(models, image, encoded, None, SceneLayout::Estimated, height)
}

/// Which pixels of the view from `translation` show nothing the camera saw: those the splat of
/// the known pixels does not reach, and those it reaches mostly from unknown ones (`Σ` of the
/// known weight under one half), row-major at the scene's output size.
///
/// # Errors
/// As [`FullSource::geometry`].
pub fn unseen(
    scene: &Scene,
    known: &[bool],
    translation: DVec3,
) -> Result<Vec<bool>, PipelineError> {
    let source = scene.source();
    let (h, w) = (source.height(), source.width());
    if known.len() != h * w {
        return Err(PipelineError::Input(format!(
            "a known-pixel mask of {} for a {w}×{h} panorama",
            known.len()
        )));
    }
    let mask = mask_map(known, 3, h, w)?;
    let depth = scene.composite_depth(h)?;
    let splat = FullSource::new(&mask, &depth, crate::scene::composite_zbuffer(false))?;
    let (seen, holes) = splat.geometry(translation, crate::scene::composite_zbuffer(false))?;
    Ok(seen.as_slice()[..h * w]
        .iter()
        .zip(&holes)
        .map(|(&s, &hole)| hole || s < 0.5)
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_area_must_fit_the_image_and_the_sphere_the_limits() {
        let band = FeatureMap::zeros(3, 4, 16).unwrap();
        let area = CroppedArea {
            full_width: 16,
            full_height: 8,
            left: 0,
            top: 2,
            width: 16,
            height: 5,
        };
        assert!(matches!(place(&band, &area), Err(PipelineError::Input(_))));
        let huge = CroppedArea {
            full_width: 40_000,
            full_height: 20_000,
            left: 0,
            top: 0,
            width: 16,
            height: 4,
        };
        assert!(matches!(place(&band, &huge), Err(PipelineError::Input(_))));
    }
}
