//! `model.json`: what the exported networks expect, written by the training package's export
//! next to the ONNX files.

use core::fmt;

use pnvs_core::{Equirect, LimitExceeded, Limits};

use crate::FormatError;

/// What the exported networks expect (`model.json`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelInfo {
    /// Network input height (the width is twice it).
    pub height: usize,
    /// Feature channels `C` of `F_s`.
    pub channels: usize,
    /// Whether `upsample.onnx` exists (the model splats the 2× upsampled features).
    pub upsample: bool,
    /// Whether `upsample.onnx` takes the features already upsampled (nearest 2×, done by the
    /// core: exact, and several times faster than the ONNX `Resize`), as the current export
    /// writes it (`"core_upsampling": true`); older files upsample inside the network.
    pub core_upsampling: bool,
    /// Whether the encoder also outputs a free-floor mask and `depth.onnx` also takes the
    /// free-floor depth (`pnvs_core::free_floor`; `"free_floor": true`); absent in older files.
    pub free_floor: bool,
    /// Whether `depth.onnx` also takes the room's trust, a map that is 1 where the room is given
    /// (a layout file, a person's correction: G_D follows it) and 0 where it is the estimate
    /// (G_D corrects it) (`"room_trust": true`); absent in older files.
    pub room_trust: bool,
}

/// What is wrong with a `model.json`, or with the files beside it.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum ModelFault {
    /// The file is not UTF-8 text (bad input).
    NotText,
    /// The file is not JSON (bad input): the parser's message.
    Json(String),
    /// A size field is missing or not a whole number (bad input).
    NotWhole(&'static str),
    /// A flag is missing or not `true` / `false` (bad input).
    NotBool(&'static str),
    /// The height is over [`Limits::network_height`] (limit).
    Height(LimitExceeded),
    /// The size is not `W = 2H`, `H ≥ 1` (bad input).
    Size {
        /// Width in the file.
        width: usize,
        /// Height in the file.
        height: usize,
    },
    /// The feature channels are outside 5..=256 (unsupported).
    Channels(usize),
    /// `upsample.onnx` was given or not against what the file says (the caller's fault).
    UpsampleFile {
        /// What `model.json` says.
        expected: bool,
    },
}

impl fmt::Display for ModelFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::NotText => write!(f, "not UTF-8"),
            Self::Json(e) => write!(f, "{e}"),
            Self::NotWhole(key) => write!(f, "{key:?} must be a whole number"),
            Self::NotBool(key) => write!(f, "{key:?} must be true or false"),
            Self::Height(e) => write!(f, "{e}"),
            Self::Size { width, height } => {
                write!(f, "size {width}×{height}: need W = 2H, H ≥ 1")
            }
            Self::Channels(c) => write!(f, "{c} feature channels: need 5 to 256"),
            Self::UpsampleFile { expected } => write!(
                f,
                "model.json says upsample = {expected}, but upsample.onnx was {}given",
                if *expected { "not " } else { "" }
            ),
        }
    }
}

impl std::error::Error for ModelFault {}

impl ModelInfo {
    /// Reads the fields the pipeline needs from the bytes of `model.json`.
    ///
    /// # Errors
    /// [`FormatError::Model`] for text that is not UTF-8 or JSON, missing fields or sizes out of
    /// range (the height at most [`Limits::network_height`], which keeps every buffer well inside
    /// wasm32's memory); [`FormatError::Limit`] for a file over [`Limits::text_bytes`].
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::Limits;
    /// use pnvs_formats::model::ModelInfo;
    /// let parse = |s: &str| ModelInfo::parse(s.as_bytes(), &Limits::DEFAULT);
    /// let info = parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true}"#).unwrap();
    /// assert_eq!((info.height, info.channels, info.upsample, info.core_upsampling), (128, 16, true, false));
    /// let info = parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true, "core_upsampling": true}"#).unwrap();
    /// assert!(info.core_upsampling && !info.free_floor);
    /// let info = parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true, "free_floor": true}"#).unwrap();
    /// assert!(info.free_floor && !info.room_trust);
    /// let info = parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true, "room_trust": true}"#).unwrap();
    /// assert!(info.room_trust);
    /// assert!(parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true, "room_trust": 1}"#).is_err());
    /// assert!(parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true, "free_floor": "yes"}"#).is_err());
    /// assert!(parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true, "core_upsampling": 1}"#).is_err());
    /// assert!(parse(r#"{"height": 128, "width": 200, "channels": 16, "upsample": true}"#).is_err());
    /// ```
    pub fn parse(bytes: &[u8], limits: &Limits) -> Result<Self, FormatError> {
        limits.check_text(bytes.len() as u64)?;
        let fault = FormatError::Model;
        let text = core::str::from_utf8(bytes).map_err(|_| fault(ModelFault::NotText))?;
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| fault(ModelFault::Json(e.to_string())))?;
        let size = |key: &'static str| {
            v.get(key)
                .and_then(serde_json::Value::as_u64)
                .and_then(|x| usize::try_from(x).ok())
                .ok_or(fault(ModelFault::NotWhole(key)))
        };
        let (height, width, channels) = (size("height")?, size("width")?, size("channels")?);
        limits
            .check_network_height(height as u64)
            .map_err(|e| fault(ModelFault::Height(e)))?;
        if height == 0 || width != 2 * height {
            return Err(fault(ModelFault::Size { width, height }));
        }
        if !(5..=256).contains(&channels) {
            return Err(fault(ModelFault::Channels(channels)));
        }
        let flag = |key: &'static str| {
            v.get(key)
                .map(|x| x.as_bool().ok_or(ModelFault::NotBool(key)))
        };
        let upsample = flag("upsample")
            .unwrap_or(Err(ModelFault::NotBool("upsample")))
            .map_err(fault)?;
        let core_upsampling = flag("core_upsampling")
            .unwrap_or(Ok(false))
            .map_err(fault)?;
        let free_floor = flag("free_floor").unwrap_or(Ok(false)).map_err(fault)?;
        let room_trust = flag("room_trust").unwrap_or(Ok(false)).map_err(fault)?;
        Ok(Self {
            height,
            channels,
            upsample,
            core_upsampling: upsample && core_upsampling,
            free_floor,
            room_trust,
        })
    }

    /// The network grid.
    ///
    /// # Errors
    /// [`pnvs_core::Error`] for a height that makes no grid (zero, or too large), which
    /// [`ModelInfo::parse`] never returns but a hand-built value may hold.
    ///
    /// # Examples
    /// ```
    /// # use pnvs_core::Limits;
    /// # use pnvs_formats::model::ModelInfo;
    /// let info = ModelInfo::parse(br#"{"height": 4, "width": 8, "channels": 8, "upsample": false}"#, &Limits::DEFAULT).unwrap();
    /// let grid = info.grid().unwrap();
    /// assert_eq!((grid.width(), grid.height()), (8, 4));
    /// ```
    pub fn grid(&self) -> Result<Equirect, pnvs_core::Error> {
        let h = u32::try_from(self.height).unwrap_or(u32::MAX);
        Equirect::new(h.saturating_mul(2), h)
    }
}
