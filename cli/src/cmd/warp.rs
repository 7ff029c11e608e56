//! `pnvs warp`: warp a panorama with the layout's geometry alone.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use pnvs_core::{CameraHeight, DVec3, Sigma};
use pnvs_tools::warp::{WarpInput, WarpSettings, save, warp};
use pnvs_tools::{files, image_io};

use crate::common::{DEFAULT_CAMERA_HEIGHT, ZBufferArgs, parse_vec3};

#[derive(clap::Args)]
pub struct WarpArgs {
    /// Source panorama (PNG or JPEG, 2:1 equirectangular).
    #[arg(long)]
    pub image: PathBuf,
    /// Layout: Structured3D/HorizonNet layout.txt or HorizonNet JSON.
    #[arg(long)]
    pub layout: PathBuf,
    /// Camera height above the floor, metres [default: from --camera, else 1.6 m].
    #[arg(long, conflicts_with = "camera", allow_hyphen_values = true)]
    pub camera_height: Option<f64>,
    /// PNVS camera file ("x y z" in millimetres, z the height above the floor).
    #[arg(long)]
    pub camera: Option<PathBuf>,
    /// Camera translation X,Y,Z in metres (X right, Y forward = image centre, Z up).
    #[arg(long = "move", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub translation: DVec3,
    /// Depth map: 16-bit PNG in millimetres, same size as the image [default: the layout's depth].
    #[arg(long)]
    pub depth: Option<PathBuf>,
    /// Output image (PNG).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Splat the source as it is instead of 2× nearest-upsampled.
    #[arg(long)]
    pub no_upsample: bool,
    #[command(flatten)]
    pub zbuffer: ZBufferArgs,
    /// σ of the drawn layout, pixels.
    #[arg(long, default_value_t = 1.5)]
    pub sigma: f64,
}

/// Runs `pnvs warp`.
///
/// # Errors
/// When a file cannot be read or written, or the move leaves the room.
pub fn run(args: WarpArgs) -> Result<()> {
    let started = Instant::now();
    let image = image_io::read_panorama(&args.image)?;
    let grid = image.grid()?;
    let layout = files::read_layout(&args.layout, grid)?;
    let height = match (args.camera_height, &args.camera) {
        (Some(h), _) => h,
        (None, Some(path)) => files::read_camera(path)?.z,
        (None, None) => DEFAULT_CAMERA_HEIGHT,
    };
    let camera_height = CameraHeight::new(height).context("--camera-height")?;
    let depth = args
        .depth
        .as_deref()
        .map(|p| image_io::read_depth_mm(p, image.width(), image.height()))
        .transpose()?;
    let settings = WarpSettings {
        upsample: !args.no_upsample,
        splat: args.zbuffer.options()?,
        sigma: Sigma::new(args.sigma).context("--sigma")?,
        ..WarpSettings::default()
    };
    let input = WarpInput {
        image: &image,
        depth: depth.as_deref(),
        layout: &layout.points,
        camera_height,
        translation: args.translation,
    };
    let result = warp(input, &settings)?;

    let room = &result.room;
    println!(
        "room: {} walls, floor {:.2} m², camera {:.2} m above the floor, ceiling {:.2} m above the camera",
        room.corners().len(),
        room.area(),
        room.camera_height().get(),
        room.ceiling_z()
    );
    if let Some(ratio) = layout.ceiling_ratio {
        let estimated = room.ceiling_z() / room.camera_height().get();
        println!(
            "ceiling/floor height ratio: {estimated:.3} from the corners, {ratio:.3} in the file"
        );
    }
    let s = result.stats;
    println!(
        "splat: {} points, skipped {} (bad depth), {} (bad colour), {} (at the camera); holes {:.2}% of the target",
        s.splatted,
        s.bad_depth,
        s.bad_feature,
        s.at_camera,
        100.0 * result.hole_fraction()
    );

    let written = save(&result, &args.out)?;
    println!(
        "wrote {}, {}, {} in {:.2} s",
        written.image.display(),
        written.mask.display(),
        written.overlay.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}
