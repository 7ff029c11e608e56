//! The learned view synthesis pipeline (crate docs).
//!
//! The networks run at the fixed size they were exported for ([`ModelInfo`]); callers bring the
//! panorama to that size ([`Models::fit_image`] area-averages an integer multiple down with the
//! core's [`downsample_area`]).

use std::fmt;
use std::sync::Arc;

use pnvs_core::{
    CameraHeight, DVec3, Equirect, FeatureMap, FeatureMapRef, FitOptions, FittedLayout, Limits,
    Room, Sigma, SplatOptions, SplatOutput, downsample_area, draw_boundaries, draw_corners,
    fit_layout, splat, upsample_nearest_2x,
};
use tract_onnx::prelude::*;

type Plan = Arc<TypedRunnableModel>;

/// What went wrong in the pipeline.
#[derive(Debug)]
pub enum PipelineError {
    /// A network file could not be loaded or run.
    Model {
        /// Which network.
        name: &'static str,
        /// tract's message.
        message: String,
    },
    /// The model description (`model.json`) is malformed.
    Info(String),
    /// An input has the wrong size or contents.
    Input(String),
    /// The translation leaves the room, or another geometric failure of the core.
    Geometry(pnvs_core::Error),
}

impl fmt::Display for PipelineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Model { name, message } => write!(f, "{name}.onnx: {message}"),
            Self::Info(m) => write!(f, "model.json: {m}"),
            Self::Input(m) => write!(f, "{m}"),
            Self::Geometry(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for PipelineError {}

impl From<pnvs_core::Error> for PipelineError {
    fn from(e: pnvs_core::Error) -> Self {
        Self::Geometry(e)
    }
}

/// What the exported networks expect (`model.json`, written by the export).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelInfo {
    /// Network input height (the width is twice it).
    pub height: usize,
    /// Feature channels `C` of `F_s`.
    pub channels: usize,
    /// Whether `upsample.onnx` exists (the model splats the 2× upsampled features).
    pub upsample: bool,
}

impl ModelInfo {
    /// Reads the fields the pipeline needs from `model.json`.
    ///
    /// # Errors
    /// [`PipelineError::Info`] for malformed JSON, missing fields or sizes out of range (the
    /// height at most [`Limits::network_height`], which keeps every buffer well inside wasm32's
    /// memory).
    ///
    /// # Examples
    /// ```
    /// let info = pnvs_wasm::ModelInfo::parse(r#"{"height": 128, "width": 256, "channels": 16, "upsample": true}"#).unwrap();
    /// assert_eq!((info.height, info.channels, info.upsample), (128, 16, true));
    /// assert!(pnvs_wasm::ModelInfo::parse(r#"{"height": 128, "width": 200, "channels": 16, "upsample": true}"#).is_err());
    /// ```
    pub fn parse(text: &str) -> Result<Self, PipelineError> {
        let v: serde_json::Value =
            serde_json::from_str(text).map_err(|e| PipelineError::Info(e.to_string()))?;
        let size = |key: &str| {
            v.get(key)
                .and_then(serde_json::Value::as_u64)
                .and_then(|x| usize::try_from(x).ok())
                .ok_or_else(|| PipelineError::Info(format!("{key:?} must be a whole number")))
        };
        let (height, width, channels) = (size("height")?, size("width")?, size("channels")?);
        Limits::DEFAULT
            .check_network_height(height as u64)
            .map_err(|e| PipelineError::Info(e.to_string()))?;
        if height == 0 || width != 2 * height {
            return Err(PipelineError::Info(format!(
                "size {width}×{height}: need W = 2H, H ≥ 1"
            )));
        }
        if !(5..=256).contains(&channels) {
            return Err(PipelineError::Info(format!(
                "{channels} feature channels: need 5 to 256"
            )));
        }
        let upsample = v
            .get("upsample")
            .and_then(serde_json::Value::as_bool)
            .ok_or_else(|| PipelineError::Info("\"upsample\" must be true or false".into()))?;
        Ok(Self {
            height,
            channels,
            upsample,
        })
    }

    /// The network grid.
    #[must_use]
    pub fn grid(&self) -> Equirect {
        Equirect::new(2 * self.height as u32, self.height as u32).expect("parse checked the size")
    }
}

/// Where the source depth comes from.
#[derive(Clone, Copy, Debug)]
pub enum DepthInput<'a> {
    /// G_D's estimate.
    Network,
    /// A given distance map on the network grid, metres (e.g. ground truth).
    Given(&'a [f32]),
}

/// Where the source layout comes from.
#[derive(Clone, Copy, Debug)]
pub enum LayoutInput<'a> {
    /// G_L's maps, post-processed with the camera height.
    Network(CameraHeight),
    /// A given room in the source camera frame (a layout file, the user, ground truth).
    Room(&'a Room),
}

/// The encoder's outputs on the network grid.
#[derive(Clone, Debug)]
pub struct Encoded {
    /// `F_s`, `C × H × W`.
    pub features: FeatureMap,
    /// `D_s`, metres, `1 × H × W`.
    pub depth: FeatureMap,
    /// `B_s`, `3 × H × W`.
    pub boundary: FeatureMap,
    /// `C_s`, `1 × H × W`.
    pub corner: FeatureMap,
}

/// The result of [`Models::synthesize`].
#[derive(Clone, Debug)]
pub struct Synthesis {
    /// The synthesized target panorama, `3 × H × W`, values in `[0, 1]`.
    pub image: FeatureMap,
    /// `Σw` of the splat per target pixel (`0` in holes).
    pub coverage: Vec<f32>,
    /// The splat's z-buffer: distance of the nearest splatted point per target pixel, metres
    /// (`0` in holes).
    pub depth: Vec<f32>,
    /// The source room used (fitted or given), source camera frame; `None` when no room fits
    /// the estimated maps or the move leaves the estimated room (the view is then synthesized
    /// without a layout: zero maps).
    pub room: Option<Room>,
    /// The post-processing result when the layout came from the network and a room fits.
    pub fitted: Option<FittedLayout>,
    /// Why the estimated layout was not used, when it was not.
    pub layout_error: Option<pnvs_core::Error>,
    /// The moved layout's boundary map `B_t`, `3 × H × W`.
    pub boundary: FeatureMap,
    /// The moved layout's corner map `C_t`, `1 × H × W`.
    pub corner: FeatureMap,
}

/// The three networks, loaded and optimized for their fixed input size.
pub struct Models {
    info: ModelInfo,
    encoder: Plan,
    upsample: Option<Plan>,
    synth: Plan,
}

impl fmt::Debug for Models {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Models")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

fn load(name: &'static str, bytes: &[u8], inputs: &[Vec<usize>]) -> Result<Plan, PipelineError> {
    let err = |e: TractError| PipelineError::Model {
        name,
        message: format!("{e:#}"),
    };
    let mut model = tract_onnx::onnx()
        .model_for_read(&mut &bytes[..])
        .map_err(err)?;
    let count = model.input_outlets().map_err(err)?.len();
    if count != inputs.len() {
        return Err(PipelineError::Model {
            name,
            message: format!("{count} inputs, expected {}", inputs.len()),
        });
    }
    for (i, shape) in inputs.iter().enumerate() {
        model = model
            .with_input_fact(i, f32::fact(shape).into())
            .map_err(err)?;
    }
    model
        .into_optimized()
        .map_err(err)?
        .into_runnable()
        .map_err(err)
}

fn run(
    name: &'static str,
    plan: &Plan,
    inputs: TVec<TValue>,
) -> Result<TVec<TValue>, PipelineError> {
    plan.run(inputs).map_err(|e| PipelineError::Model {
        name,
        message: format!("{e:#}"),
    })
}

fn tensor(map: FeatureMapRef<'_>) -> Result<TValue, PipelineError> {
    Tensor::from_shape(
        &[1, map.channels(), map.height(), map.width()],
        map.as_slice(),
    )
    .map(TValue::from)
    .map_err(|e| PipelineError::Input(format!("{e:#}")))
}

fn output(
    name: &'static str,
    value: &TValue,
    channels: usize,
    height: usize,
    width: usize,
) -> Result<FeatureMap, PipelineError> {
    let view = value
        .to_plain_array_view::<f32>()
        .map_err(|e| PipelineError::Model {
            name,
            message: format!("{e:#}"),
        })?;
    if view.shape() != [1, channels, height, width] {
        return Err(PipelineError::Model {
            name,
            message: format!(
                "output of shape {:?}, expected [1, {channels}, {height}, {width}]",
                view.shape()
            ),
        });
    }
    let data: Vec<f32> = view.iter().copied().collect();
    if let Some(x) = data.iter().find(|x| !x.is_finite()) {
        return Err(PipelineError::Model {
            name,
            message: format!("non-finite output {x}"),
        });
    }
    Ok(FeatureMap::from_vec(data, channels, height, width)?)
}

impl Models {
    /// Loads the networks from their ONNX bytes; `upsample` must be given exactly when
    /// `info.upsample`.
    ///
    /// # Errors
    /// [`PipelineError::Model`] when a file is not a network tract can run at this size,
    /// [`PipelineError::Info`] when `upsample` disagrees with `info`.
    pub fn from_bytes(
        info: ModelInfo,
        encoder: &[u8],
        upsample: Option<&[u8]>,
        synth: &[u8],
    ) -> Result<Self, PipelineError> {
        let (h, c) = (info.height, info.channels);
        let w = 2 * h;
        if upsample.is_some() != info.upsample {
            return Err(PipelineError::Info(format!(
                "model.json says upsample = {}, but upsample.onnx was {}given",
                info.upsample,
                if upsample.is_some() { "" } else { "not " }
            )));
        }
        Ok(Self {
            info,
            encoder: load("encoder", encoder, &[vec![1, 3, h, w]])?,
            upsample: upsample
                .map(|bytes| load("upsample", bytes, &[vec![1, c, h, w]]))
                .transpose()?,
            synth: load(
                "synth",
                synth,
                &[vec![1, c, h, w], vec![1, 3, h, w], vec![1, 1, h, w]],
            )?,
        })
    }

    /// Loads `encoder.onnx`, `upsample.onnx` (when the model has one), `synth.onnx` and
    /// `model.json` from a folder.
    ///
    /// # Errors
    /// A file that is missing or unreadable, or any error of [`Models::from_bytes`].
    pub fn load_dir(dir: &std::path::Path) -> Result<Self, PipelineError> {
        let read = |name: &str| {
            let path = dir.join(name);
            let failed = |e: &dyn std::fmt::Display| {
                PipelineError::Input(format!("{}: {e}", path.display()))
            };
            let bytes = std::fs::metadata(&path).map_err(|e| failed(&e))?.len();
            Limits::DEFAULT.check_model(bytes).map_err(|e| failed(&e))?;
            std::fs::read(&path).map_err(|e| failed(&e))
        };
        let info_text = String::from_utf8(read("model.json")?)
            .map_err(|_| PipelineError::Info("not UTF-8".into()))?;
        let info = ModelInfo::parse(&info_text)?;
        let upsample = if info.upsample {
            Some(read("upsample.onnx")?)
        } else {
            None
        };
        Self::from_bytes(
            info,
            &read("encoder.onnx")?,
            upsample.as_deref(),
            &read("synth.onnx")?,
        )
    }

    /// What the networks expect.
    #[must_use]
    pub fn info(&self) -> ModelInfo {
        self.info
    }

    /// Brings a `3 × H' × W'` panorama to the network grid by block averages; `H'` must be a
    /// whole multiple of the network height.
    ///
    /// # Errors
    /// [`PipelineError::Input`] for another channel count or a size that is not such a multiple.
    pub fn fit_image(&self, image: &FeatureMap) -> Result<FeatureMap, PipelineError> {
        let h = self.info.height;
        let (ih, iw) = (image.height(), image.width());
        if image.channels() != 3 || ih % h != 0 || iw != 2 * ih {
            return Err(PipelineError::Input(format!(
                "a {iw}×{ih} panorama with {} channels cannot be reduced to the networks' {}×{h} \
                 RGB (need 3 channels and a height that is a multiple of {h})",
                image.channels(),
                2 * h
            )));
        }
        let mut out = FeatureMap::zeros(3, h, 2 * h)?;
        downsample_area(image.view(), out.view_mut())?;
        Ok(out)
    }

    /// Runs `encoder.onnx` on a panorama on the network grid.
    ///
    /// # Errors
    /// [`PipelineError::Input`] for an image of another size, [`PipelineError::Model`] when
    /// tract fails or the outputs are not finite.
    pub fn encode(&self, image: &FeatureMap) -> Result<Encoded, PipelineError> {
        let (h, c) = (self.info.height, self.info.channels);
        let w = 2 * h;
        self.check(image, 3, "the panorama")?;
        let out = run("encoder", &self.encoder, tvec![tensor(image.view())?])?;
        if out.len() != 4 {
            return Err(PipelineError::Model {
                name: "encoder",
                message: format!("{} outputs, expected 4", out.len()),
            });
        }
        Ok(Encoded {
            features: output("encoder", &out[0], c, h, w)?,
            depth: output("encoder", &out[1], 1, h, w)?,
            boundary: output("encoder", &out[2], 3, h, w)?,
            corner: output("encoder", &out[3], 1, h, w)?,
        })
    }

    fn check(&self, map: &FeatureMap, channels: usize, what: &str) -> Result<(), PipelineError> {
        let h = self.info.height;
        if map.channels() != channels || map.height() != h || map.width() != 2 * h {
            return Err(PipelineError::Input(format!(
                "{what} is {}×{}×{}, the networks take {channels}×{h}×{}",
                map.channels(),
                map.height(),
                map.width(),
                2 * h
            )));
        }
        Ok(())
    }

    /// Synthesizes the view from the camera moved by `translation` (metres, source camera frame:
    /// X right, Y forward, Z up) from a panorama on the network grid.
    ///
    /// # Errors
    /// Bad inputs, a translation that leaves a given room, or a network failure. An estimated
    /// layout that no room fits or that the move leaves is not an error: the view is synthesized
    /// without it ([`Synthesis::layout_error`]).
    pub fn synthesize(
        &self,
        image: &FeatureMap,
        translation: DVec3,
        depth: DepthInput<'_>,
        layout: LayoutInput<'_>,
    ) -> Result<Synthesis, PipelineError> {
        let encoded = self.encode(image)?;
        self.synthesize_encoded(&encoded, translation, depth, layout)
    }

    /// [`Models::synthesize`] from the encoder's outputs (so one source serves many targets).
    ///
    /// # Errors
    /// As [`Models::synthesize`].
    pub fn synthesize_encoded(
        &self,
        encoded: &Encoded,
        translation: DVec3,
        depth: DepthInput<'_>,
        layout: LayoutInput<'_>,
    ) -> Result<Synthesis, PipelineError> {
        let (h, c) = (self.info.height, self.info.channels);
        let w = 2 * h;
        // An estimated room that no fit gives, or that the move leaves (the estimate may be
        // smaller than the real room), is dropped: the view is synthesized without a layout. A
        // given room the move leaves is the caller's error.
        let (room, moved, fitted, layout_error) = match layout {
            LayoutInput::Network(height) => match fit_layout(
                encoded.boundary.view(),
                encoded.corner.view(),
                height,
                FitOptions::default(),
            )
            .and_then(|fit| Ok((fit.room.moved(translation)?, fit)))
            {
                Ok((moved, fit)) => (Some(fit.room.clone()), Some(moved), Some(fit), None),
                Err(e) => (None, None, None, Some(e)),
            },
            LayoutInput::Room(room) => (
                Some(room.clone()),
                Some(room.moved(translation)?),
                None,
                None,
            ),
        };
        let mut boundary = FeatureMap::zeros(3, h, w)?;
        let mut corner = FeatureMap::zeros(1, h, w)?;
        if let Some(moved) = &moved {
            draw_boundaries(moved, boundary.view_mut(), Sigma::default())?;
            draw_corners(moved, corner.view_mut(), Sigma::default())?;
        }

        let depth = match depth {
            DepthInput::Network => encoded.depth.as_slice(),
            DepthInput::Given(d) => {
                if d.len() != h * w {
                    return Err(PipelineError::Input(format!(
                        "the depth map has {} values, the networks take {h}×{w}",
                        d.len()
                    )));
                }
                d
            }
        };
        let (features, depth) = match &self.upsample {
            Some(plan) => {
                let out = run("upsample", plan, tvec![tensor(encoded.features.view())?])?;
                let first = out.first().ok_or(PipelineError::Model {
                    name: "upsample",
                    message: "no output".into(),
                })?;
                let up = output("upsample", first, c, 2 * h, 2 * w)?;
                let mut d2 = FeatureMap::zeros(1, 2 * h, 2 * w)?;
                upsample_nearest_2x(FeatureMapRef::from_slice(depth, 1, h, w)?, d2.view_mut())?;
                (up, d2.into_vec())
            }
            None => (encoded.features.clone(), depth.to_vec()),
        };
        let mut warped = FeatureMap::zeros(c, h, w)?;
        let (mut coverage, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
        splat(
            features.view(),
            &depth,
            translation,
            SplatOutput {
                features: warped.view_mut(),
                weights: &mut coverage,
                depth: &mut zbuf,
            },
            SplatOptions::default(),
        )?;
        let out = run(
            "synth",
            &self.synth,
            tvec![
                tensor(warped.view())?,
                tensor(boundary.view())?,
                tensor(corner.view())?
            ],
        )?;
        let first = out.first().ok_or(PipelineError::Model {
            name: "synth",
            message: "no output".into(),
        })?;
        let image = output("synth", first, 3, h, w)?;
        Ok(Synthesis {
            image,
            coverage,
            depth: zbuf,
            room,
            fitted,
            layout_error,
            boundary,
            corner,
        })
    }
}
