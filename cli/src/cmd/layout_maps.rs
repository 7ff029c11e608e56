//! `pnvs layout-maps`: the layout maps of a PNVS-format dataset.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use pnvs_core::{Equirect, Sigma};
use pnvs_formats::dataset::Axes;
use pnvs_tools::maps::{self, MapsSpec};

use crate::common::{load_models, parse_resolution};

#[derive(clap::Args)]
pub struct LayoutMapsArgs {
    /// Dataset folder of one set.
    pub data: PathBuf,
    /// Size of the maps, HxW (W = 2H).
    #[arg(long, default_value = "256x512", value_parser = parse_resolution)]
    pub resolution: Equirect,
    /// σ of the curves, pixels.
    #[arg(long, default_value_t = 1.5)]
    pub sigma: f64,
    /// World-to-camera axis mapping of the camera files, e.g. -y,x,z.
    #[arg(long, default_value = "x,y,z")]
    pub axes: Axes,
    /// Also the layout depth of the room fitted to these networks' layout of every source
    /// (`source_fitted_depth/`, at the networks' size, which --resolution must be): a model
    /// folder, or `shipped` for the built-in networks.
    #[arg(long, value_name = "MODELS")]
    pub fitted: Option<PathBuf>,
}

/// Runs `pnvs layout-maps`.
///
/// # Errors
/// When the dataset cannot be read or the maps written.
pub fn run(args: LayoutMapsArgs) -> Result<()> {
    let grid = args.resolution;
    let (w, h) = (grid.width(), grid.height());
    let started = Instant::now();
    let written = maps::write(&MapsSpec {
        dir: &args.data,
        grid,
        sigma: Sigma::new(args.sigma).context("--sigma")?,
        axes: args.axes,
    })?;
    println!(
        "drew the layout maps of {written} views ({w}×{h}) in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    if let Some(dir) = &args.fitted {
        let started = Instant::now();
        let models = load_models((dir.as_os_str() != "shipped").then_some(dir.as_path()))?;
        let (sources, unfitted) = maps::write_fitted(&args.data, grid, &models)?;
        println!(
            "drew the fitted layout depth of {sources} sources ({unfitted} without a fit, flat \
             prior) in {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}
