//! `pnvs layout`: fit a room to a boundary map and a corner map.

use std::path::PathBuf;

use anyhow::{Context, Result};
use pnvs_core::CameraHeight;
use pnvs_tools::layout::{self, FittedFile};
use pnvs_tools::{files, image_io};

use crate::common::DEFAULT_CAMERA_HEIGHT;

#[derive(clap::Args)]
pub struct LayoutArgs {
    /// Boundary map B: RGB PNG (8 or 16 bit), channels wall–wall, ceiling–wall, floor–wall.
    #[arg(long)]
    pub boundary: PathBuf,
    /// Corner map C: grey PNG (8 or 16 bit).
    #[arg(long)]
    pub corner: PathBuf,
    /// Camera height above the floor, metres (sets the scale).
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT)]
    pub camera_height: f64,
    /// Output layout file.
    #[arg(short, long)]
    pub out: PathBuf,
    /// Write HorizonNet JSON instead of layout.txt.
    #[arg(long)]
    pub json: bool,
}

/// Runs `pnvs layout`.
///
/// # Errors
/// When a map cannot be read, no room fits them, or the file cannot be written.
pub fn run(args: LayoutArgs) -> Result<()> {
    let boundary = image_io::read_map(&args.boundary, 3)?;
    let corner = image_io::read_map(&args.corner, 1)?;
    let h = CameraHeight::new(args.camera_height).context("--camera-height")?;
    let FittedFile { fit, text } = layout::fit(&boundary, &corner, h, args.json)?;
    files::save_text(&args.out, &text)?;
    println!(
        "{} corners{}, floor {:.2} m², ceiling {:.2} m above the camera, confidence {:.3}: {}",
        fit.room.corners().len(),
        if fit.cuboid_fallback {
            " (cuboid fallback)"
        } else {
            ""
        },
        fit.room.area(),
        fit.room.ceiling_z(),
        fit.confidence,
        args.out.display()
    );
    Ok(())
}
