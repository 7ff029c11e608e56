//! `pnvs bench`: time the hot paths for scripts/bench.py.

use std::path::PathBuf;

use anyhow::Result;
use pnvs_tools::bench::{self, BenchSpec};

use crate::common::load_models;

#[derive(clap::Args)]
pub struct BenchArgs {
    /// Folder for the arrays and `pnvs.json`.
    #[arg(long)]
    pub out: PathBuf,
    /// Timed runs per figure (the median is reported).
    #[arg(long, default_value_t = 10)]
    pub runs: usize,
    /// Panorama the networks run on.
    #[arg(long, default_value = "tests/fixtures/bedroom.png")]
    pub panorama: PathBuf,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
}

/// Runs `pnvs bench`.
///
/// # Errors
/// When the networks or the panorama cannot be loaded, or the figures cannot be written.
pub fn run(args: BenchArgs) -> Result<()> {
    let models = load_models(args.models.as_deref())?;
    let table = bench::run(&BenchSpec {
        out: args.out.clone(),
        runs: args.runs,
        models: &models,
        panorama: args.panorama,
    })?;
    print!("{table}");
    println!("figures and arrays: {}", args.out.display());
    Ok(())
}
