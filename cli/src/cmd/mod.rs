//! One module per subcommand: its arguments (clap) and the glue that calls the library and
//! prints what it did.

pub mod bench;
pub mod dataset;
pub mod eval;
pub mod eval_reference;
pub mod eval_structure;
pub mod layout;
pub mod layout_maps;
pub mod metrics;
pub mod missing_rate;
pub mod render_path;
pub mod stereo;
pub mod synthesize;
pub mod upright;
pub mod warp;
