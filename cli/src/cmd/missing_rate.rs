//! `pnvs missing-rate`: pixel missing rate against translation distance.

use std::path::PathBuf;

use anyhow::Result;
use pnvs_tools::files;
use pnvs_tools::missing_rate::{self, MissingRateSpec};

#[derive(clap::Args)]
pub struct MissingRateArgs {
    /// Dataset folder (sources with depth, layout and camera).
    #[arg(long)]
    pub data: PathBuf,
    /// Split whose sources to use.
    #[arg(long, default_value = "val")]
    pub split: String,
    /// Translation distances, metres (comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.1,0.2,0.3,0.5,0.75,1.0,1.25,1.5,1.75,2.0"
    )]
    pub distances: Vec<f64>,
    /// Random directions per source and distance.
    #[arg(long, default_value_t = 3)]
    pub directions: usize,
    /// At most this many sources.
    #[arg(long)]
    pub limit: Option<usize>,
    /// Downsample panoramas by this factor first (2: 512×1024 → 256×512, the paper's input).
    #[arg(long, default_value_t = 1)]
    pub downsample: usize,
    /// CSV output (distance, upsampling, mean missing rate, count).
    #[arg(long)]
    pub csv: Option<PathBuf>,
}

/// Runs `pnvs missing-rate`.
///
/// # Errors
/// When the dataset cannot be read or the CSV written.
pub fn run(args: MissingRateArgs) -> Result<()> {
    anyhow::ensure!(args.downsample >= 1, "--downsample must be at least 1");
    let rates = missing_rate::measure(&MissingRateSpec {
        dir: &args.data,
        split: &args.split,
        distances: &args.distances,
        directions: args.directions,
        limit: args.limit,
        downsample: args.downsample,
    })?;
    print!("{}", missing_rate::table(&rates));
    if let Some(path) = &args.csv {
        files::save_text(path, &missing_rate::csv(&rates))?;
        println!("written: {}", path.display());
    }
    Ok(())
}
