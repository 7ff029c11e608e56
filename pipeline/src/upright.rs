//! Making a panorama upright before its scene is opened, the one rule the command line and the
//! page share: a tilt given by the person, else the camera's pose from the file's GPano XMP,
//! else the tilt found from the room's straight edges ([`pnvs_core::upright::estimate`]); a
//! level tilt (within [`LEVEL`](pnvs_core::upright::LEVEL)) is left alone, so an untilted
//! panorama is not resampled.

use pnvs_core::FeatureMap;
use pnvs_core::upright::{self, Rotation, Tilt, UprightOptions};
use pnvs_formats::metadata::GPano;

use crate::PipelineError;

/// How a panorama's tilt is decided.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Mode {
    /// The file's GPano pose where it has one, else the estimate.
    Auto,
    /// Taken as upright.
    Off,
    /// This tilt.
    Given(Tilt),
}

/// Where the tilt came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Source {
    /// The person gave it.
    Given,
    /// The file's GPano `PosePitchDegrees` / `PoseRollDegrees`.
    Pose,
    /// Found from the straight edges.
    Estimated,
    /// Nothing was asked ([`Mode::Off`]).
    Off,
    /// The estimate found too few straight edges (the error says how few): taken as upright.
    NoLines(pnvs_core::Error),
}

/// A panorama made upright.
#[derive(Clone, Debug)]
pub struct Straightened {
    /// The upright panorama (the input itself when nothing was applied).
    pub image: FeatureMap,
    /// The rotation applied: the identity when nothing was; its inverse turns an output back
    /// into the input's orientation.
    pub rotation: Rotation,
    /// The tilt decided on ([`Tilt::LEVEL`] for [`Source::Off`] and [`Source::NoLines`]).
    pub tilt: Tilt,
    /// Where it came from.
    pub source: Source,
}

impl Straightened {
    /// What was done, in words: "straightened: pitch 7.90°, roll −2.10° (estimated from its
    /// straight edges)", "level (…): left as it is", "taken as upright".
    #[must_use]
    pub fn note(&self) -> String {
        let from = match self.source {
            Source::Given => "as given",
            Source::Pose => "the file's GPano pose",
            Source::Estimated => "estimated from its straight edges",
            Source::Off => return "taken as upright".to_owned(),
            Source::NoLines(e) => return format!("taken as upright ({e})"),
        };
        // Shown to a hundredth: what rounds to zero is zero, not "−0.00".
        let shown = |x: f64| if x.abs() < 0.005 { 0.0 } else { x };
        let angles = format!(
            "pitch {:.2}°, roll {:.2}°",
            shown(self.tilt.pitch_degrees()),
            shown(self.tilt.roll_degrees())
        );
        if self.rotation.is_identity() {
            format!("level ({angles}, {from}): left as it is")
        } else {
            format!("straightened: {angles} ({from})")
        }
    }
}

/// Straightens `image` (`C × H × W`) as `mode` says, `gpano` being what its file's XMP said.
///
/// # Errors
/// [`PipelineError::Geometry`] for an image that is not a panorama or a pose out of range.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// use pnvs_core::upright::Tilt;
/// use pnvs_pipeline::upright::{Mode, Source, straighten};
/// let blank = FeatureMap::zeros(3, 32, 64).unwrap();
/// // Nothing to find the vertical by: taken as it is, and it says why.
/// let s = straighten(blank.clone(), None, Mode::Auto).unwrap();
/// assert!(matches!(s.source, Source::NoLines(_)) && s.rotation.is_identity());
/// let s = straighten(blank, None, Mode::Given(Tilt::from_degrees(5.0, 0.0).unwrap())).unwrap();
/// assert!(s.note().starts_with("straightened: pitch 5.00°"));
/// ```
pub fn straighten(
    image: FeatureMap,
    gpano: Option<&GPano>,
    mode: Mode,
) -> Result<Straightened, PipelineError> {
    let pose = gpano.filter(|g| g.pitch.is_some() || g.roll.is_some());
    let (tilt, source) = match mode {
        Mode::Off => (Tilt::LEVEL, Source::Off),
        Mode::Given(tilt) => (tilt, Source::Given),
        Mode::Auto => match pose {
            Some(g) => (
                Tilt::from_degrees(g.pitch.unwrap_or(0.0), g.roll.unwrap_or(0.0))
                    .map_err(PipelineError::Geometry)?,
                Source::Pose,
            ),
            None => match upright::estimate(image.view(), &UprightOptions::default()) {
                Ok(e) => (e.tilt, Source::Estimated),
                Err(e @ pnvs_core::Error::TooFewLines { .. }) => (Tilt::LEVEL, Source::NoLines(e)),
                Err(e) => return Err(PipelineError::Geometry(e)),
            },
        },
    };
    if tilt.is_level() {
        return Ok(Straightened {
            image,
            rotation: Rotation::IDENTITY,
            tilt,
            source,
        });
    }
    let rotation = tilt.leveling();
    Ok(Straightened {
        image: rotated(&image, &rotation)?,
        rotation,
        tilt,
        source,
    })
}

/// `image` seen by a camera turned by `rotation` ([`upright::rotate`], on the rayon pool in a
/// build with the `rayon` feature), at the same size.
///
/// # Errors
/// [`PipelineError::Geometry`] when the image is not a panorama.
pub fn rotated(image: &FeatureMap, rotation: &Rotation) -> Result<FeatureMap, PipelineError> {
    let mut out = FeatureMap::zeros(image.channels(), image.height(), image.width())
        .map_err(PipelineError::Geometry)?;
    #[cfg(feature = "rayon")]
    pnvs_core::parallel::rotate(image.view(), out.view_mut(), rotation)
        .map_err(PipelineError::Geometry)?;
    #[cfg(not(feature = "rayon"))]
    upright::rotate(image.view(), out.view_mut(), rotation).map_err(PipelineError::Geometry)?;
    Ok(out)
}

/// A per-pixel mask of a `width × height` panorama turned by `rotation` ([`rotated`]): a pixel
/// is set where at least half of what it samples was.
///
/// # Errors
/// [`PipelineError::Geometry`] when the mask is not the panorama's size.
pub fn turned_mask(
    mask: &[bool],
    width: usize,
    height: usize,
    rotation: &Rotation,
) -> Result<Vec<bool>, PipelineError> {
    let map = crate::placement::mask_map(mask, 1, height, width)?;
    Ok(rotated(&map, rotation)?
        .as_slice()
        .iter()
        .map(|&v| v >= 0.5)
        .collect())
}
