//! The work behind the `pnvs` command as library functions, one module per job or concept (the
//! command line itself is only its arguments and dispatch); the file formats are
//! [`pnvs_formats`], the geometry [`pnvs_core`], the networks [`pnvs_pipeline`].

pub mod batch;
pub mod bench;
pub mod cycle;
pub mod dataset;
pub mod eval;
pub mod files;
pub mod image_io;
pub mod layout;
pub mod maps;
pub mod metrics;
pub mod missing_rate;
pub mod progress;
pub mod render_path;
pub mod samples;
pub mod shard;
pub mod structure;
pub mod upright;
pub mod warp;
