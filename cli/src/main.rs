//! `pnvs`: panoramic novel view synthesis from the command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use pnvs_cli::warp::{WarpInput, WarpSettings, warp};
use pnvs_cli::{image_io, layout_file};
use pnvs_core::{CameraHeight, DVec3, Sigma, SplatOptions, WeightDepth, ZBuffer};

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
    Warp(WarpArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum ZBufferArg {
    /// exp(−D/d_max), the paper's.
    Soft,
    /// exp(−(D − D_near)/τ).
    Softmax,
    /// Nearest pixel, nearest point.
    Hard,
}

#[derive(Clone, Copy, ValueEnum)]
enum WeightDepthArg {
    /// Distance from the target camera.
    Target,
    /// Source depth D_s (the paper's Eq. 4 as written).
    Source,
}

#[derive(clap::Args)]
struct WarpArgs {
    /// Source panorama (PNG or JPEG, 2:1 equirectangular).
    #[arg(long)]
    image: PathBuf,
    /// Layout: Structured3D/HorizonNet layout.txt or HorizonNet JSON.
    #[arg(long)]
    layout: PathBuf,
    /// Camera height above the floor, metres [default: from --camera, else 1.6].
    #[arg(long, conflicts_with = "camera", allow_hyphen_values = true)]
    camera_height: Option<f64>,
    /// PNVS camera file ("x y z" in millimetres, z the height above the floor).
    #[arg(long)]
    camera: Option<PathBuf>,
    /// Camera translation X,Y,Z in metres (X right, Y forward = image centre, Z up).
    #[arg(long = "move", value_parser = parse_vec3, allow_hyphen_values = true)]
    translation: DVec3,
    /// Depth map: 16-bit PNG in millimetres, same size as the image [default: the layout's depth].
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Output image (PNG).
    #[arg(short, long)]
    out: PathBuf,
    /// Splat the source as it is instead of 2× nearest-upsampled.
    #[arg(long)]
    no_upsample: bool,
    /// Z-buffer.
    #[arg(long, value_enum, default_value = "soft")]
    zbuffer: ZBufferArg,
    /// d_max of the soft z-buffer, metres.
    #[arg(long, default_value_t = 10.0)]
    d_max: f32,
    /// Temperature of the softmax z-buffer, metres.
    #[arg(long, default_value_t = 0.1)]
    temperature: f32,
    /// Depth the z-buffer weighs.
    #[arg(long, value_enum, default_value = "target")]
    weight_depth: WeightDepthArg,
    /// σ of the drawn layout, pixels.
    #[arg(long, default_value_t = 1.5)]
    sigma: f64,
}

fn parse_vec3(s: &str) -> Result<DVec3, String> {
    let parts: Vec<&str> = s.split(',').collect();
    let [x, y, z] = parts.as_slice() else {
        return Err(format!("expected X,Y,Z (three numbers), got {s:?}"));
    };
    let number = |p: &str| {
        p.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| format!("{p:?} is not a finite number"))
    };
    Ok(DVec3::new(number(x)?, number(y)?, number(z)?))
}

fn read_camera_height(path: &Path) -> Result<f64> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let values: Vec<f64> = text
        .split_whitespace()
        .map(str::parse)
        .collect::<Result<_, _>>()
        .with_context(|| format!("{}: expected \"x y z\" in millimetres", path.display()))?;
    let [_, _, z] = values.as_slice() else {
        bail!("{}: expected three numbers \"x y z\"", path.display())
    };
    Ok(z / 1000.0)
}

fn sibling(out: &Path, suffix: &str) -> PathBuf {
    let stem = out
        .file_stem()
        .map_or_else(|| "out".into(), |s| s.to_string_lossy().into_owned());
    out.with_file_name(format!("{stem}_{suffix}.png"))
}

fn run_warp(args: WarpArgs) -> Result<()> {
    let started = Instant::now();
    let image = image_io::read_panorama(&args.image)?;
    let grid = image.grid()?;
    let layout = layout_file::read(&args.layout, grid)
        .with_context(|| format!("layout {}", args.layout.display()))?;
    let height = match (args.camera_height, &args.camera) {
        (Some(h), _) => h,
        (None, Some(path)) => read_camera_height(path)?,
        (None, None) => 1.6,
    };
    let camera_height = CameraHeight::new(height).context("--camera-height")?;
    let depth = args
        .depth
        .as_deref()
        .map(|p| image_io::read_depth_mm(p, image.width(), image.height()))
        .transpose()?;
    let zbuffer = match args.zbuffer {
        ZBufferArg::Soft => ZBuffer::Soft { d_max: args.d_max },
        ZBufferArg::Softmax => ZBuffer::Softmax {
            temperature: args.temperature,
        },
        ZBufferArg::Hard => ZBuffer::Hard,
    };
    let weight_depth = match args.weight_depth {
        WeightDepthArg::Target => WeightDepth::Target,
        WeightDepthArg::Source => WeightDepth::Source,
    };
    let settings = WarpSettings {
        upsample: !args.no_upsample,
        splat: SplatOptions {
            zbuffer,
            weight_depth,
            ..SplatOptions::default()
        },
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

    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let mask = image::GrayImage::from_fn(grid.width(), grid.height(), |i, j| {
        image::Luma([if result.holes[(j * grid.width() + i) as usize] {
            255
        } else {
            0
        }])
    });
    let layout_path = sibling(&args.out, "layout");
    let mask_path = sibling(&args.out, "mask");
    image_io::save(&image_io::to_rgb8(result.image.view())?.into(), &args.out)?;
    image_io::save(&mask.into(), &mask_path)?;
    image_io::save(
        &image_io::to_rgb8(result.overlay.view())?.into(),
        &layout_path,
    )?;
    println!(
        "wrote {}, {}, {} in {:.2} s",
        args.out.display(),
        mask_path.display(),
        layout_path.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Warp(args) => run_warp(args),
    }
}
