//! `pnvs stereo`: the omnidirectional stereo pair of a panorama, top-bottom, for VR players.

use std::path::PathBuf;

use anyhow::{Context, Result};
use pnvs_tools::image_io;

use crate::common::{DEFAULT_CAMERA_HEIGHT, UprightArgs, open_scene};

#[derive(clap::Args)]
pub struct StereoArgs {
    /// Source panorama (PNG/JPEG, any 2:1 size).
    #[arg(long)]
    pub image: PathBuf,
    /// Layout file (layout.txt or HorizonNet JSON); default: estimated by the networks.
    #[arg(long)]
    pub layout: Option<PathBuf>,
    /// Interpupillary distance, millimetres.
    #[arg(long, default_value_t = 64.0)]
    pub ipd: f64,
    /// Camera height above the floor, metres.
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT)]
    pub camera_height: f64,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Output image: W × 2H, the left eye's panorama above the right eye's.
    #[arg(short, long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub upright: UprightArgs,
}

/// Runs `pnvs stereo`.
///
/// # Errors
/// A file that cannot be read or written, an IPD outside (0, 1000] mm.
pub fn run(args: StereoArgs) -> Result<()> {
    let (_, scene) = open_scene(
        args.models.as_deref(),
        &args.image,
        args.layout.as_deref(),
        args.camera_height,
        args.upright.upright,
    )?;
    let pair = scene
        .stereo(args.ipd / 1000.0)
        .with_context(|| format!("--ipd {} mm: within (0, 1000]", args.ipd))?;
    image_io::save(
        &image::DynamicImage::ImageRgb8(image_io::to_rgb8(pair.view())?),
        &args.out,
    )?;
    println!(
        "wrote {} ({}×{}: left eye on top, IPD {} mm)",
        args.out.display(),
        pair.width(),
        pair.height(),
        args.ipd
    );
    Ok(())
}
