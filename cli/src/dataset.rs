//! The PNVS dataset format: writing the synthetic dataset and reading it back (ours or the real
//! one).
//!
//! ```text
//! DIR/train.txt, DIR/val.txt           one target per line: "scene room index"
//! DIR/source_image/{scene}_{room}.png  RGB panorama
//! DIR/source_depth/{scene}_{room}.png  16-bit distance in millimetres, 0 = no reading
//! DIR/source_camera/{scene}_{room}.txt "x y z", millimetres, z above the floor
//! DIR/source_layout/{scene}_{room}.txt layout.txt: "x y" per point, ceiling/floor per corner
//! DIR/target_image/{scene}_{room}_{index}.png, DIR/target_camera/… (3 targets per source)
//! extras of ours: target_depth/, target_layout/, source_visibility/, target_visibility/
//!   (one 0/1 per corner: visible from that camera)
//! ```

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail, ensure};
use pnvs_core::{DVec2, DVec3, Equirect, FeatureMap};
use pnvs_synth::{Rng, Scene, render};

use crate::image_io;
use crate::layout_file;

/// The translation range of a set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Set {
    /// 0.2–0.3 m.
    Easy,
    /// 1.0–2.0 m.
    Hard,
}

impl Set {
    /// Translation distance range, metres.
    #[must_use]
    pub const fn distances(self) -> (f64, f64) {
        match self {
            Self::Easy => (0.2, 0.3),
            Self::Hard => (1.0, 2.0),
        }
    }
}

/// What `pnvs dataset` writes.
#[derive(Clone, Debug)]
pub struct DatasetSpec {
    /// Output directory.
    pub out: PathBuf,
    /// Easy or hard targets.
    pub set: Set,
    /// Number of scenes (one room, one source, three targets each).
    pub scenes: usize,
    /// Seed of the whole dataset.
    pub seed: u64,
    /// Grid of every panorama.
    pub grid: Equirect,
    /// This shard, `(k, m)`: scenes `i` with `i mod m = k − 1`.
    pub shard: (usize, usize),
    /// Fraction of scenes in `val.txt` (the rest in `train.txt`), chosen by a hash of the scene.
    pub val_fraction: f64,
    /// Rays per pixel along each axis.
    pub samples: u32,
    /// Render threads.
    pub threads: usize,
    /// First scene index (so disjoint datasets can share a seed).
    pub first_scene: usize,
}

/// Targets per source view, as in PNVS.
pub const TARGETS: usize = 3;

/// Clearance of every camera from walls and furniture, metres.
const CLEARANCE: f64 = 0.3;

/// One source view and its targets, as planned before rendering.
#[derive(Clone, Debug)]
pub struct Plan {
    /// `scene_{i:05}`.
    pub scene: String,
    /// Room id (six digits).
    pub room: String,
    /// The scene.
    pub scene_data: Scene,
    /// Source camera, world frame, metres.
    pub source: DVec3,
    /// Target cameras.
    pub targets: Vec<DVec3>,
    /// Listed in val.txt rather than train.txt.
    pub val: bool,
}

/// The cameras of scene `index`: a source 1.2–1.8 m high and three targets at the set's distance
/// in random directions (elevation within ±15°), all clear of walls and furniture.
///
/// # Errors
/// When no valid cameras are found in the scene (it is then skipped).
pub fn plan(spec: &DatasetSpec, index: usize) -> Result<Plan> {
    let scene_seed = Rng::stream(spec.seed, index as u64).next_u64();
    let scene = Scene::generate(scene_seed);
    let mut rng = Rng::stream(scene_seed, 1 + spec.set as u64);
    let room = format!("{:06}", Rng::stream(scene_seed, 99).next_u64() % 1_000_000);
    let val = Rng::stream(scene_seed, 7).unit() < spec.val_fraction;
    let (lo, hi) = scene.bounds();
    let (dmin, dmax) = spec.set.distances();
    for _attempt in 0..400 {
        let source = DVec3::new(
            rng.range(lo.x, hi.x),
            rng.range(lo.y, hi.y),
            rng.range(1.2, 1.8),
        );
        if !scene.camera_free(source, CLEARANCE) {
            continue;
        }
        let mut targets = Vec::with_capacity(TARGETS);
        for _ in 0..100 {
            let (azimuth, elevation) = (
                rng.range(0.0, std::f64::consts::TAU),
                rng.range(-15.0f64, 15.0).to_radians(),
            );
            let dir = DVec3::new(
                azimuth.cos() * elevation.cos(),
                azimuth.sin() * elevation.cos(),
                elevation.sin(),
            );
            let t = source + dir * rng.range(dmin, dmax);
            if scene.camera_free(t, CLEARANCE) {
                targets.push(t);
                if targets.len() == TARGETS {
                    return Ok(Plan {
                        scene: format!("scene_{index:05}"),
                        room,
                        scene_data: scene,
                        source,
                        targets,
                        val,
                    });
                }
            }
        }
    }
    bail!("scene {index}: no source with {TARGETS} free targets")
}

fn write_text(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}

fn camera_text(p: DVec3) -> String {
    format!(
        "{:.1} {:.1} {:.1}\n",
        p.x * 1000.0,
        p.y * 1000.0,
        p.z * 1000.0
    )
}

fn visibility_text(visible: &[bool]) -> String {
    visible
        .iter()
        .map(|&v| if v { "1\n" } else { "0\n" })
        .collect()
}

/// Depth in metres to the 16-bit millimetre PNG convention (0 = no reading, saturating at 65.535 m).
fn depth_png(depth: &[f32], grid: Equirect) -> image::DynamicImage {
    let data: Vec<u16> = depth
        .iter()
        .map(|&d| {
            if d.is_finite() && d > 0.0 {
                (d * 1000.0).round().min(65535.0) as u16
            } else {
                0
            }
        })
        .collect();
    image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(grid.width(), grid.height(), data)
        .expect("size matches")
        .into()
}

/// Renders and writes one planned source and its targets.
///
/// # Errors
/// When a file cannot be written.
pub fn write_plan(spec: &DatasetSpec, plan: &Plan) -> Result<()> {
    let out = &spec.out;
    let name = format!("{}_{}", plan.scene, plan.room);
    let views = std::iter::once((name.clone(), plan.source, "source")).chain(
        plan.targets
            .iter()
            .enumerate()
            .map(|(k, &t)| (format!("{name}_{k}"), t, "target")),
    );
    for (file, camera, kind) in views {
        let view = render(
            &plan.scene_data,
            camera,
            spec.grid,
            spec.samples,
            spec.threads,
        )?;
        image_io::save(
            &image_io::to_rgb8(view.image.view())?.into(),
            &out.join(format!("{kind}_image/{file}.png")),
        )?;
        image_io::save(
            &depth_png(&view.depth, spec.grid),
            &out.join(format!("{kind}_depth/{file}.png")),
        )?;
        write_text(
            &out.join(format!("{kind}_camera/{file}.txt")),
            &camera_text(camera),
        )?;
        write_text(
            &out.join(format!("{kind}_layout/{file}.txt")),
            &layout_file::format_txt(&view.layout),
        )?;
        write_text(
            &out.join(format!("{kind}_visibility/{file}.txt")),
            &visibility_text(&view.visible),
        )?;
    }
    Ok(())
}

/// Writes the dataset (this shard of it), with a progress line on stderr. Returns the number of
/// panoramas written and the seconds it took.
///
/// # Errors
/// When the output cannot be written.
pub fn write(spec: &DatasetSpec) -> Result<(usize, f64)> {
    let (k, m) = spec.shard;
    ensure!(
        m >= 1 && (1..=m).contains(&k),
        "--shard {k}/{m}: need 1 ≤ K ≤ M"
    );
    for dir in [
        "source_image",
        "source_depth",
        "source_camera",
        "source_layout",
        "source_visibility",
        "target_image",
        "target_depth",
        "target_camera",
        "target_layout",
        "target_visibility",
    ] {
        std::fs::create_dir_all(spec.out.join(dir))
            .with_context(|| format!("cannot create {}", spec.out.join(dir).display()))?;
    }
    let started = Instant::now();
    let indices: Vec<usize> = (spec.first_scene..spec.first_scene + spec.scenes)
        .filter(|i| i % m == k - 1)
        .collect();
    let mut train = String::new();
    let mut val = String::new();
    let mut written = 0;
    for (done, &index) in indices.iter().enumerate() {
        match plan(spec, index) {
            Ok(p) => {
                write_plan(spec, &p)?;
                written += 1 + TARGETS;
                let list = if p.val { &mut val } else { &mut train };
                for t in 0..TARGETS {
                    writeln!(list, "{} {} {t}", p.scene, p.room).expect("writing to a String");
                }
            }
            Err(e) => eprintln!("\nskipped: {e:#}"),
        }
        progress(done + 1, indices.len(), written, started);
    }
    eprintln!();
    // Every shard writes its own part of the split lists; one shard alone writes the plain names.
    let suffix = if m == 1 {
        String::new()
    } else {
        format!(".shard-{k}-of-{m}")
    };
    write_text(&spec.out.join(format!("train{suffix}.txt")), &train)?;
    write_text(&spec.out.join(format!("val{suffix}.txt")), &val)?;
    Ok((written, started.elapsed().as_secs_f64()))
}

fn progress(done: usize, total: usize, panoramas: usize, started: Instant) {
    let elapsed = started.elapsed().as_secs_f64();
    let rate = panoramas as f64 / elapsed.max(1e-9);
    let eta = if done > 0 {
        elapsed / done as f64 * (total - done) as f64
    } else {
        0.0
    };
    let width = 30;
    let filled = done * width / total.max(1);
    eprint!(
        "\r[{}{}] {done}/{total} scenes, {rate:.2} panoramas/s, ETA {:.0} s   ",
        "#".repeat(filled),
        " ".repeat(width - filled),
        eta
    );
}

/// One evaluation sample: a source view and one of its targets, as read from disk.
#[derive(Clone, Debug)]
pub struct Sample {
    /// `{scene}_{room}_{index}`.
    pub name: String,
    /// Source panorama.
    pub source: FeatureMap,
    /// Source distance map, metres (`H·W`), 0 = no reading.
    pub source_depth: Vec<f32>,
    /// Source layout points.
    pub source_layout: Vec<DVec2>,
    /// Source camera, metres, dataset world frame.
    pub source_camera: DVec3,
    /// Target panorama.
    pub target: FeatureMap,
    /// Target camera, metres.
    pub target_camera: DVec3,
}

impl Sample {
    /// The camera translation in the source camera frame, with the axis mapping `axes`.
    #[must_use]
    pub fn translation(&self, axes: &Axes) -> DVec3 {
        axes.apply(self.target_camera - self.source_camera)
    }

    /// The source camera's height above the floor, metres (its `z`).
    #[must_use]
    pub fn camera_height(&self) -> f64 {
        self.source_camera.z
    }
}

/// How dataset world axes map to camera axes: each camera axis is a signed world axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axes([(usize, f64); 3]);

impl Axes {
    /// World axes equal to camera axes (our synthetic data).
    pub const IDENTITY: Self = Self([(0, 1.0), (1, 1.0), (2, 1.0)]);

    /// Parses `"x,y,z"`-style mappings such as `"-y,x,z"` (camera X = −world y, …).
    ///
    /// # Errors
    /// Unless the text names each of x, y, z once, optionally negated.
    pub fn parse(text: &str) -> Result<Self> {
        let parts: Vec<&str> = text.split(',').map(str::trim).collect();
        ensure!(
            parts.len() == 3,
            "axes {text:?}: expected three comma-separated axes like -y,x,z"
        );
        let mut out = [(0, 1.0); 3];
        let mut seen = [false; 3];
        for (slot, part) in out.iter_mut().zip(&parts) {
            let (sign, name) = match part.strip_prefix('-') {
                Some(rest) => (-1.0, rest),
                None => (1.0, part.strip_prefix('+').unwrap_or(part)),
            };
            let axis = match name {
                "x" => 0,
                "y" => 1,
                "z" => 2,
                _ => bail!("axes {text:?}: {part:?} is not ±x, ±y or ±z"),
            };
            ensure!(!seen[axis], "axes {text:?}: {name} appears twice");
            seen[axis] = true;
            *slot = (axis, sign);
        }
        Ok(Self(out))
    }

    /// Maps a world-frame vector to the camera frame.
    #[must_use]
    pub fn apply(&self, v: DVec3) -> DVec3 {
        let pick = |(axis, sign): (usize, f64)| v[axis] * sign;
        DVec3::new(pick(self.0[0]), pick(self.0[1]), pick(self.0[2]))
    }
}

/// A sample that could not be read, with the reason.
#[derive(Debug)]
pub struct BadSample {
    /// The sample's name (or the split file line).
    pub name: String,
    /// Why.
    pub error: anyhow::Error,
}

/// The `(scene_room, index)` pairs of a split file.
///
/// # Errors
/// When the file cannot be read or a line is not "scene room index".
pub fn read_split(dir: &Path, split: &str) -> Result<Vec<(String, usize)>> {
    let path = dir.join(format!("{split}.txt"));
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        if fields.is_empty() {
            continue;
        }
        let [scene, room, index] = fields.as_slice() else {
            bail!(
                "{}:{}: expected \"scene room index\", got {line:?}",
                path.display(),
                n + 1
            );
        };
        let index: usize = index
            .parse()
            .with_context(|| format!("{}:{}: bad target index {index:?}", path.display(), n + 1))?;
        out.push((format!("{scene}_{room}"), index));
    }
    Ok(out)
}

/// Reads a PNVS camera file ("x y z" in millimetres) as metres.
///
/// # Errors
/// When the file cannot be read or does not start with three finite numbers.
pub fn read_camera(path: &Path) -> Result<DVec3> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    let values: Vec<f64> = text
        .split_whitespace()
        .take(3)
        .map(|s| s.parse::<f64>().ok().filter(|v| v.is_finite()))
        .collect::<Option<_>>()
        .with_context(|| format!("{}: expected \"x y z\" in millimetres", path.display()))?;
    let [x, y, z] = values.as_slice() else {
        bail!("{}: expected three numbers \"x y z\"", path.display())
    };
    Ok(DVec3::new(*x, *y, *z) / 1000.0)
}

/// Reads one sample.
///
/// # Errors
/// A missing or unreadable file, an image of the wrong size, a bad camera or layout line.
pub fn read_sample(dir: &Path, source: &str, index: usize) -> Result<Sample> {
    let image = image_io::read_panorama(&dir.join(format!("source_image/{source}.png")))?;
    let grid = image.grid()?;
    let (w, h) = (image.width(), image.height());
    let depth = image_io::read_depth_mm(&dir.join(format!("source_depth/{source}.png")), w, h)?;
    let layout_path = dir.join(format!("source_layout/{source}.txt"));
    let layout = layout_file::read(&layout_path, grid)
        .with_context(|| format!("{}", layout_path.display()))?;
    let source_camera = read_camera(&dir.join(format!("source_camera/{source}.txt")))?;
    let name = format!("{source}_{index}");
    let target_path = dir.join(format!("target_image/{name}.png"));
    let target = image_io::read_panorama(&target_path)?;
    ensure!(
        target.width() == w && target.height() == h,
        "{}: {}×{}, the source is {w}×{h}",
        target_path.display(),
        target.width(),
        target.height()
    );
    let target_camera = read_camera(&dir.join(format!("target_camera/{name}.txt")))?;
    Ok(Sample {
        name,
        source: image,
        source_depth: depth,
        source_layout: layout.points,
        source_camera,
        target,
        target_camera,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_and_apply() {
        let a = Axes::parse("-y, x, z").unwrap();
        assert_eq!(
            a.apply(DVec3::new(1.0, 2.0, 3.0)),
            DVec3::new(-2.0, 1.0, 3.0)
        );
        assert_eq!(Axes::parse("x,y,z").unwrap(), Axes::IDENTITY);
        for bad in ["x,y", "x,x,z", "x,y,w", ""] {
            assert!(Axes::parse(bad).is_err(), "{bad}");
        }
    }
}
