//! `pnvs`: panoramic novel view synthesis from the command line.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand, ValueEnum};
use pnvs_cli::dataset::{self, DatasetSpec, Set};
use pnvs_cli::warp::{WarpInput, WarpSettings, warp};
use pnvs_cli::{image_io, layout_file};
use pnvs_core::{CameraHeight, DVec3, Equirect, Sigma, SplatOptions, WeightDepth, ZBuffer};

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
    /// Render the synthetic dataset in the PNVS format (one room, one source and 3 targets per
    /// scene; deterministic from the seed).
    Dataset(DatasetArgs),
}

#[derive(Clone, Copy, ValueEnum)]
enum SetArg {
    /// Targets 0.2–0.3 m from the source.
    Easy,
    /// Targets 1.0–2.0 m from the source.
    Hard,
}

#[derive(clap::Args)]
struct DatasetArgs {
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Translation range of the targets.
    #[arg(long, value_enum)]
    set: SetArg,
    /// Number of scenes.
    #[arg(long)]
    scenes: usize,
    /// Seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Panorama size HxW (W = 2H).
    #[arg(long, default_value = "512x1024", value_parser = parse_resolution)]
    resolution: Equirect,
    /// Write only shard K of M (scenes i with i mod M = K − 1), e.g. 2/4.
    #[arg(long, default_value = "1/1", value_parser = parse_shard)]
    shard: (usize, usize),
    /// Fraction of scenes listed in val.txt.
    #[arg(long, default_value_t = 0.1)]
    val_fraction: f64,
    /// First scene index.
    #[arg(long, default_value_t = 0)]
    first_scene: usize,
    /// Rays per pixel along each axis (anti-aliasing).
    #[arg(long, default_value_t = 2)]
    samples: u32,
    /// Render threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
}

fn parse_resolution(s: &str) -> Result<Equirect, String> {
    let (h, w) = s
        .split_once('x')
        .ok_or_else(|| format!("expected HxW such as 512x1024, got {s:?}"))?;
    let (h, w) = (
        h.trim().parse::<u32>().map_err(|e| e.to_string())?,
        w.trim().parse::<u32>().map_err(|e| e.to_string())?,
    );
    Equirect::new(w, h).map_err(|e| e.to_string())
}

fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, m) = s
        .split_once('/')
        .ok_or_else(|| format!("expected K/M such as 2/4, got {s:?}"))?;
    let (k, m) = (
        k.trim().parse::<usize>().map_err(|e| e.to_string())?,
        m.trim().parse::<usize>().map_err(|e| e.to_string())?,
    );
    if m == 0 || k == 0 || k > m {
        return Err(format!("shard {k}/{m}: need 1 ≤ K ≤ M"));
    }
    Ok((k, m))
}

fn run_dataset(args: DatasetArgs) -> Result<()> {
    let spec = DatasetSpec {
        out: args.out,
        set: match args.set {
            SetArg::Easy => Set::Easy,
            SetArg::Hard => Set::Hard,
        },
        scenes: args.scenes,
        seed: args.seed,
        grid: args.resolution,
        shard: args.shard,
        val_fraction: args.val_fraction,
        samples: args.samples,
        threads: args
            .threads
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from)),
        first_scene: args.first_scene,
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
        Command::Dataset(args) => run_dataset(args),
    }
}
