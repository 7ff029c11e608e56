//! The library behind the `pnvs` command: file formats and the jobs the subcommands run.

pub mod dataset;
pub mod eval;
pub mod fill;
pub mod image_io;
pub mod layout_file;
pub mod learned;
pub mod maps;
pub mod metrics;
pub mod warp;
