//! What goes wrong in the pipeline: [`PipelineError`], and the room [`Extent`] its messages
//! quote.

use std::fmt;

use pnvs_core::{DVec3, Metre, Metres, Room};
use pnvs_formats::FormatError;
use pnvs_formats::model::ModelFault;

/// What went wrong in the pipeline.
#[derive(Clone, Debug)]
pub enum PipelineError {
    /// A network file could not be loaded or run.
    Model {
        /// Which network.
        name: &'static str,
        /// tract's message.
        message: String,
    },
    /// The model description (`model.json`) is malformed or disagrees with the network files.
    Info(ModelFault),
    /// An input has the wrong size or contents.
    Input(String),
    /// A geometric failure of the core (an invalid room, bad buffers).
    Geometry(pnvs_core::Error),
    /// No room fits the layout the networks estimated.
    NoRoom(pnvs_core::Error),
    /// The moved camera is not strictly inside the room the pipeline uses.
    LeavesRoom {
        /// The translation asked for, metres, source camera frame.
        translation: DVec3,
        /// The room's extent around the source camera.
        extent: Extent,
    },
}

/// The axis-aligned extent of a room in the source camera frame, metres.
///
/// # Examples
/// ```
/// # use pnvs_core::{DVec2, Room};
/// let square = [DVec2::new(-2.0, -1.0), DVec2::new(2.0, -1.0), DVec2::new(2.0, 3.0), DVec2::new(-2.0, 3.0)];
/// let extent = pnvs_pipeline::Extent::of(&Room::new(&square, -1.5, 1.0).unwrap());
/// assert_eq!(extent.to_string(), "x from -2 to 2 m, y from -1 to 3 m, z from -1.5 to 1 m");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Extent {
    /// Smallest x, y (the floor plan) and z (the floor).
    pub min: DVec3,
    /// Largest x, y and z (the ceiling).
    pub max: DVec3,
}

impl Extent {
    /// The extent of `room`.
    #[must_use]
    pub fn of(room: &Room) -> Self {
        let (lo, hi) = room.plan().bounds();
        Self {
            min: lo.extend(room.floor_z()),
            max: hi.extend(room.ceiling_z()),
        }
    }
}

impl fmt::Display for Extent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (lo, hi) = (self.min.to_array(), self.max.to_array());
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            if k > 0 {
                write!(f, ", ")?;
            }
            write!(f, "{axis} from {} to {} m", Metre(lo[k]), Metre(hi[k]))?;
        }
        Ok(())
    }
}

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Model { name, message } => write!(f, "{name}.onnx: {message}"),
            Self::Info(fault) => write!(f, "model.json: {fault}"),
            Self::Input(m) => write!(f, "{m}"),
            Self::Geometry(e) => write!(f, "{e}"),
            Self::NoRoom(e) => write!(
                f,
                "no room fits the layout the networks estimated ({e}); give the layout instead"
            ),
            Self::LeavesRoom {
                translation,
                extent,
            } => write!(
                f,
                "a move by {} leaves the room: from the source camera it spans {extent}",
                Metres(*translation)
            ),
        }
    }
}

impl std::error::Error for PipelineError {}

/// A `model.json` that could not be read: its fault, or the limit it broke.
pub(crate) fn model_error(e: FormatError) -> PipelineError {
    match e {
        FormatError::Model(fault) => PipelineError::Info(fault),
        e => PipelineError::Input(format!("model.json: {e}")),
    }
}

impl From<pnvs_core::Error> for PipelineError {
    fn from(e: pnvs_core::Error) -> Self {
        Self::Geometry(e)
    }
}
