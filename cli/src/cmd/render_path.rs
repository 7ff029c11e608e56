//! `pnvs render-path`: the frames of a walk along a camera path, for a video.

use std::path::PathBuf;

use anyhow::{Context, Result};
use pnvs_core::Limits;
use pnvs_tools::files;
use pnvs_tools::render_path::{self, Projection};

use crate::common::{DEFAULT_CAMERA_HEIGHT, UprightArgs, open_scene, threads};

#[derive(clap::Args)]
pub struct RenderPathArgs {
    /// Source panorama (PNG/JPEG, any 2:1 size).
    #[arg(long)]
    pub image: PathBuf,
    /// Layout file (layout.txt or HorizonNet JSON); default: estimated by the networks.
    #[arg(long)]
    pub layout: Option<PathBuf>,
    /// Camera path: one keyframe per line, `x y z [yaw [pitch]]` (metres in the source camera
    /// frame, X right, Y forward, Z up; degrees, yaw 0 along +Y and 90 along +X), `#` comments,
    /// a line `closed` to return to the first keyframe.
    #[arg(long)]
    pub path: PathBuf,
    /// Output folder: OUT/frame_00000.png, … (frames already there are skipped, so a stopped
    /// run resumes).
    #[arg(short, long)]
    pub out: PathBuf,
    /// Frame size WxH of perspective frames, or `equirect` for moved panoramas at the source's
    /// resolution.
    #[arg(long, default_value = "1280x720")]
    pub size: String,
    /// Vertical field of view of perspective frames, degrees.
    #[arg(long, default_value_t = 75.0)]
    pub fov: f64,
    /// Frames per second.
    #[arg(long, default_value_t = 30.0)]
    pub fps: f64,
    /// Walking speed along the path, metres per second.
    #[arg(long, default_value_t = 0.5)]
    pub speed: f64,
    /// Camera height above the floor, metres.
    #[arg(long, default_value_t = DEFAULT_CAMERA_HEIGHT)]
    pub camera_height: f64,
    /// Networks folder [default: the trained networks built into pnvs].
    #[arg(long)]
    pub models: Option<PathBuf>,
    /// Frames rendered at once [default: all cores].
    #[arg(long)]
    pub threads: Option<usize>,
    #[command(flatten)]
    pub upright: UprightArgs,
}

fn projection(args: &RenderPathArgs) -> Result<Projection> {
    if args.size == "equirect" {
        return Ok(Projection::Equirect);
    }
    let parsed = args
        .size
        .split_once('x')
        .and_then(|(w, h)| Some((w.parse().ok()?, h.parse().ok()?)));
    let (width, height) = parsed.with_context(|| {
        format!(
            "--size {:?}: expected WxH such as 1280x720, or equirect",
            args.size
        )
    })?;
    Ok(Projection::Perspective {
        width,
        height,
        fov_y: args.fov.to_radians(),
    })
}

/// Runs `pnvs render-path`.
///
/// # Errors
/// A file that cannot be read (a path file's error names its line), a path that leaves the room,
/// a frame that cannot be written.
pub fn run(args: RenderPathArgs) -> Result<()> {
    anyhow::ensure!(
        args.fps.is_finite() && (1.0..=240.0).contains(&args.fps),
        "--fps {}: within 1..=240",
        args.fps
    );
    anyhow::ensure!(
        args.speed.is_finite() && args.speed > 0.0 && args.speed <= 10.0,
        "--speed {}: within (0, 10] metres per second",
        args.speed
    );
    let projection = projection(&args)?;
    let limits = Limits::DEFAULT;
    let path = pnvs_formats::path::parse(&files::read_text(&args.path, &limits)?, &limits)
        .with_context(|| format!("{}", args.path.display()))?;
    let poses = pnvs_formats::path::sample(&path, args.fps, args.speed)
        .with_context(|| format!("{}", args.path.display()))?;
    let (models, scene) = open_scene(
        args.models.as_deref(),
        &args.image,
        args.layout.as_deref(),
        args.camera_height,
        args.upright.upright,
    )?;
    let report = render_path::render(
        &scene,
        &models,
        &poses,
        projection,
        args.fps,
        &args.out,
        threads(args.threads),
    )?;
    println!(
        "{} frames ({:.1} s at {} fps): wrote {}, {} already there, in {:.1} s; make a video with\n  \
         ffmpeg -framerate {} -i {}/frame_%05d.png -c:v libx264 -pix_fmt yuv420p -crf 18 walk.mp4",
        report.frames,
        report.frames as f64 / args.fps,
        args.fps,
        report.written,
        report.existing,
        report.seconds,
        args.fps,
        args.out.display()
    );
    Ok(())
}
