//! Writing the synthetic dataset in the PNVS format (reading it back is [`crate::samples`], the
//! file formats are [`pnvs_formats::dataset`]).
//!
//! ```text
//! DIR/train.txt, DIR/val.txt           one target per line: "scene room index"
//! DIR/source_image/{scene}_{room}.png  RGB panorama
//! DIR/source_depth/{scene}_{room}.png  16-bit distance in millimetres, 0 = no reading
//! DIR/source_camera/{scene}_{room}.txt "x y z", millimetres, z above the floor
//! DIR/source_layout/{scene}_{room}.txt layout.txt: "x y" per point, ceiling/floor per corner
//! DIR/target_image/{scene}_{room}_{index}.png, DIR/target_camera/… (3 targets per source)
//! extras of ours: target_depth/, target_layout/, source_visibility/, target_visibility/
//!   (one 0/1 per corner: visible from that camera); with `--hdr`, source_radiance/ and
//!   target_radiance/ (Radiance HDR: the linear radiance before the tone map and the noise)
//! ```

use std::num::NonZeroU32;
use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use pnvs_core::{DVec3, Equirect};
use pnvs_formats::dataset::{SplitEntry, format_camera, format_split, format_visibility};
use pnvs_formats::layout::format_txt;
pub use pnvs_synth::Furnishing;
use pnvs_synth::{Rng, Scene, render};

use crate::shard::Shard;
use crate::{files, image_io};

/// The translation range of a set (`pnvs dataset --set`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Set {
    /// Targets 0.2–0.3 m from the source.
    Easy,
    /// Targets 1.0–2.0 m from the source.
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
    /// This shard of the scenes.
    pub shard: Shard,
    /// Fraction of scenes in `val.txt` (the rest in `train.txt`), chosen by a hash of the scene.
    pub val_fraction: f64,
    /// Rays per pixel along each axis.
    pub samples: NonZeroU32,
    /// Render threads.
    pub threads: usize,
    /// First scene index (so disjoint datasets can share a seed).
    pub first_scene: usize,
    /// The furniture the rooms hold.
    pub furnishing: Furnishing,
    /// Hang one to three mirrors in every room ([`Scene::with_mirrors`]; the rest of each room is
    /// the one it is without them).
    pub mirrors: bool,
    /// Also write each panorama's linear radiance (`{kind}_radiance/{file}.hdr`).
    pub hdr: bool,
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
    let scene = Scene::generate_with(scene_seed, spec.furnishing);
    let scene = if spec.mirrors {
        scene.with_mirrors(scene_seed)
    } else {
        scene
    };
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
            let t = source + random_direction(&mut rng) * rng.range(dmin, dmax);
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

/// A random direction of a camera move: azimuth uniform over the circle, elevation uniform
/// within ±15° (the targets of the dataset, the moves of `pnvs missing-rate`).
pub fn random_direction(rng: &mut Rng) -> DVec3 {
    let (azimuth, elevation) = (
        rng.range(0.0, std::f64::consts::TAU),
        rng.range(-15.0f64, 15.0).to_radians(),
    );
    DVec3::new(
        azimuth.cos() * elevation.cos(),
        azimuth.sin() * elevation.cos(),
        elevation.sin(),
    )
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
        let mut rgb = image_io::to_rgb8(view.image.view())?;
        if let Some(quality) = plan.scene_data.camera.jpeg_quality {
            rgb = image_io::jpeg_round_trip(&rgb, quality)?;
        }
        image_io::save(&rgb.into(), &out.join(format!("{kind}_image/{file}.png")))?;
        if spec.hdr {
            image_io::save_radiance(
                &view.radiance,
                pnvs_formats::radiance::HdrFormat::Radiance,
                &out.join(format!("{kind}_radiance/{file}.hdr")),
            )?;
        }
        image_io::save_depth_mm(
            &view.depth,
            spec.grid,
            &out.join(format!("{kind}_depth/{file}.png")),
        )?;
        files::save_text(
            &out.join(format!("{kind}_camera/{file}.txt")),
            &format_camera(camera),
        )?;
        files::save_text(
            &out.join(format!("{kind}_layout/{file}.txt")),
            &format_txt(&view.layout),
        )?;
        files::save_text(
            &out.join(format!("{kind}_visibility/{file}.txt")),
            &format_visibility(&view.visible),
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
    ]
    .into_iter()
    .chain(
        spec.hdr
            .then_some(["source_radiance", "target_radiance"])
            .into_iter()
            .flatten(),
    ) {
        std::fs::create_dir_all(spec.out.join(dir))
            .with_context(|| format!("cannot create {}", spec.out.join(dir).display()))?;
    }
    let started = Instant::now();
    let indices: Vec<usize> = (spec.first_scene..spec.first_scene + spec.scenes)
        .filter(|&i| spec.shard.holds(i))
        .collect();
    let mut train = Vec::new();
    let mut val = Vec::new();
    let mut written = 0;
    let bar = crate::progress::bar(indices.len(), "scenes", "dataset");
    for &index in &indices {
        match plan(spec, index) {
            Ok(p) => {
                write_plan(spec, &p)?;
                written += 1 + TARGETS;
                let list = if p.val { &mut val } else { &mut train };
                list.extend((0..TARGETS).map(|index| SplitEntry {
                    scene: p.scene.clone(),
                    room: p.room.clone(),
                    index,
                }));
            }
            Err(e) => bar.println(format!("skipped: {e:#}")),
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    // Every shard writes its own part of the split lists; one shard alone writes the plain names.
    let shard = spec.shard;
    let suffix = if shard.is_all() {
        String::new()
    } else {
        format!(".shard-{}-of-{}", shard.index(), shard.count())
    };
    files::save_text(
        &spec.out.join(format!("train{suffix}.txt")),
        &format_split(&train),
    )?;
    files::save_text(
        &spec.out.join(format!("val{suffix}.txt")),
        &format_split(&val),
    )?;
    Ok((written, started.elapsed().as_secs_f64()))
}
