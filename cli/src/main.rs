//! `pnvs`: panoramic novel view synthesis from the command line.

use std::num::NonZeroU32;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use pnvs_cli::dataset::{self, DatasetSpec, Set};
use pnvs_cli::eval::{self, EvalSpec, Method};
use pnvs_cli::missing_rate::{self, MissingRateSpec};
use pnvs_cli::structure::{self, StructureSummary};
use pnvs_cli::warp::{WarpInput, WarpSettings, warp};
use pnvs_cli::{files, image_io, metrics, samples};
use pnvs_core::{
    CameraHeight, DVec3, Equirect, FeatureMap, Metres, Sigma, SplatOptions, WeightDepth, ZBuffer,
};
use pnvs_formats::dataset::Axes;
use pnvs_formats::layout;
use pnvs_wasm::Models;

/// tract allocates every intermediate tensor afresh on each network run; the system allocator
/// maps and unmaps the large ones each time (page faults on every run), mimalloc keeps them.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Camera height above the floor assumed when none is given, metres (a tripod at eye level).
const DEFAULT_CAMERA_HEIGHT: f64 = 1.6;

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
    /// Score view synthesis methods on PNVS-format data (PSNR, SSIM), the paper's table.
    Eval(EvalArgs),
    /// PSNR and SSIM of one image against a reference.
    Metrics(MetricsArgs),
    /// Fit a Manhattan room to a boundary map and a corner map; write its layout.
    Layout(LayoutArgs),
    /// Pixel missing rate after splatting versus translation distance (with ground-truth depth).
    MissingRate(MissingRateArgs),
    /// Draw the boundary and corner maps of every source and target view of a PNVS-format
    /// dataset (from its layouts and cameras) into its source_/target_boundary and _corner folders.
    LayoutMaps(LayoutMapsArgs),
    /// Synthesize the view from a moved camera with the learned networks (writes OUT, and with
    /// --cycle the view synthesized back at the source and the PSNR where both ways see).
    Synthesize(SynthesizeArgs),
    /// Depth (AbsRel, RMSE) and layout (corner error, 3D IoU) quality of the networks' estimates.
    EvalStructure(EvalStructureArgs),
    /// The networks' layout and depth on one panorama against a reference layout file (a real
    /// panorama with a hand-made layout): corner error, 3D IoU, and G_D against the reference
    /// layout depth on the upper half of the image.
    EvalReference(EvalReferenceArgs),
    /// Time the hot paths (memory copy, splat, layout maps, each network) and write their inputs
    /// and outputs as NumPy files for `scripts/bench.py`, which runs reference implementations
    /// on them and prints the comparison.
    Bench(BenchArgs),
}

#[derive(clap::Args)]
struct BenchArgs {
    /// Folder for the arrays and `pnvs.json`.
    #[arg(long)]
    out: PathBuf,
    /// Timed runs per figure (the median is reported).
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Panorama the networks run on.
    #[arg(long, default_value = "web/examples/bedroom.png")]
    panorama: PathBuf,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    models: Option<PathBuf>,
}

#[derive(clap::Args)]
struct EvalReferenceArgs {
    /// Panorama (PNG/JPEG, any 2:1 size).
    #[arg(long)]
    image: PathBuf,
    /// Its reference layout (layout.txt or HorizonNet JSON).
    #[arg(long)]
    layout: PathBuf,
    /// Camera height above the floor, metres.
    #[arg(long, default_value_t = 1.6)]
    camera_height: f64,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    models: Option<PathBuf>,
}

#[derive(clap::Args)]
struct SynthesizeArgs {
    /// Source panorama (PNG/JPEG, any 2:1 size); or a folder of them, or a PNVS split (its
    /// source_image/), for a batch.
    #[arg(long)]
    image: PathBuf,
    /// Camera translation X,Y,Z in metres (X right, Y forward, Z up); repeat for several views
    /// of each panorama (a batch).
    #[arg(long, required = true, value_parser = parse_vec3, allow_hyphen_values = true)]
    translation: Vec<DVec3>,
    /// Layout file (layout.txt or HorizonNet JSON); default: estimated by the networks.
    #[arg(long)]
    layout: Option<PathBuf>,
    /// Distance map of the panorama (16-bit PNG in millimetres, 0 = no reading, the panorama's
    /// size: a depth sensor's or a renderer's) in place of the depth network's estimate; for a
    /// batch, a folder of them named like the panoramas (a PNVS split's source_depth/). The
    /// full-resolution composite then splats with a sharper z-buffer (softmax, 0.1 m).
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Camera height above the floor, metres.
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT)]
    camera_height: f64,
    /// Networks folder (encoder.onnx, depth.onnx, upsample.onnx, synth.onnx, model.json) [default: the
    /// trained networks built into pnvs].
    #[arg(long)]
    models: Option<PathBuf>,
    /// Write the full-resolution composite (the source's resolution, at most 2048×1024: the
    /// splat of the source where it covers the view, the learned view elsewhere) instead of the
    /// networks' 256×128.
    #[arg(long)]
    full_resolution: bool,
    /// Output image; for a batch the output folder (OUT/{stem}_x{X}_y{Y}_z{Z}.png; views already
    /// there are skipped, so a stopped batch resumes).
    #[arg(short, long)]
    out: PathBuf,
    /// Also synthesize back at the source (OUT's stem + `_back.png`) and report the PSNR over
    /// the pixels visible both ways.
    #[arg(long)]
    cycle: bool,
    /// Batch: synthesize only shard K of M (panoramas i, in name order, with i mod M = K − 1),
    /// e.g. 2/4 — for array jobs of a batch scheduler.
    #[arg(long, default_value = "1/1", value_parser = parse_shard)]
    shard: (usize, usize),
    /// Batch: stop at the first panorama or view that fails instead of reporting it and going
    /// on.
    #[arg(long)]
    strict: bool,
    /// Batch: panoramas synthesized at once [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(clap::Args)]
struct EvalStructureArgs {
    /// Dataset folder of one set (repeat for several).
    #[arg(long, required = true)]
    data: Vec<PathBuf>,
    /// Split.
    #[arg(long, default_value = "val")]
    split: String,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    models: Option<PathBuf>,
    /// Downsample panoramas by this factor to the networks' size.
    #[arg(long, default_value_t = 1)]
    downsample: usize,
    /// At most this many sources per set.
    #[arg(long)]
    limit: Option<usize>,
}

#[derive(clap::Args)]
struct LayoutMapsArgs {
    /// Dataset folder of one set.
    data: PathBuf,
    /// Size of the maps, HxW (W = 2H).
    #[arg(long, default_value = "256x512", value_parser = parse_resolution)]
    resolution: Equirect,
    /// σ of the curves, pixels.
    #[arg(long, default_value_t = 1.5)]
    sigma: f64,
    /// World-to-camera axis mapping of the camera files, e.g. -y,x,z.
    #[arg(long, default_value = "x,y,z")]
    axes: Axes,
    /// Also the layout depth of the room fitted to these networks' layout of every source
    /// (`source_fitted_depth/`, at the networks' size, which --resolution must be): a model
    /// folder, or `shipped` for the built-in networks.
    #[arg(long, value_name = "MODELS")]
    fitted: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
enum MethodArg {
    /// Splat with ground-truth depth, holes black.
    Geometry,
    /// Splat with ground-truth depth, holes filled by push–pull.
    GeometryFill,
    /// `geometry-fill` at the renders' resolution, then scored at the evaluation size (the
    /// classical counterpart of the `-full` methods).
    GeometryFillFull,
    /// Splat with the layout depth of the room fitted to G_L's layout, holes filled by
    /// push–pull.
    LayoutFill,
    /// The learned pipeline without G_S: G_D's depth over the fitted room, splat, push–pull.
    DepthFill,
    /// The learned pipeline (--models) with its own depth and layout.
    Pnvs,
    /// The learned pipeline with the ground-truth depth.
    PnvsGtDepth,
    /// The learned pipeline with the ground-truth depth and layout.
    PnvsGtDepthLayout,
    /// `pnvs` composited at the renders' resolution with the splat of the source, then scored
    /// at the evaluation size.
    PnvsFull,
    /// `pnvs-gt-depth` composited with the splat of the source with its ground-truth depth.
    PnvsGtDepthFull,
}

#[derive(clap::Args)]
struct EvalArgs {
    /// Dataset folder of one set (repeat for easy and hard); labelled by its folder name.
    #[arg(long, required = true)]
    data: Vec<PathBuf>,
    /// Split to evaluate.
    #[arg(long, default_value = "val")]
    split: String,
    /// Methods (comma-separated).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "geometry,geometry-fill"
    )]
    methods: Vec<MethodArg>,
    /// Camera axes in terms of the dataset's world axes, e.g. -y,x,z.
    #[arg(long, default_value = "x,y,z")]
    axes: Axes,
    /// Stop at the first bad sample instead of reporting it and going on.
    #[arg(long)]
    strict: bool,
    /// At most this many targets per set.
    #[arg(long)]
    limit: Option<usize>,
    /// Downsample panoramas by this factor first (2: 512×1024 → 256×512, the paper's input).
    #[arg(long, default_value_t = 1)]
    downsample: usize,
    #[command(flatten)]
    zbuffer: ZBufferArgs,
    /// Per-image CSV output.
    #[arg(long)]
    csv: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long)]
    threads: Option<usize>,
    /// Folder of the learned methods' networks (encoder.onnx, depth.onnx, upsample.onnx, synth.onnx,
    /// model.json) [default: the trained networks built into pnvs].
    #[arg(long)]
    models: Option<PathBuf>,
    /// Suffix of the learned methods' names in the table (e.g. --tag=-no-prior for an ablation).
    #[arg(long, default_value = "", allow_hyphen_values = true)]
    tag: String,
}

#[derive(clap::Args)]
struct LayoutArgs {
    /// Boundary map B: RGB PNG (8 or 16 bit), channels wall–wall, ceiling–wall, floor–wall.
    #[arg(long)]
    boundary: PathBuf,
    /// Corner map C: grey PNG (8 or 16 bit).
    #[arg(long)]
    corner: PathBuf,
    /// Camera height above the floor, metres (sets the scale).
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT)]
    camera_height: f64,
    /// Output layout file.
    #[arg(short, long)]
    out: PathBuf,
    /// Write HorizonNet JSON instead of layout.txt.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct MetricsArgs {
    /// Reference image.
    #[arg(long)]
    reference: PathBuf,
    /// Image to score.
    #[arg(long)]
    image: PathBuf,
}

#[derive(clap::Args)]
struct MissingRateArgs {
    /// Dataset folder (sources with depth, layout and camera).
    #[arg(long)]
    data: PathBuf,
    /// Split whose sources to use.
    #[arg(long, default_value = "val")]
    split: String,
    /// Translation distances, metres (comma-separated).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "0.1,0.2,0.3,0.5,0.75,1.0,1.25,1.5,1.75,2.0"
    )]
    distances: Vec<f64>,
    /// Random directions per source and distance.
    #[arg(long, default_value_t = 3)]
    directions: usize,
    /// At most this many sources.
    #[arg(long)]
    limit: Option<usize>,
    /// Downsample panoramas by this factor first (2: 512×1024 → 256×512, the paper's input).
    #[arg(long, default_value_t = 1)]
    downsample: usize,
    /// CSV output (distance, upsampling, mean missing rate, count).
    #[arg(long)]
    csv: Option<PathBuf>,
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
    #[arg(long, default_value = "2")]
    samples: NonZeroU32,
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
        set: args.set.into(),
        scenes: args.scenes,
        seed: args.seed,
        grid: args.resolution,
        shard: args.shard,
        val_fraction: args.val_fraction,
        samples: args.samples,
        threads: threads(args.threads),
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

impl From<SetArg> for Set {
    fn from(set: SetArg) -> Self {
        match set {
            SetArg::Easy => Self::Easy,
            SetArg::Hard => Self::Hard,
        }
    }
}

impl From<MethodArg> for Method {
    fn from(method: MethodArg) -> Self {
        match method {
            MethodArg::Geometry => Self::Geometry,
            MethodArg::GeometryFill => Self::GeometryFill,
            MethodArg::GeometryFillFull => Self::GeometryFillFull,
            MethodArg::LayoutFill => Self::LayoutFill,
            MethodArg::DepthFill => Self::DepthFill,
            MethodArg::Pnvs => Self::Pnvs,
            MethodArg::PnvsGtDepth => Self::PnvsGtDepth,
            MethodArg::PnvsGtDepthLayout => Self::PnvsGtDepthLayout,
            MethodArg::PnvsFull => Self::PnvsFull,
            MethodArg::PnvsGtDepthFull => Self::PnvsGtDepthFull,
        }
    }
}

impl From<WeightDepthArg> for WeightDepth {
    fn from(depth: WeightDepthArg) -> Self {
        match depth {
            WeightDepthArg::Target => Self::Target,
            WeightDepthArg::Source => Self::Source,
        }
    }
}

/// Worker threads: the given count, else every core.
fn threads(given: Option<usize>) -> usize {
    given.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
}

/// Loads the networks of `dir`, naming it on failure.
fn load_models(dir: Option<&Path>) -> Result<Models> {
    match dir {
        Some(dir) => Models::load_dir(dir)
            .with_context(|| format!("cannot load the networks in {}", dir.display())),
        None => Models::shipped().context("cannot load the built-in networks"),
    }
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

/// How the splat resolves points landing on one target pixel.
#[derive(clap::Args)]
struct ZBufferArgs {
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
}

impl ZBufferArgs {
    /// The splat options these arguments select.
    fn options(&self) -> Result<SplatOptions> {
        for (name, value) in [("--d-max", self.d_max), ("--temperature", self.temperature)] {
            anyhow::ensure!(
                value.is_finite() && value > 0.0,
                "{name} must be a positive number of metres, not {value}"
            );
        }
        let zbuffer = match self.zbuffer {
            ZBufferArg::Soft => ZBuffer::Soft { d_max: self.d_max },
            ZBufferArg::Softmax => ZBuffer::Softmax {
                temperature: self.temperature,
            },
            ZBufferArg::Hard => ZBuffer::Hard,
        };
        Ok(SplatOptions {
            zbuffer,
            weight_depth: self.weight_depth.into(),
            ..SplatOptions::default()
        })
    }
}

#[derive(clap::Args)]
struct WarpArgs {
    /// Source panorama (PNG or JPEG, 2:1 equirectangular).
    #[arg(long)]
    image: PathBuf,
    /// Layout: Structured3D/HorizonNet layout.txt or HorizonNet JSON.
    #[arg(long)]
    layout: PathBuf,
    /// Camera height above the floor, metres [default: from --camera, else 1.6 m].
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
    #[command(flatten)]
    zbuffer: ZBufferArgs,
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

fn run_eval(args: EvalArgs) -> Result<()> {
    let methods: Vec<Method> = args.methods.iter().map(|&m| m.into()).collect();
    let models = if methods.iter().any(|m| m.needs_models()) {
        Some(std::sync::Arc::new(load_models(args.models.as_deref())?))
    } else {
        None
    };
    anyhow::ensure!(args.downsample >= 1, "--downsample must be at least 1");
    let spec = EvalSpec {
        data: args.data.clone(),
        split: args.split,
        methods: methods.clone(),
        axes: args.axes,
        strict: args.strict,
        limit: args.limit,
        downsample: args.downsample,
        settings: WarpSettings {
            splat: args.zbuffer.options()?,
            ..WarpSettings::default()
        },
        models,
        tag: args.tag.clone(),
    };
    let started = Instant::now();
    let (scores, bad) = eval::run(&spec, threads(args.threads))?;
    let sets: Vec<String> = args.data.iter().map(|d| samples::set_label(d)).collect();
    let labels: Vec<String> = methods.iter().map(|&m| spec.label(m)).collect();
    print!("{}", eval::table(&scores, &sets, &labels));
    println!(
        "{} bad samples, {:.1} s",
        bad.len(),
        started.elapsed().as_secs_f64()
    );
    if let Some(path) = &args.csv {
        files::save_text(path, &eval::csv(&scores))?;
        println!("per-image scores: {}", path.display());
    }
    Ok(())
}

fn run_synthesize(args: SynthesizeArgs) -> Result<()> {
    use pnvs_wasm::{DepthInput, LayoutInput, SceneLayout};
    if args.image.is_dir() || args.translation.len() > 1 {
        return run_batch(args);
    }
    anyhow::ensure!(
        !(args.cycle && args.depth.is_some()),
        "--cycle measures the networks' own depth: leave out --depth"
    );
    let models = load_models(args.models.as_deref())?;
    let full = image_io::read_panorama(&args.image)?;
    let height = CameraHeight::new(args.camera_height).context("--camera-height")?;
    let points = match &args.layout {
        Some(path) => Some(files::read_layout(path, full.grid()?)?.points),
        None => None,
    };
    let layout = points
        .as_deref()
        .map_or(SceneLayout::Estimated, SceneLayout::Points);
    let depth = args
        .depth
        .as_deref()
        .map(|path| pnvs_cli::batch::read_depth(path, &full))
        .transpose()?;
    let started = Instant::now();
    let scene = pnvs_cli::batch::scene(&models, &full, layout, depth.as_ref(), height)
        .with_context(|| {
            format!(
                "{}: {}",
                args.image.display(),
                if points.is_some() {
                    "the layout does not describe a room around the camera"
                } else {
                    "cannot prepare the panorama"
                }
            )
        })?;
    let save = |map: &FeatureMap, path: &Path| -> Result<()> {
        image_io::save(
            &image::DynamicImage::ImageRgb8(image_io::to_rgb8(map.view())?),
            path,
        )
    };
    let t = args.translation[0];
    if args.cycle {
        let image = models.fit_image(&full)?;
        let c = pnvs_cli::cycle::cycle(
            &models,
            &image,
            t,
            DepthInput::Network,
            LayoutInput::Room(scene.room()),
        )?;
        save(&c.there.image, &args.out)?;
        let back = sibling(&args.out, "back");
        save(&c.back.image, &back)?;
        let visible = c.visible.iter().filter(|&&v| v).count() as f64 / c.visible.len() as f64;
        println!(
            "cycle {} and back: {:.2} dB over {:.1} % of the pixels ({:.2} s); wrote {} and {}",
            Metres(t),
            c.psnr,
            100.0 * visible,
            started.elapsed().as_secs_f64(),
            args.out.display(),
            back.display()
        );
        return Ok(());
    }
    let image = if args.full_resolution {
        scene.view(&models, t)?.composite.image
    } else {
        scene.learned(&models, t)?.image
    };
    save(&image, &args.out)?;
    println!(
        "synthesized the view moved by {} ({}×{}) in {:.2} s: {}",
        Metres(t),
        image.width(),
        image.height(),
        started.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}

fn run_batch(args: SynthesizeArgs) -> Result<()> {
    use pnvs_cli::batch::{self, BatchSpec};
    anyhow::ensure!(
        args.layout.is_none() && !args.cycle,
        "--layout and --cycle take one panorama and one translation; a batch estimates each \
         panorama's layout"
    );
    if let Some(depth) = &args.depth {
        anyhow::ensure!(
            depth.is_dir() || (depth.is_file() && args.image.is_file()),
            "--depth {}: a batch takes a folder of distance maps named like the panoramas",
            depth.display()
        );
    }
    let spec = BatchSpec {
        inputs: batch::list_inputs(&args.image)?,
        translations: args.translation,
        out: args.out,
        shard: args.shard,
        strict: args.strict,
        full_resolution: args.full_resolution,
        camera_height: CameraHeight::new(args.camera_height).context("--camera-height")?,
        threads: threads(args.threads),
        depth: args.depth,
    };
    let models = load_models(args.models.as_deref())?;
    let report = batch::run(&spec, &models)?;
    for (path, error) in &report.failed {
        eprintln!("failed: {}: {error}", path.display());
    }
    println!(
        "{} panoramas: wrote {} views in {:.1} s ({:.2} views/s), {} already there: {}",
        report.panoramas,
        report.written,
        report.seconds,
        report.views_per_second(),
        report.existing,
        spec.out.display()
    );
    anyhow::ensure!(
        report.failed.is_empty(),
        "{} failures (listed above); the other views are written",
        report.failed.len()
    );
    Ok(())
}

fn run_bench(args: BenchArgs) -> Result<()> {
    let models = load_models(args.models.as_deref())?;
    let table = pnvs_cli::bench::run(&pnvs_cli::bench::BenchSpec {
        out: args.out.clone(),
        runs: args.runs,
        models: &models,
        panorama: args.panorama,
    })?;
    print!("{table}");
    println!("figures and arrays: {}", args.out.display());
    Ok(())
}

fn run_eval_reference(args: EvalReferenceArgs) -> Result<()> {
    let models = load_models(args.models.as_deref())?;
    let image = image_io::read_panorama(&args.image)?;
    let layout = files::read_layout(&args.layout, image.grid()?)?;
    let height = CameraHeight::new(args.camera_height).context("--camera-height")?;
    let s = structure::reference_scores(&models, &image, &layout.points, height)
        .with_context(|| format!("{}", args.layout.display()))?;
    let (w, h) = (image.width(), image.height());
    match s.corner_error {
        Some(e) => println!("corner error (median, {w}×{h} px): {e:.2}"),
        None => println!("corner error: no room fits the estimated layout"),
    }
    println!("3D IoU: {:.4}", s.iou_3d);
    println!(
        "depth AbsRel against the reference layout depth (upper half): G_D over the fitted room \
         {:.4}, G_D over the reference room {:.4}, the fitted room's layout depth {:.4}",
        s.depth_abs_rel, s.depth_abs_rel_reference, s.prior_abs_rel
    );
    Ok(())
}

fn run_eval_structure(args: EvalStructureArgs) -> Result<()> {
    let models = load_models(args.models.as_deref())?;
    let mut rows = Vec::new();
    for dir in &args.data {
        let scores =
            structure::structure_scores(&models, dir, &args.split, args.downsample, args.limit)?;
        rows.push((samples::set_label(dir), StructureSummary::of(&scores)));
    }
    print!("{}", structure::table(&rows));
    Ok(())
}

fn run_layout_maps(args: LayoutMapsArgs) -> Result<()> {
    let grid = args.resolution;
    let (w, h) = (grid.width(), grid.height());
    let started = Instant::now();
    let written = pnvs_cli::maps::write(&pnvs_cli::maps::MapsSpec {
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
        let (sources, unfitted) = pnvs_cli::maps::write_fitted(&args.data, grid, &models)?;
        println!(
            "drew the fitted layout depth of {sources} sources ({unfitted} without a fit, flat \
             prior) in {:.1} s",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(())
}

fn run_layout(args: LayoutArgs) -> Result<()> {
    let boundary = image_io::read_map(&args.boundary, 3)?;
    let corner = image_io::read_map(&args.corner, 1)?;
    let h = CameraHeight::new(args.camera_height).context("--camera-height")?;
    let fit = pnvs_core::fit_layout(
        boundary.view(),
        corner.view(),
        h,
        pnvs_core::FitOptions::default(),
    )
    .context("no room could be fitted to these maps")?;
    let grid = boundary.grid()?;
    let mut points = vec![pnvs_core::DVec2::ZERO; 2 * fit.room.corners().len()];
    fit.room.layout_points(grid, &mut points)?;
    let text = if args.json {
        layout::format_json(&points, grid, fit.room.ceiling_z() / h.get())
    } else {
        layout::format_txt(&points)
    };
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

fn run_metrics(args: MetricsArgs) -> Result<()> {
    let reference = image_io::read_panorama(&args.reference)?;
    let image = image_io::read_panorama(&args.image)?;
    let p = metrics::psnr(reference.view(), image.view())?;
    let s = metrics::ssim(reference.view(), image.view())?;
    println!("{{\"psnr\": {p:.6}, \"ssim\": {s:.8}}}");
    Ok(())
}

fn run_missing_rate(args: MissingRateArgs) -> Result<()> {
    anyhow::ensure!(args.downsample >= 1, "--downsample must be at least 1");
    let rates = missing_rate::measure(&MissingRateSpec {
        dir: &args.data,
        split: &args.split,
        distances: &args.distances,
        directions: args.directions,
        limit: args.limit,
        downsample: args.downsample,
    })?;
    print!("{}", missing_rate::table(&rates));
    if let Some(path) = &args.csv {
        files::save_text(path, &missing_rate::csv(&rates))?;
        println!("written: {}", path.display());
    }
    Ok(())
}

fn main() -> Result<()> {
    match Cli::parse().command {
        Command::Warp(args) => run_warp(args),
        Command::Dataset(args) => run_dataset(args),
        Command::Eval(args) => run_eval(args),
        Command::Metrics(args) => run_metrics(args),
        Command::Layout(args) => run_layout(args),
        Command::MissingRate(args) => run_missing_rate(args),
        Command::LayoutMaps(args) => run_layout_maps(args),
        Command::EvalReference(args) => run_eval_reference(args),
        Command::Synthesize(args) => run_synthesize(args),
        Command::EvalStructure(args) => run_eval_structure(args),
        Command::Bench(args) => run_bench(args),
    }
}
