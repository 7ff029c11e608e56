//! What several subcommands share: argument parsers, the z-buffer options, threads, the
//! networks.

use std::path::Path;

use anyhow::{Context, Result};
use clap::ValueEnum;
use pnvs_core::upright::Tilt;
use pnvs_core::{DVec3, Equirect, SplatOptions, WeightDepth, ZBuffer};
use pnvs_pipeline::{Models, Scene, SceneLayout};
use pnvs_tools::{batch, files, image_io, upright};

/// Camera height above the floor assumed when none is given, metres (a tripod at eye level).
pub const DEFAULT_CAMERA_HEIGHT: f64 = 1.6;

pub fn parse_resolution(s: &str) -> Result<Equirect, String> {
    let (h, w) = s
        .split_once('x')
        .ok_or_else(|| format!("expected HxW such as 512x1024, got {s:?}"))?;
    let (h, w) = (
        h.trim().parse::<u32>().map_err(|e| e.to_string())?,
        w.trim().parse::<u32>().map_err(|e| e.to_string())?,
    );
    Equirect::new(w, h).map_err(|e| e.to_string())
}

pub fn parse_vec3(s: &str) -> Result<DVec3, String> {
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

/// `--upright auto|off|PITCH,ROLL`.
pub fn parse_upright(s: &str) -> Result<upright::Mode, String> {
    match s {
        "auto" => Ok(upright::Mode::Auto),
        "off" => Ok(upright::Mode::Off),
        _ => {
            let (p, r) = s
                .split_once(',')
                .ok_or_else(|| format!("expected auto, off or PITCH,ROLL in degrees, got {s:?}"))?;
            let number = |x: &str| x.trim().parse::<f64>().map_err(|e| format!("{x:?}: {e}"));
            Tilt::from_degrees(number(p)?, number(r)?)
                .map(upright::Mode::Given)
                .map_err(|e| e.to_string())
        }
    }
}

/// The tilt of the panorama, for the commands that open a scene.
#[derive(clap::Args)]
pub struct UprightArgs {
    /// Straighten a tilted panorama first: `auto` takes the file's GPano pose, else finds the
    /// tilt from the room's straight edges (`pnvs upright`); `off` takes it as upright;
    /// `PITCH,ROLL` in degrees straightens by those. With --layout or --depth the panorama is
    /// taken as upright (those files describe it as it is) unless PITCH,ROLL is given.
    #[arg(long, value_parser = parse_upright, default_value = "auto", allow_hyphen_values = true)]
    pub upright: upright::Mode,
}

/// Reads the panorama at `path` and straightens it as `mode` says (`Off` where `as_given`:
/// a layout or depth file describes the panorama as it is), printing what was done.
pub fn read_upright(path: &Path, mode: upright::Mode, as_given: bool) -> Result<upright::Prepared> {
    let panorama = image_io::read_placed(path)?;
    if panorama.known.is_some() {
        println!(
            "{}: covers part of the sphere; placed in it, the rest filled for the networks and \
             left out of the layout fit",
            path.display()
        );
    }
    let mode = if as_given && mode == upright::Mode::Auto {
        upright::Mode::Off
    } else {
        mode
    };
    if let Some(hdr) = &panorama.hdr {
        println!(
            "{}: {}, exposure ×{:.3} for the networks (brightest value {:.1})",
            path.display(),
            hdr.format,
            hdr.tone.exposure(),
            hdr.tone.peak()
        );
    }
    let prepared = upright::prepare(panorama, mode)
        .with_context(|| format!("{}: cannot straighten it", path.display()))?;
    println!("{}: {}", path.display(), prepared.note);
    Ok(prepared)
}

/// Worker threads: the given count, else every core.
pub fn threads(given: Option<usize>) -> usize {
    given.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from))
}

/// Loads the networks of `dir`, naming it on failure.
pub fn load_models(dir: Option<&Path>) -> Result<Models> {
    match dir {
        Some(dir) => Models::load_dir(dir)
            .with_context(|| format!("cannot load the networks in {}", dir.display())),
        None => Models::shipped().context("cannot load the built-in networks"),
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum ZBufferArg {
    /// exp(−D/d_max), the paper's.
    Soft,
    /// exp(−(D − D_near)/τ).
    Softmax,
    /// Nearest pixel, nearest point.
    Hard,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum WeightDepthArg {
    /// Distance from the target camera.
    Target,
    /// Source depth D_s (the paper's Eq. 4 as written).
    Source,
}

/// How the splat resolves points landing on one target pixel.
#[derive(clap::Args)]
pub struct ZBufferArgs {
    /// Z-buffer.
    #[arg(long, value_enum, default_value = "soft")]
    pub zbuffer: ZBufferArg,
    /// d_max of the soft z-buffer, metres.
    #[arg(long, default_value_t = 10.0)]
    pub d_max: f32,
    /// Temperature of the softmax z-buffer, metres.
    #[arg(long, default_value_t = 0.1)]
    pub temperature: f32,
    /// Depth the z-buffer weighs.
    #[arg(long, value_enum, default_value = "target")]
    pub weight_depth: WeightDepthArg,
}

impl ZBufferArgs {
    /// The splat options these arguments select.
    pub fn options(&self) -> Result<SplatOptions> {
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

impl From<WeightDepthArg> for WeightDepth {
    fn from(depth: WeightDepthArg) -> Self {
        match depth {
            WeightDepthArg::Target => Self::Target,
            WeightDepthArg::Source => Self::Source,
        }
    }
}

/// The networks of `--models` ([`load_models`]) and the scene of the panorama at `image` with the
/// room of the layout file at `layout` (the networks' estimate without one) and the camera
/// height, metres, naming what fails; the panorama straightened as `mode` says first
/// ([`read_upright`]), so the scene and what is made from it are upright.
pub fn open_scene(
    models: Option<&Path>,
    image: &Path,
    layout: Option<&Path>,
    camera_height: f64,
    mode: upright::Mode,
) -> Result<(Models, Scene)> {
    let models = load_models(models)?;
    let prepared = read_upright(image, mode, layout.is_some())?;
    let hdr = prepared.hdr;
    let full = prepared.image;
    let height = pnvs_core::CameraHeight::new(camera_height).context("--camera-height")?;
    if let Some(known) = prepared.known {
        anyhow::ensure!(
            layout.is_none(),
            "{}: a layout file for a panorama that covers part of the sphere is not taken; its room \
             is estimated from what it covers",
            image.display()
        );
        let scene = pnvs_pipeline::placement::scene(&models, &full, &known, height)
            .with_context(|| format!("{}: cannot prepare the panorama", image.display()))?;
        return Ok((models, scene));
    }
    let points = match layout {
        Some(p) => Some(files::read_layout(p, full.grid()?)?.points),
        None => None,
    };
    let layout = points
        .as_deref()
        .map_or(SceneLayout::Estimated, SceneLayout::Points);
    let scene = batch::scene(&models, &full, layout, None, height)
        .with_context(|| format!("{}: cannot prepare the panorama", image.display()))?;
    Ok((models, with_hdr(scene, hdr.as_ref())?))
}

/// The scene carrying an HDR panorama's radiance ([`Scene::set_radiance`]).
pub fn with_hdr(mut scene: Scene, hdr: Option<&image_io::Hdr>) -> Result<Scene> {
    if let Some(hdr) = hdr {
        scene.set_radiance(&hdr.linear, hdr.tone)?;
    }
    Ok(scene)
}
