//! The library behind the `pnvs` command, one module per job or concept; the file formats are
//! [`pnvs_formats`], the geometry [`pnvs_core`], the networks [`pnvs_wasm`].

pub mod batch;
pub mod bench;
pub mod cycle;
pub mod dataset;
pub mod eval;
pub mod files;
pub mod image_io;
pub mod maps;
pub mod metrics;
pub mod missing_rate;
pub mod samples;
pub mod structure;
pub mod warp;
