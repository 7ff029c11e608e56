//! `pnvs stereo`: the omnidirectional stereo pair of a panorama, top-bottom, for VR players.

use std::path::PathBuf;

use anyhow::{Context, Result};
use pnvs_tools::image_io;

use crate::common::{DEFAULT_CAMERA_HEIGHT, UprightArgs, open_scene};

#[derive(clap::Args)]
pub struct StereoArgs {
    /// Source panorama (PNG, JPEG, WebP, Radiance HDR or OpenEXR; any 2:1 size).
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
    /// Output image: W × 2H, the left eye's panorama above the right eye's; `.hdr` or `.exr`
    /// (for an HDR panorama) keeps the radiance.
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
    let hdr = image_io::hdr_output(&args.out, scene.tone().is_some())?;
    let ipd = || format!("--ipd {} mm: within (0, 1000]", args.ipd);
    let pair = match hdr {
        Some(format) => {
            let pair = scene
                .stereo_radiance(args.ipd / 1000.0)
                .with_context(ipd)?
                .context("the scene has no radiance")?;
            image_io::save_radiance(&pair, format, &args.out)?;
            pair
        }
        None => {
            let pair = scene.stereo(args.ipd / 1000.0).with_context(ipd)?;
            image_io::save_view(&pair, None, None, &args.out)?;
            pair
        }
    };
    println!(
        "wrote {} ({}×{}: left eye on top, IPD {} mm)",
        args.out.display(),
        pair.width(),
        pair.height(),
        args.ipd
    );
    Ok(())
}
