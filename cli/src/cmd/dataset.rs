//! `pnvs dataset`: render the synthetic dataset.

use std::num::NonZeroU32;
use std::path::PathBuf;

use anyhow::Result;
use pnvs_core::Equirect;

use pnvs_tools::dataset::{self, DatasetSpec, Furnishing, Set};
use pnvs_tools::shard::Shard;

use crate::common::{parse_resolution, threads};

#[derive(clap::Args)]
pub struct DatasetArgs {
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Translation range of the targets.
    #[arg(long, value_enum)]
    pub set: Set,
    /// Number of scenes.
    #[arg(long)]
    pub scenes: usize,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Panorama size HxW (W = 2H).
    #[arg(long, default_value = "512x1024", value_parser = parse_resolution)]
    pub resolution: Equirect,
    /// Write only shard K of M (scenes i with i mod M = K − 1), e.g. 2/4.
    #[arg(long, default_value = "1/1")]
    pub shard: Shard,
    /// Fraction of scenes listed in val.txt.
    #[arg(long, default_value_t = 0.1)]
    pub val_fraction: f64,
    /// First scene index.
    #[arg(long, default_value_t = 0)]
    pub first_scene: usize,
    /// Rays per pixel along each axis (anti-aliasing).
    #[arg(long, default_value = "2")]
    pub samples: NonZeroU32,
    /// Render threads [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    /// The furniture the rooms hold: with-kitchens adds kitchen runs with wall units,
    /// wardrobes and bar stools to living (beds, sofas, cabinets, shelves, tables, chairs; the
    /// shipped networks' training data).
    #[arg(long, value_enum, default_value_t = FurnishingArg::WithKitchens)]
    pub furnishing: FurnishingArg,
    /// Hang one to three framed mirrors on the walls of every room: their glass shows the room
    /// reflected and the depth map keeps the wall's distance there (each room is otherwise the
    /// one it is without them).
    #[arg(long)]
    pub mirrors: bool,
    /// Also write each panorama's linear radiance as Radiance HDR (source_radiance/,
    /// target_radiance/): the scene before the tone map and the camera's noise.
    #[arg(long)]
    pub hdr: bool,
}

/// `--furnishing` values.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum FurnishingArg {
    /// Beds, sofas, cabinets, shelves, tables and chairs.
    Living,
    /// Those, kitchen runs, wardrobes and bar stools.
    WithKitchens,
}

/// Runs `pnvs dataset`.
///
/// # Errors
/// When the dataset cannot be written.
pub fn run(args: DatasetArgs) -> Result<()> {
    let spec = DatasetSpec {
        out: args.out,
        set: args.set,
        scenes: args.scenes,
        seed: args.seed,
        grid: args.resolution,
        shard: args.shard,
        val_fraction: args.val_fraction,
        samples: args.samples,
        threads: threads(args.threads),
        first_scene: args.first_scene,
        furnishing: match args.furnishing {
            FurnishingArg::Living => Furnishing::Living,
            FurnishingArg::WithKitchens => Furnishing::WithKitchens,
        },
        mirrors: args.mirrors,
        hdr: args.hdr,
    };
    let (panoramas, seconds) = dataset::write(&spec)?;
    println!(
        "wrote {panoramas} panoramas ({}×{}) to {} in {seconds:.1} s: {:.2} panoramas/s",
        spec.grid.width(),
        spec.grid.height(),
        spec.out.display(),
        panoramas as f64 / seconds.max(1e-9)
    );
    Ok(())
}
