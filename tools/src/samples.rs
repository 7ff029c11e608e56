//! Reading PNVS-format samples (ours or the real dataset) for evaluation, and reducing them to
//! the size a method runs at.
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

use std::path::Path;

use anyhow::{Result, bail, ensure};
use pnvs_core::splat::{SEEN_TOLERANCE, seen_by_source};
use pnvs_core::{DVec2, DVec3, FeatureMap, FeatureMapRef, downsample_area, downsample_depth};
use pnvs_formats::dataset::{Axes, SplitEntry};

use crate::{files, image_io};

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
    /// Target distance map, metres (`H·W`, 0 = no reading), when the set has `target_depth/`.
    pub target_depth: Option<Vec<f32>>,
}

impl Sample {
    /// The camera translation in the source camera frame, with the axis mapping `axes`.
    #[must_use]
    pub fn translation(&self, axes: &Axes) -> DVec3 {
        axes.apply(self.target_camera - self.source_camera)
    }

    /// The source's distance map, one channel on the source's grid, metres.
    ///
    /// # Errors
    /// When the map's length is not the source's pixel count.
    pub fn source_depth_map(&self) -> Result<FeatureMap> {
        Ok(FeatureMap::from_vec(
            self.source_depth.clone(),
            1,
            self.source.height(),
            self.source.width(),
        )?)
    }

    /// The source camera's height above the floor, metres (its `z`).
    #[must_use]
    pub fn camera_height(&self) -> f64 {
        self.source_camera.z
    }

    /// Which target pixels the source camera sees (`None` without a target depth map):
    /// [`seen_by_source`] with [`SEEN_TOLERANCE`].
    ///
    /// # Errors
    /// When the panoramas are not on one equirectangular grid.
    pub fn seen(&self, axes: &Axes) -> Result<Option<Vec<bool>>> {
        let Some(target_depth) = &self.target_depth else {
            return Ok(None);
        };
        let grid = self.source.grid()?;
        ensure!(
            self.target.grid()? == grid && target_depth.len() == grid.pixels(),
            "{}: the target and its depth are not on the source's grid",
            self.name
        );
        let mut seen = vec![false; grid.pixels()];
        seen_by_source(
            &self.source_depth,
            grid,
            target_depth,
            self.translation(axes),
            SEEN_TOLERANCE,
            &mut seen,
        )?;
        Ok(Some(seen))
    }

    /// Reduces the sample by the whole factor `f` with the project's one downsampling rule
    /// ([`pnvs_core::resample`]): colour by area averaging, depth by the lower median of the
    /// valid readings, layout points by scaling.
    ///
    /// # Errors
    /// When the panorama size is not divisible by `f`, or `f` is 0 or over the depth limit.
    pub fn downsample(&mut self, f: usize) -> Result<()> {
        if f == 1 {
            return Ok(());
        }
        let (h, w) = (self.source.height(), self.source.width());
        if f == 0 || h % f != 0 || w % f != 0 {
            bail!("{}: {w}×{h} is not divisible by {f}", self.name);
        }
        let (nh, nw) = (h / f, w / f);
        let shrink = |image: &FeatureMap| -> Result<FeatureMap> {
            let mut out = FeatureMap::zeros(image.channels(), nh, nw)?;
            downsample_area(image.view(), out.view_mut())?;
            Ok(out)
        };
        self.source = shrink(&self.source)?;
        self.target = shrink(&self.target)?;
        let mut depth = FeatureMap::zeros(1, nh, nw)?;
        downsample_depth(
            FeatureMapRef::from_slice(&self.source_depth, 1, h, w)?,
            depth.view_mut(),
        )?;
        self.source_depth = depth.into_vec();
        if let Some(target_depth) = &self.target_depth {
            let mut depth = FeatureMap::zeros(1, nh, nw)?;
            downsample_depth(
                FeatureMapRef::from_slice(target_depth, 1, h, w)?,
                depth.view_mut(),
            )?;
            self.target_depth = Some(depth.into_vec());
        }
        for p in &mut self.source_layout {
            *p /= f as f64;
        }
        Ok(())
    }
}

/// The label of a set folder in tables and CSV: its last path component.
#[must_use]
pub fn set_label(dir: &Path) -> String {
    dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// A sample that could not be read, with the reason.
#[derive(Debug)]
pub struct BadSample {
    /// The sample's name (or the split file line).
    pub name: String,
    /// Why.
    pub error: anyhow::Error,
}

/// Which entries of a split to go through.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Per {
    /// Every target (what view synthesis is scored on).
    Target,
    /// One entry per source, its first target in the split (what depth and layout are scored
    /// on: they do not depend on the target).
    Source,
}

/// The entries of `split` in `dir` that an evaluation goes through, in split order: every
/// target or one per source, at most `limit`. The one way `eval`, `eval-structure` and
/// `missing-rate` walk a split.
///
/// # Errors
/// When the split file cannot be read.
pub fn entries(dir: &Path, split: &str, per: Per, limit: Option<usize>) -> Result<Vec<SplitEntry>> {
    let mut entries = files::read_split(dir, split)?;
    if per == Per::Source {
        entries.dedup_by(|a, b| (&a.scene, &a.room) == (&b.scene, &b.room));
    }
    if let Some(limit) = limit {
        entries.truncate(limit);
    }
    Ok(entries)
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
    let layout = files::read_layout(&dir.join(format!("source_layout/{source}.txt")), grid)?;
    let source_camera = files::read_camera(&dir.join(format!("source_camera/{source}.txt")))?;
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
    let target_camera = files::read_camera(&dir.join(format!("target_camera/{name}.txt")))?;
    let target_depth_path = dir.join(format!("target_depth/{name}.png"));
    let target_depth = target_depth_path
        .is_file()
        .then(|| image_io::read_depth_mm(&target_depth_path, w, h))
        .transpose()?;
    Ok(Sample {
        name,
        source: image,
        source_depth: depth,
        source_layout: layout.points,
        source_camera,
        target,
        target_camera,
        target_depth,
    })
}
