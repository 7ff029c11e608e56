//! pnvs inference pipeline: the ONNX networks (run by tract) around the pnvs-core geometry.
//!
//! [`pipeline`] is the whole method of the paper for one source panorama and one camera
//! translation: `encoder.onnx` (features, boundary and corner maps) → layout post-processing and
//! the room from the camera height (core) → the room's layout depth (core) → `depth.onnx` (the
//! depth, a refinement of that layout depth) → `upsample.onnx` → splat (core) → the moved
//! layout's maps (core) → `synth.onnx`. A corrected room re-runs only `depth.onnx`. [`scene`] wraps it for one panorama seen from
//! many positions — what does not depend on the camera computed once, a geometric preview, and
//! the full-resolution composite. The same code runs natively (tests, the CLI) and in the browser
//! ([`web`]: the page's bindings, which compile everywhere and run in wasm32). With the `rayon`
//! feature (native only) the splat, the layout maps and the fill run on the rayon pool, with the
//! same results.

pub mod fill;
mod kernels;
pub mod pipeline;
pub mod resize;
pub mod scene;
pub mod web;

pub use pipeline::{
    DepthInput, Encoded, Extent, LayoutInput, ModelInfo, Models, Network, PipelineError, Prepared,
    Synthesis,
};
pub use scene::{Composite, FullSource, Preview, Scene, SceneLayout, View};
