//! The ONNX networks, run by tract: loading them for their fixed input size ([`Models`]), and
//! tensors in and out of them.

use std::fmt;
use std::sync::Arc;

use pnvs_core::{FeatureMap, FeatureMapRef, Limits};
use pnvs_formats::model::{ModelFault, ModelInfo};
use tract_onnx::prelude::*;

use crate::PipelineError;
use crate::error::model_error;

type Plan = Arc<TypedRunnableModel>;

/// The networks, loaded and optimized for their fixed input size.
pub struct Models {
    pub(crate) info: ModelInfo,
    pub(crate) encoder: Encoder,
    pub(crate) depth: Plan,
    pub(crate) upsample: Option<Plan>,
    pub(crate) synth: Plan,
}

impl fmt::Debug for Models {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Models")
            .field("info", &self.info)
            .finish_non_exhaustive()
    }
}

/// One of the networks of [`Models`], for running it alone ([`Models::run_network`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Network {
    /// `encoder.onnx`: image → features, boundary map, corner map (and the free-floor mask).
    Encoder,
    /// `depth.onnx`: image, layout depth (and the free-floor depth) → depth.
    Depth,
    /// `upsample.onnx`: features → 2× features.
    Upsample,
    /// `synth.onnx`: warped features, boundary map, corner map → image.
    Synth,
}

impl Network {
    /// Every network, in pipeline order.
    pub const ALL: [Self; 4] = [Self::Encoder, Self::Depth, Self::Upsample, Self::Synth];

    /// The network's file stem.
    ///
    /// # Examples
    /// ```
    /// assert_eq!(pnvs_pipeline::Network::Synth.name(), "synth");
    /// ```
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::Encoder => "encoder",
            Self::Depth => "depth",
            Self::Upsample => "upsample",
            Self::Synth => "synth",
        }
    }
}

/// The input shapes of `depth.onnx`: the image and the layout depth, then the free-floor depth
/// for a free-floor model and the room's trust for a model that reads it.
fn depth_inputs(info: &ModelInfo, h: usize) -> Vec<Vec<usize>> {
    let mut shapes = vec![vec![1, 3, h, 2 * h], vec![1, 1, h, 2 * h]];
    let maps = usize::from(info.free_floor) + usize::from(info.room_trust);
    shapes.extend(std::iter::repeat_n(vec![1, 1, h, 2 * h], maps));
    shapes
}

/// `encoder.onnx` as two plans over the same image: G_F's features (its first output) and G_L's
/// maps (the others). The two networks share nothing but their input, so where the pool has
/// two threads each runs on one of them; in one plan tract runs them one after the other.
pub(crate) struct Encoder {
    features: Plan,
    layout: Plan,
}

impl Encoder {
    fn load(bytes: &[u8], h: usize) -> Result<Self, PipelineError> {
        let name = "encoder";
        let model = typed(name, bytes, &[vec![1, 3, h, 2 * h]])?;
        let outputs = model.output_outlets().map_err(tract_error(name))?.to_vec();
        let Some((features, layout)) = outputs.split_first().filter(|(_, rest)| !rest.is_empty())
        else {
            return Err(PipelineError::Model {
                name,
                message: format!("{} outputs, expected at least 2", outputs.len()),
            });
        };
        let part = |outlets: &[OutletId]| {
            let model = model
                .clone()
                .with_output_outlets(outlets)
                .map_err(tract_error(name))?;
            optimized(name, model)
        };
        Ok(Self {
            features: part(&[*features])?,
            layout: part(layout)?,
        })
    }

    /// The encoder's outputs in the file's order, G_F's beside G_L's.
    pub(crate) fn run(&self, inputs: TVec<TValue>) -> Result<TVec<TValue>, PipelineError> {
        let copy = inputs.clone();
        let (features, layout) = crate::join(
            || run("encoder", &self.features, copy),
            || run("encoder", &self.layout, inputs),
        );
        let mut outputs = features?;
        outputs.extend(layout?);
        Ok(outputs)
    }

    /// G_L's outputs alone (the file's outputs after the first).
    pub(crate) fn layout(&self, inputs: TVec<TValue>) -> Result<TVec<TValue>, PipelineError> {
        run("encoder", &self.layout, inputs)
    }
}

fn tract_error(name: &'static str) -> impl Fn(TractError) -> PipelineError {
    move |e| PipelineError::Model {
        name,
        message: format!("{e:#}"),
    }
}

/// The network in `bytes` with its inputs fixed to `inputs`, analysed into tract's typed form.
fn typed(
    name: &'static str,
    bytes: &[u8],
    inputs: &[Vec<usize>],
) -> Result<TypedModel, PipelineError> {
    let err = tract_error(name);
    let mut model = tract_onnx::onnx()
        .model_for_read(&mut &bytes[..])
        .map_err(&err)?;
    let count = model.input_outlets().map_err(&err)?.len();
    if count != inputs.len() {
        return Err(PipelineError::Model {
            name,
            message: format!("{count} inputs, expected {}", inputs.len()),
        });
    }
    for (i, shape) in inputs.iter().enumerate() {
        model = model
            .with_input_fact(i, f32::fact(shape).into())
            .map_err(&err)?;
    }
    model.into_typed().map_err(err)
}

/// `model` optimized (the nodes its outputs do not need left out) and made runnable.
fn optimized(name: &'static str, model: TypedModel) -> Result<Plan, PipelineError> {
    let err = tract_error(name);
    model
        .into_optimized()
        .map_err(&err)?
        .into_runnable()
        .map_err(err)
}

pub(crate) fn load(
    name: &'static str,
    bytes: &[u8],
    inputs: &[Vec<usize>],
) -> Result<Plan, PipelineError> {
    optimized(name, typed(name, bytes, inputs)?)
}

/// Checks that `image` is an RGB panorama of a 2:1 size.
///
/// # Errors
/// [`PipelineError::Input`] otherwise.
pub(crate) fn check_panorama(image: &FeatureMap) -> Result<(), PipelineError> {
    let (ih, iw) = (image.height(), image.width());
    if image.channels() != 3 || ih == 0 || iw != 2 * ih {
        return Err(PipelineError::Input(format!(
            "a {iw}×{ih} image with {} channels is not an RGB panorama: an equirectangular \
             panorama is twice as wide as it is high",
            image.channels()
        )));
    }
    Ok(())
}

/// The most threads a rayon pool may have for tract to run each network on one of them. On two
/// cores (`docs/benchmarks.md`, "tract on one thread beside the rest") tract splitting its
/// products over both gained nothing natively, and opening a panorama in wasm took 1.4× as
/// long with it: the networks run beside other work (`upsample.onnx` beside G_D, `synth.onnx`
/// beside the composite's splat), which takes the second thread better.
#[cfg(feature = "rayon")]
const ONE_THREAD_TRACT_UP_TO: usize = 2;

pub(crate) fn run(
    name: &'static str,
    plan: &Plan,
    inputs: TVec<TValue>,
) -> Result<TVec<TValue>, PipelineError> {
    // With `rayon` and a pool of more than `ONE_THREAD_TRACT_UP_TO` threads, tract splits its
    // matrix products and element-wise operations over the current rayon pool (row and panel
    // boundaries only, so the sums are the single thread's).
    #[cfg(feature = "rayon")]
    let outputs = {
        use tract_linalg::multithread::{Executor, multithread_tract_scope};
        let executor = if rayon::current_num_threads() > ONE_THREAD_TRACT_UP_TO {
            Executor::RayonGlobal
        } else {
            Executor::SingleThread
        };
        multithread_tract_scope(executor, || plan.run(inputs))
    };
    #[cfg(not(feature = "rayon"))]
    let outputs = plan.run(inputs);
    outputs.map_err(tract_error(name))
}

pub(crate) fn tensor(map: FeatureMapRef<'_>) -> Result<TValue, PipelineError> {
    Tensor::from_shape(
        &[1, map.channels(), map.height(), map.width()],
        map.as_slice(),
    )
    .map(TValue::from)
    .map_err(|e| PipelineError::Input(format!("{e:#}")))
}

pub(crate) fn output(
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
    // Outputs are contiguous: one copy (iterating an IxDyn view costs several ns per value).
    let data: Vec<f32> = match view.as_slice() {
        Some(values) => values.to_vec(),
        None => view.iter().copied().collect(),
    };
    if let Some(x) = data.iter().find(|x| !x.is_finite()) {
        return Err(PipelineError::Model {
            name,
            message: format!("non-finite output {x}"),
        });
    }
    Ok(FeatureMap::from_vec(data, channels, height, width)?)
}

impl Models {
    /// Loads the networks from their ONNX bytes (`encoder.onnx`: G_F and G_L, `depth.onnx`:
    /// G_D, `upsample.onnx`, `synth.onnx`: G_S); `upsample` must be given exactly when
    /// `info.upsample`.
    ///
    /// # Errors
    /// [`PipelineError::Model`] when a file is not a network tract can run at this size,
    /// [`PipelineError::Info`] when `upsample` disagrees with `info`.
    pub fn from_bytes(
        info: ModelInfo,
        encoder: &[u8],
        depth: &[u8],
        upsample: Option<&[u8]>,
        synth: &[u8],
    ) -> Result<Self, PipelineError> {
        let (h, c) = (info.height, info.channels);
        let w = 2 * h;
        if upsample.is_some() != info.upsample {
            return Err(PipelineError::Info(ModelFault::UpsampleFile {
                expected: info.upsample,
            }));
        }
        Ok(Self {
            info,
            encoder: Encoder::load(encoder, h)?,
            depth: load("depth", depth, &depth_inputs(&info, h))?,
            upsample: upsample
                .map(|bytes| {
                    let shape = if info.core_upsampling {
                        vec![1, c, 2 * h, 2 * w]
                    } else {
                        vec![1, c, h, w]
                    };
                    load("upsample", bytes, &[shape])
                })
                .transpose()?,
            synth: load(
                "synth",
                synth,
                &[vec![1, c, h, w], vec![1, 3, h, w], vec![1, 1, h, w]],
            )?,
        })
    }

    /// Loads `encoder.onnx`, `depth.onnx`, `upsample.onnx` (when the model has one),
    /// `synth.onnx` and `model.json` from a folder.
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
        let info = ModelInfo::parse(&read("model.json")?, &Limits::DEFAULT).map_err(model_error)?;
        let upsample = if info.upsample {
            Some(read("upsample.onnx")?)
        } else {
            None
        };
        Self::from_bytes(
            info,
            &read("encoder.onnx")?,
            &read("depth.onnx")?,
            upsample.as_deref(),
            &read("synth.onnx")?,
        )
    }

    /// The trained networks of the repository's `models/` folder, compiled into the binary
    /// (feature `shipped-models`), so a program finds them wherever it runs.
    ///
    /// # Errors
    /// As [`Models::from_bytes`] (never for the shipped files, which the tests load).
    #[cfg(feature = "shipped-models")]
    pub fn shipped() -> Result<Self, PipelineError> {
        let info = ModelInfo::parse(include_bytes!("../../models/model.json"), &Limits::DEFAULT)
            .map_err(model_error)?;
        Self::from_bytes(
            info,
            include_bytes!("../../models/encoder.onnx"),
            include_bytes!("../../models/depth.onnx"),
            Some(include_bytes!("../../models/upsample.onnx")),
            include_bytes!("../../models/synth.onnx"),
        )
    }

    /// Runs one network alone on `inputs` (each `C × H × W` as the network was exported for, in
    /// its input order) and returns its outputs: what the pipeline runs, for benchmarks and for
    /// checking the networks against another runtime.
    ///
    /// # Errors
    /// [`PipelineError::Model`] when the model has no such network (a model without
    /// upsampling), the inputs do not fit it, or an output is not a finite `1 × C × H × W`
    /// tensor.
    pub fn run_network(
        &self,
        network: Network,
        inputs: &[FeatureMapRef<'_>],
    ) -> Result<Vec<FeatureMap>, PipelineError> {
        let name = network.name();
        let tensors: TVec<TValue> = inputs
            .iter()
            .map(|&m| tensor(m))
            .collect::<Result<_, _>>()?;
        let plan = match network {
            Network::Encoder => return outputs(name, &self.encoder.run(tensors)?),
            Network::Depth => &self.depth,
            Network::Upsample => self.upsample.as_ref().ok_or(PipelineError::Model {
                name,
                message: "this model has no upsampling network".into(),
            })?,
            Network::Synth => &self.synth,
        };
        outputs(name, &run(name, plan, tensors)?)
    }

    /// What the networks expect.
    #[must_use]
    pub fn info(&self) -> ModelInfo {
        self.info
    }
}

/// A network's outputs as maps, each a finite `1 × C × H × W` tensor.
fn outputs(name: &'static str, values: &[TValue]) -> Result<Vec<FeatureMap>, PipelineError> {
    values
        .iter()
        .map(|value| match *value.shape() {
            [1, c, h, w] => output(name, value, c, h, w),
            ref shape => Err(PipelineError::Model {
                name,
                message: format!("output of shape {shape:?}, expected [1, C, H, W]"),
            }),
        })
        .collect()
}
