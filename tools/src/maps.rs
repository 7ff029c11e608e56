//! Layout maps of a PNVS-format dataset: the boundary map B and the corner map C of every source
//! view and of every target view, drawn by pnvs-core from the source layout and the camera
//! height (the target's by moving the source room), so training and evaluation never need a
//! second copy of the geometry.
//!
//! Written next to the dataset's own folders as 8-bit PNGs at a chosen resolution:
//! `source_boundary/{scene}_{room}.png` (RGB: wall–wall, ceiling–wall, floor–wall),
//! `source_corner/{scene}_{room}.png` (grey), `target_boundary/{scene}_{room}_{i}.png`,
//! `target_corner/{scene}_{room}_{i}.png`.
//!
//! With them, the layout depth of every source — the distance to the room's walls, floor and
//! ceiling, the prior the depth network refines — as 16-bit millimetre PNGs:
//! `source_layout_depth/` from the true room and `source_perturbed_depth/` from the room with its
//! walls shifted and its ceiling moved (a fitted layout's typical errors, drawn deterministically
//! from the view's name), so the network learns to trust the layout only where it is right, and
//! `source_scaled_depth/` from the room with its walls moved by a factor of up to e^±0.3 (drawn
//! from the same stream: a large correction a person might give, for a G_D that reads the
//! room's trust).
//! With [`write_fitted()`], also `source_fitted_depth/`: the layout depth of the room fitted to
//! G_L's maps of the source (the networks' own estimate, post-processed by the core with the
//! true camera height; a flat prior where no room fits), the prior G_D meets in the pipeline.

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::{Context, Result, ensure};
use pnvs_core::{
    CameraHeight, CornerOptions, DVec2, DVec3, Equirect, FeatureMap, Room, Sigma, draw_boundaries,
    draw_corners,
};

use pnvs_formats::dataset::Axes;
use pnvs_pipeline::pipeline::prior_depth;
use pnvs_synth::Rng;

use crate::{files, image_io};

/// What [`write()`] draws.
#[derive(Clone, Debug)]
pub struct MapsSpec<'a> {
    /// The dataset folder (one set).
    pub dir: &'a Path,
    /// Grid of the written maps (any `W = 2H`, independent of the images' size).
    pub grid: Equirect,
    /// σ of the curves, pixels of `grid`.
    pub sigma: Sigma,
    /// World-to-camera axis mapping of the camera files.
    pub axes: Axes,
}

/// The maps of one room seen from one camera.
#[derive(Clone, Debug)]
pub struct LayoutMaps {
    /// Boundary map B, `3 × H × W`.
    pub boundary: FeatureMap,
    /// Corner map C, `1 × H × W`.
    pub corner: FeatureMap,
}

/// Draws B and C of `room` (already in the camera's frame) on `grid`.
///
/// # Errors
/// Only for a grid the maps cannot be allocated for.
pub fn draw(room: &Room, grid: Equirect, sigma: Sigma) -> Result<LayoutMaps> {
    let (h, w) = (grid.height() as usize, grid.width() as usize);
    let mut boundary = FeatureMap::zeros(3, h, w)?;
    let mut corner = FeatureMap::zeros(1, h, w)?;
    draw_boundaries(room, boundary.view_mut(), sigma)?;
    draw_corners(room, corner.view_mut(), sigma)?;
    Ok(LayoutMaps { boundary, corner })
}

/// `room` as a layout estimate might have it: every wall shifted along its normal by up to
/// `amount` of its distance, the plan turned by up to 2° and the ceiling moved by up to half of
/// `amount`; `room` itself when no perturbed polygon is a room around the camera.
#[must_use]
pub fn perturbed(room: &Room, rng: &mut Rng, amount: f64) -> Room {
    let corners = room.corners();
    let n = corners.len();
    let mut amount = amount;
    for _attempt in 0..6 {
        let turn = rng.range(-2.0, 2.0f64).to_radians();
        let (s, c) = turn.sin_cos();
        let rotate = |p: DVec2| DVec2::new(c * p.x - s * p.y, s * p.x + c * p.y);
        // Each wall as a line (point, direction), shifted along its normal.
        let lines: Vec<(DVec2, DVec2)> = (0..n)
            .map(|k| {
                let (a, b) = (rotate(corners[k]), rotate(corners[(k + 1) % n]));
                let d = (b - a).normalize();
                let normal = DVec2::new(-d.y, d.x);
                let distance = a.dot(normal).abs();
                (a + normal * distance * rng.range(-amount, amount), d)
            })
            .collect();
        // Corner k is where wall k − 1 meets wall k.
        let polygon: Option<Vec<DVec2>> = (0..n)
            .map(|k| {
                let (p, d) = lines[(k + n - 1) % n];
                let (q, e) = lines[k];
                let det = d.perp_dot(e);
                (det.abs() > 1e-9).then(|| p + d * ((q - p).perp_dot(e) / det))
            })
            .collect();
        let ceiling = room.ceiling_z() * (1.0 + rng.range(-amount, amount) / 2.0);
        if let Some(Ok(r)) = polygon.map(|p| Room::new(&p, room.floor_z(), ceiling)) {
            return r;
        }
        amount /= 2.0;
    }
    room.clone()
}

/// `room` with its walls moved `e^u` times as far from the camera, `u` drawn in
/// `[-amount, amount]`, the floor and the ceiling kept: a room as a person widening or narrowing
/// it would give it, which the image contradicts; `room` itself when the scaled polygon is not a
/// room.
#[must_use]
pub fn scaled(room: &Room, rng: &mut Rng, amount: f64) -> Room {
    let factor = rng.range(-amount, amount).exp();
    let corners: Vec<DVec2> = room.corners().iter().map(|&p| p * factor).collect();
    Room::new(&corners, room.floor_z(), room.ceiling_z()).unwrap_or_else(|_| room.clone())
}

/// A deterministic stream for a view name.
fn name_rng(name: &str) -> Rng {
    let hash = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    });
    Rng::stream(hash, 5)
}

fn save_maps(maps: &LayoutMaps, boundary: &Path, corner: &Path) -> Result<()> {
    image_io::save(
        &image::DynamicImage::ImageRgb8(image_io::to_rgb8(maps.boundary.view())?),
        boundary,
    )?;
    let (w, h) = (maps.corner.width() as u32, maps.corner.height() as u32);
    let data = maps.corner.as_slice();
    let grey = image::GrayImage::from_fn(w, h, |i, j| {
        let x = data[(j * w + i) as usize];
        image::Luma([(x.clamp(0.0, 1.0) * 255.0).round() as u8])
    });
    image_io::save(&image::DynamicImage::ImageLuma8(grey), corner)
}

/// The room of source view `source` (`{scene}_{room}`) in its camera frame, and its camera
/// position (metres, world frame).
///
/// # Errors
/// When a file is missing or malformed or the layout is not a room around the camera.
pub fn source_room(dir: &Path, source: &str) -> Result<(Room, DVec3)> {
    let image_path = dir.join(format!("source_image/{source}.png"));
    let (w, h) = image::image_dimensions(&image_path)
        .with_context(|| format!("cannot read {}", image_path.display()))?;
    let grid = Equirect::new(w, h).with_context(|| format!("{}", image_path.display()))?;
    let layout_path = dir.join(format!("source_layout/{source}.txt"));
    let layout = files::read_layout(&layout_path, grid)?;
    let camera = files::read_camera(&dir.join(format!("source_camera/{source}.txt")))?;
    let height = CameraHeight::new(camera.z)
        .with_context(|| format!("{source}: camera height {} m", camera.z))?;
    let room = Room::from_corners(grid, &layout.points, height, CornerOptions::default())
        .with_context(|| format!("{}: not a room around the camera", layout_path.display()))?;
    Ok((room, camera))
}

/// The sources listed in `train.txt` and `val.txt` of `dir` (`{scene}_{room}`), each with the
/// indices of its targets.
///
/// # Errors
/// When a split file is malformed or neither lists a sample.
fn sources_of(dir: &Path) -> Result<BTreeMap<String, Vec<usize>>> {
    let mut targets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for split in ["train", "val"] {
        if dir.join(format!("{split}.txt")).exists() {
            for entry in files::read_split(dir, split)? {
                targets.entry(entry.source()).or_default().push(entry.index);
            }
        }
    }
    ensure!(
        !targets.is_empty(),
        "{}: no train.txt or val.txt with samples",
        dir.display()
    );
    Ok(targets)
}

/// Draws and writes the maps of every source and target view listed in `train.txt` and `val.txt`;
/// returns how many views were written.
///
/// # Errors
/// On the first sample that cannot be read or drawn (its name is in the message), or a file that
/// cannot be written.
pub fn write(spec: &MapsSpec<'_>) -> Result<usize> {
    let targets = sources_of(spec.dir)?;
    for kind in ["source", "target"] {
        for what in [
            "boundary",
            "corner",
            "layout_depth",
            "perturbed_depth",
            "scaled_depth",
        ] {
            if kind == "target" && what.ends_with("depth") {
                continue;
            }
            let folder = spec.dir.join(format!("{kind}_{what}"));
            std::fs::create_dir_all(&folder)
                .with_context(|| format!("cannot create {}", folder.display()))?;
        }
    }
    let mut written = 0;
    for (source, indices) in &targets {
        let (room, camera) = source_room(spec.dir, source)?;
        let path =
            |kind: &str, what: &str, name: &str| spec.dir.join(format!("{kind}_{what}/{name}.png"));
        let maps = draw(&room, spec.grid, spec.sigma)?;
        save_maps(
            &maps,
            &path("source", "boundary", source),
            &path("source", "corner", source),
        )?;
        image_io::save_depth_mm(
            prior_depth(Some(&room), spec.grid.height() as usize)?.as_slice(),
            spec.grid,
            &path("source", "layout_depth", source),
        )?;
        let mut rng = name_rng(source);
        let off = perturbed(&room, &mut rng, 0.15);
        let wider = scaled(&room, &mut rng, 0.3);
        for (what, room) in [("perturbed_depth", &off), ("scaled_depth", &wider)] {
            image_io::save_depth_mm(
                prior_depth(Some(room), spec.grid.height() as usize)?.as_slice(),
                spec.grid,
                &path("source", what, source),
            )?;
        }
        written += 1;
        for index in indices {
            let name = format!("{source}_{index}");
            let target = files::read_camera(&spec.dir.join(format!("target_camera/{name}.txt")))?;
            let t = spec.axes.apply(target - camera);
            let moved = room
                .moved(t)
                .with_context(|| format!("{name}: the target camera is outside the room"))?;
            let maps = draw(&moved, spec.grid, spec.sigma)?;
            save_maps(
                &maps,
                &path("target", "boundary", &name),
                &path("target", "corner", &name),
            )?;
            written += 1;
        }
    }
    Ok(written)
}

/// Writes `source_fitted_depth/{source}.png` for every source listed in `train.txt` and
/// `val.txt`: the encoder of `models` over the source image, the room fitted to its maps with the
/// camera height of the source's camera file, and that room's layout depth at the networks' size
/// ([`pnvs_pipeline::pipeline::FLAT_PRIOR_M`] everywhere when no room fits, as in the pipeline). Returns how
/// many sources were written and how many of them had no fit.
///
/// # Errors
/// When `grid` is not the networks' size, on the first source that cannot be read or run (its
/// name is in the message), or a file that cannot be written.
pub fn write_fitted(
    dir: &Path,
    grid: Equirect,
    models: &pnvs_pipeline::Models,
) -> Result<(usize, usize)> {
    let networks = models.info().grid()?;
    ensure!(
        networks == grid,
        "the fitted layout depth is drawn at the networks' size {}x{}, not {}x{}",
        networks.height(),
        networks.width(),
        grid.height(),
        grid.width()
    );
    let sources = sources_of(dir)?;
    let folder = dir.join("source_fitted_depth");
    std::fs::create_dir_all(&folder)
        .with_context(|| format!("cannot create {}", folder.display()))?;
    let mut unfitted = 0;
    for source in sources.keys() {
        let mut run = || -> Result<FeatureMap> {
            let image = image_io::read_panorama(&dir.join(format!("source_image/{source}.png")))?;
            let camera = files::read_camera(&dir.join(format!("source_camera/{source}.txt")))?;
            let height = CameraHeight::new(camera.z)
                .with_context(|| format!("camera height {} m", camera.z))?;
            let fit = models.encode_and_fit(&image, height)?.1.ok();
            unfitted += usize::from(fit.is_none());
            Ok(models.layout_depth(fit.as_ref().map(|f| &f.room))?)
        };
        let depth = run().with_context(|| format!("{}: {source}", dir.display()))?;
        image_io::save_depth_mm(
            depth.as_slice(),
            grid,
            &folder.join(format!("{source}.png")),
        )?;
    }
    Ok((sources.len(), unfitted))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_perturbed_room_is_near_the_room_and_repeats_for_a_name() {
        let square = [
            DVec2::new(-2.0, -1.0),
            DVec2::new(3.0, -1.0),
            DVec2::new(3.0, 2.0),
            DVec2::new(-2.0, 2.0),
        ];
        let room = Room::new(&square, -1.5, 1.0).unwrap();
        let a = perturbed(&room, &mut name_rng("scene_00001_123456"), 0.15);
        let b = perturbed(&room, &mut name_rng("scene_00001_123456"), 0.15);
        assert_eq!(a, b);
        assert_ne!(a, room);
        for (p, q) in a.corners().iter().zip(room.corners()) {
            assert!((*p - *q).length() < 0.15 * 3.0 * 1.5, "{p} vs {q}");
        }
        assert!((a.ceiling_z() - 1.0).abs() <= 0.075 + 1e-12);
        assert_eq!(a.floor_z(), room.floor_z());
        // Scaled: every corner moved along its ray by one factor within e^±0.3, floor and
        // ceiling kept, the same for a name.
        let wider = scaled(&room, &mut name_rng("scene_00001_123456"), 0.3);
        assert_eq!(
            wider,
            scaled(&room, &mut name_rng("scene_00001_123456"), 0.3)
        );
        let factor = wider.corners()[0].length() / room.corners()[0].length();
        assert!(factor != 1.0 && ((-0.3f64).exp()..=0.3f64.exp()).contains(&factor));
        for (p, q) in wider.corners().iter().zip(room.corners()) {
            assert!((*p - *q * factor).length() < 1e-9, "{p} vs {q}");
        }
        assert_eq!(
            (wider.floor_z(), wider.ceiling_z()),
            (room.floor_z(), room.ceiling_z())
        );
    }

    #[test]
    fn maps_of_the_committed_sample_match_its_target_layouts() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/pnvs/hard");
        let (room, camera) = source_room(&dir, "scene_00000_809176").unwrap();
        let target =
            files::read_camera(&dir.join("target_camera/scene_00000_809176_0.txt")).unwrap();
        let moved = room.moved(target - camera).unwrap();
        let grid = Equirect::new(256, 128).unwrap();
        let maps = draw(&moved, grid, Sigma::default()).unwrap();
        // Every visible target corner of the stored layout lies on a bright pixel of C.
        let file =
            files::read_layout(&dir.join("target_layout/scene_00000_809176_0.txt"), grid).unwrap();
        let c = maps.corner.as_slice();
        let mut bright = 0;
        for p in &file.points {
            let (i, j) = (p.x.floor() as usize % 256, (p.y.floor() as usize).min(127));
            bright += usize::from(c[j * 256 + i] > 0.5);
        }
        assert!(
            bright >= file.points.len() / 2,
            "{bright} of {}",
            file.points.len()
        );
    }
}
