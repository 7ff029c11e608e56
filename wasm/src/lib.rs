//! pnvs inference pipeline: the ONNX networks (run by tract) around the pnvs-core geometry.
//!
//! [`pipeline`] is the whole method of the paper for one source panorama and one camera
//! translation: `encoder.onnx` (features, depth, boundary and corner maps) → layout
//! post-processing and the room from the camera height (core) → `upsample.onnx` → splat (core) →
//! the moved layout's maps (core) → `synth.onnx`. The same code runs natively (tests, the CLI's
//! evaluation) and in the browser.

pub mod pipeline;

pub use pipeline::{DepthInput, Encoded, LayoutInput, ModelInfo, Models, PipelineError, Synthesis};
