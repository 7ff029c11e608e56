//! pnvs inference pipeline: the ONNX networks (run by tract) around the pnvs-core geometry.
//!
//! [`pipeline`] is the whole method of the paper for one source panorama and one camera
//! translation: `encoder.onnx` (features, boundary and corner maps) → layout post-processing and
//! the room from the camera height (core) → the room's layout depth (core) → `depth.onnx` (the
//! depth, a refinement of that layout depth) → `upsample.onnx` → splat (core) → the moved
//! layout's maps (core) → `synth.onnx`. A corrected room re-runs only `depth.onnx`. [`scene`]
//! wraps it for one panorama seen from many positions — what does not depend on the camera
//! computed once, a geometric preview, and the full-resolution composite. The same code runs
//! natively (the CLI, the tests) and in the browser (the `pnvs-wasm` bindings). With the `rayon`
//! feature (natively, and in the page's threaded build) the splat, the layout maps, the fill and
//! independent steps ([`join`]) run on the rayon pool, and the networks' products on pools of more
//! than two threads, with the same results. `docs/architecture.md` shows where this crate sits.

mod error;
mod kernels;
mod networks;
pub mod pipeline;
pub mod placement;
pub mod scene;
pub mod upright;

pub use error::{Extent, PipelineError};
pub use kernels::join;
pub use networks::{Models, Network};
pub use pipeline::{DepthInput, Encoded, Estimate, LayoutInput, Prepared, RoomTrust, Synthesis};
pub use pnvs_formats::model::ModelInfo;
pub use scene::{Composite, FullSource, Preview, Scene, SceneLayout, View};
