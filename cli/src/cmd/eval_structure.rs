//! `pnvs eval-structure`: depth and layout quality of the networks' estimates.

use std::path::PathBuf;

use anyhow::Result;
use pnvs_tools::samples;
use pnvs_tools::structure::{self, StructureSummary};

use crate::common::load_models;

#[derive(clap::Args)]
pub struct EvalStructureArgs {
    /// Dataset folder of one set (repeat for several).
    #[arg(long, required = true)]
    pub data: Vec<PathBuf>,
    /// Split.
    #[arg(long, default_value = "val")]
    pub split: String,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Downsample panoramas by this factor to the networks' size.
    #[arg(long, default_value_t = 1)]
    pub downsample: usize,
    /// At most this many sources per set.
    #[arg(long)]
    pub limit: Option<usize>,
}

/// Runs `pnvs eval-structure`.
///
/// # Errors
/// When the networks or a split cannot be read.
pub fn run(args: EvalStructureArgs) -> Result<()> {
    let models = load_models(args.models.as_deref())?;
    let mut rows = Vec::new();
    for dir in &args.data {
        let scores =
            structure::structure_scores(&models, dir, &args.split, args.downsample, args.limit)?;
        rows.push((samples::set_label(dir), StructureSummary::of(&scores)));
    }
    print!("{}", structure::table(&rows));
    Ok(())
}
