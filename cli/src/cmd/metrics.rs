//! `pnvs metrics`: PSNR and SSIM of one image against a reference.

use std::path::PathBuf;

use anyhow::Result;
use pnvs_tools::{image_io, metrics};

#[derive(clap::Args)]
pub struct MetricsArgs {
    /// Reference image.
    #[arg(long)]
    pub reference: PathBuf,
    /// Image to score.
    #[arg(long)]
    pub image: PathBuf,
}

/// Runs `pnvs metrics`: prints `{"psnr": …, "ssim": …}`.
///
/// # Errors
/// When an image cannot be read or the two differ in size.
pub fn run(args: MetricsArgs) -> Result<()> {
    let reference = image_io::read_panorama(&args.reference)?;
    let image = image_io::read_panorama(&args.image)?;
    let p = metrics::psnr(reference.view(), image.view())?;
    let s = metrics::ssim(reference.view(), image.view())?;
    println!("{{\"psnr\": {p:.6}, \"ssim\": {s:.8}}}");
    Ok(())
}
