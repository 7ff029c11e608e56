//! Straightening panoramas (`pnvs upright`) and measuring how well the estimate of up does on
//! panoramas tilted by known rotations (`pnvs eval-upright`).

use anyhow::Result;
use pnvs_core::upright::{self, Rotation, Tilt, UprightEstimate, UprightOptions};
use pnvs_core::{DVec3, FeatureMap};
pub use pnvs_pipeline::upright::Mode;
use pnvs_synth::Rng;

/// A panorama made upright: the estimate, and the image (the input itself when it is level).
pub struct Straightened {
    /// What the lines said.
    pub estimate: UprightEstimate,
    /// The rotation applied to the input (the identity when it is level).
    pub rotation: Rotation,
    /// The upright panorama.
    pub image: FeatureMap,
}

/// Estimates the tilt of `image` and straightens it; a level one (within
/// [`upright::LEVEL`]) comes back as it is.
///
/// # Errors
/// When no vertical can be found ([`pnvs_core::Error::TooFewLines`]).
pub fn straighten(image: FeatureMap) -> Result<Straightened> {
    let estimate = upright::estimate(image.view(), &UprightOptions::default())?;
    let (rotation, image) = level(image, estimate.tilt)?;
    Ok(Straightened {
        estimate,
        rotation,
        image,
    })
}

/// `image` turned so that `tilt`'s up becomes Z, and the rotation used; untouched when the
/// tilt is level ([`pnvs_pipeline::upright::straighten`] with the tilt given).
///
/// # Errors
/// When the image is not a panorama.
pub fn level(image: FeatureMap, tilt: Tilt) -> Result<(Rotation, FeatureMap)> {
    let s = pnvs_pipeline::upright::straighten(image, None, Mode::Given(tilt))?;
    Ok((s.rotation, s.image))
}

/// `image` seen by a camera turned by `rotation` ([`pnvs_pipeline::upright::rotated`], on the
/// rayon pool), at the same size.
///
/// # Errors
/// When the image is not a panorama.
pub fn rotated(image: &FeatureMap, rotation: &Rotation) -> Result<FeatureMap> {
    Ok(pnvs_pipeline::upright::rotated(image, rotation)?)
}

/// One tilted test case: the camera's tilt and heading.
#[derive(Clone, Copy, Debug)]
pub struct Case {
    /// Pitch and roll.
    pub tilt: Tilt,
    /// Heading, radians: a turn about the world's vertical before tilting.
    pub heading: f64,
}

impl Case {
    /// The rotation from the upright panorama's frame to this camera's: heading, then tilt.
    #[must_use]
    pub fn rotation(&self) -> Rotation {
        let turn = Rotation::about_axis(DVec3::Z, self.heading).unwrap_or(Rotation::IDENTITY);
        turn.then(&self.tilt.leveling().inverse())
    }
}

/// `count` cases from `seed`: pitch and roll each uniform in `±max_degrees`, heading uniform.
#[must_use]
pub fn cases(seed: u64, count: usize, max_degrees: f64) -> Vec<Case> {
    let mut rng = Rng::stream(seed, 0x75_70);
    (0..count)
        .map(|_| {
            let pitch = rng.range(-max_degrees, max_degrees);
            let roll = rng.range(-max_degrees, max_degrees);
            let heading = rng.range(-180.0, 180.0).to_radians();
            Case {
                tilt: Tilt::from_degrees(pitch, roll).unwrap_or(Tilt::LEVEL),
                heading,
            }
        })
        .collect()
}

/// The estimate's error on one case: the angle between the up it finds in the tilted
/// panorama and the true one, degrees; `None` when it finds none.
///
/// # Errors
/// When the image is not a panorama.
pub fn case_error(upright_image: &FeatureMap, case: &Case) -> Result<Option<f64>> {
    let rotation = case.rotation();
    let tilted = rotated(upright_image, &rotation)?;
    let truth = rotation.apply(DVec3::Z);
    Ok(upright::estimate(tilted.view(), &UprightOptions::default())
        .ok()
        .map(|e| angle_degrees(e.tilt.up(), truth)))
}

/// The angle between two directions, degrees.
#[must_use]
pub fn angle_degrees(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b)).to_degrees()
}

/// Median, 90th percentile and maximum of `errors` (`NaN`s, for failed estimates, count as
/// infinite).
#[must_use]
pub fn summary(errors: &[f64]) -> [f64; 3] {
    let mut sorted: Vec<f64> = errors
        .iter()
        .map(|e| if e.is_nan() { f64::INFINITY } else { *e })
        .collect();
    sorted.sort_by(f64::total_cmp);
    if sorted.is_empty() {
        return [f64::NAN; 3];
    }
    let at = |q: f64| sorted[((sorted.len() - 1) as f64 * q).round() as usize];
    [at(0.5), at(0.9), sorted[sorted.len() - 1]]
}

/// A panorama made ready for the scene: upright, the rotation that made it so (apply its
/// inverse to turn outputs back into the input's orientation), and what was done, in words.
pub struct Prepared {
    /// The upright panorama.
    pub image: FeatureMap,
    /// Which of its pixels the camera saw, for a panorama placed in the sphere
    /// ([`crate::image_io::read_placed`]), turned with it.
    pub known: Option<Vec<bool>>,
    /// The rotation applied (the identity when nothing was).
    pub rotation: Rotation,
    /// What was done ([`pnvs_pipeline::upright::Straightened::note`]).
    pub note: String,
    /// An HDR panorama's radiance, turned with it.
    pub hdr: Option<crate::image_io::Hdr>,
}

/// Straightens a panorama as `mode` says ([`pnvs_pipeline::upright::straighten`], the rule the
/// page follows too), by what its file said and, for an HDR one, what its display copy shows.
///
/// # Errors
/// When the image is not a panorama, or the file's pose is out of range.
pub fn prepare(panorama: crate::image_io::Panorama, mode: Mode) -> Result<Prepared> {
    let crate::image_io::Panorama {
        image,
        metadata,
        known,
        hdr,
    } = panorama;
    let s = pnvs_pipeline::upright::straighten(image, metadata.gpano.as_ref(), mode)?;
    let note = s.note();
    let known = match known {
        Some(mask) if !s.rotation.is_identity() => Some(turned_mask(
            &mask,
            s.image.width(),
            s.image.height(),
            &s.rotation,
        )?),
        other => other,
    };
    let hdr = match hdr {
        Some(mut hdr) if !s.rotation.is_identity() => {
            hdr.linear = rotated(&hdr.linear, &s.rotation)?;
            Some(hdr)
        }
        other => other,
    };
    Ok(Prepared {
        image: s.image,
        known,
        rotation: s.rotation,
        note,
        hdr,
    })
}

pub use pnvs_pipeline::upright::turned_mask;
