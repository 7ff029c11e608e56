//! `pnvs`: panoramic novel view synthesis from the command line. This file holds the command
//! tree and its dispatch; each subcommand's arguments and glue are a module of [`cmd`], the
//! work itself is a library function of `pnvs-tools` or `pnvs-pipeline`.

mod cmd;
mod common;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// tract allocates every intermediate tensor afresh on each network run; the system allocator
/// maps and unmaps the large ones each time (page faults on every run), mimalloc keeps them.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

#[derive(Parser)]
#[command(
    name = "pnvs",
    version,
    about = "Layout-guided novel view synthesis from a single indoor panorama"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Warp a panorama into a moved camera with the room layout's geometry (no networks): writes
    /// OUT, OUT's stem + `_mask.png` (white = hole) and + `_layout.png` (moved layout drawn over).
    Warp(cmd::warp::WarpArgs),
    /// Render the synthetic dataset in the PNVS format (one room, one source and 3 targets per
    /// scene; deterministic from the seed).
    Dataset(cmd::dataset::DatasetArgs),
    /// Score view synthesis methods on PNVS-format data (PSNR, SSIM), the paper's table.
    Eval(cmd::eval::EvalArgs),
    /// PSNR and SSIM of one image against a reference.
    Metrics(cmd::metrics::MetricsArgs),
    /// Fit a Manhattan room to a boundary map and a corner map; write its layout.
    Layout(cmd::layout::LayoutArgs),
    /// Pixel missing rate after splatting versus translation distance (with ground-truth depth).
    MissingRate(cmd::missing_rate::MissingRateArgs),
    /// Draw the boundary and corner maps of every source and target view of a PNVS-format
    /// dataset (from its layouts and cameras) into its source_/target_boundary and _corner folders.
    LayoutMaps(cmd::layout_maps::LayoutMapsArgs),
    /// Synthesize the view from a moved camera with the learned networks (writes OUT, and with
    /// --cycle the view synthesized back at the source and the PSNR where both ways see).
    Synthesize(cmd::synthesize::SynthesizeArgs),
    /// Render the frames of a walk along a camera path (perspective or equirectangular PNGs,
    /// each the learned full-resolution view at its position) for a video; resumable.
    RenderPath(cmd::render_path::RenderPathArgs),
    /// Write the omnidirectional stereo pair of a panorama (top-bottom, left eye on top) for VR
    /// photo players.
    Stereo(cmd::stereo::StereoArgs),
    /// Straighten a tilted panorama: find the vertical from its straight edges (or take the
    /// given pitch and roll) and rotate it so that the room's walls stand upright.
    Upright(cmd::upright::UprightArgs),
    /// How well `upright` finds the tilt: on copies of upright panoramas tilted by known
    /// rotations, the error of the vertical found.
    EvalUpright(cmd::upright::EvalUprightArgs),
    /// Depth (AbsRel, RMSE) and layout (corner error, 3D IoU) quality of the networks' estimates.
    EvalStructure(cmd::eval_structure::EvalStructureArgs),
    /// The networks' layout and depth on one panorama against a reference layout file (a real
    /// panorama with a hand-made layout): corner error, 3D IoU, and G_D against the reference
    /// layout depth on the upper half of the image.
    EvalReference(cmd::eval_reference::EvalReferenceArgs),
    /// Time the hot paths (memory copy, splat, layout maps, each network) and write their inputs
    /// and outputs as NumPy files for `scripts/bench.py`, which runs reference implementations
    /// on them and prints the comparison.
    Bench(cmd::bench::BenchArgs),
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Warp(args) => cmd::warp::run(args),
        Command::Dataset(args) => cmd::dataset::run(args),
        Command::Eval(args) => cmd::eval::run(args),
        Command::Metrics(args) => cmd::metrics::run(args),
        Command::Layout(args) => cmd::layout::run(args),
        Command::MissingRate(args) => cmd::missing_rate::run(args),
        Command::LayoutMaps(args) => cmd::layout_maps::run(args),
        Command::EvalReference(args) => cmd::eval_reference::run(args),
        Command::Synthesize(args) => cmd::synthesize::run(args),
        Command::RenderPath(args) => cmd::render_path::run(args),
        Command::Stereo(args) => cmd::stereo::run(args),
        Command::Upright(args) => cmd::upright::run(args),
        Command::EvalUpright(args) => cmd::upright::run_eval(args),
        Command::EvalStructure(args) => cmd::eval_structure::run(args),
        Command::Bench(args) => cmd::bench::run(args),
    }
}
