//! One source panorama and its views from moved cameras: what the web page and
//! `pnvs synthesize` run.
//!
//! Once per panorama ([`Scene::new`]): fit it to the networks' grid, run the encoder, fit the
//! layout (or take the given one), estimate the depth over the room's layout depth, and cache
//! everything that does not depend on the camera — the 2× upsampled features and depth of the
//! splat, the source at the output and preview sizes with their depth. A corrected room
//! ([`Scene::set_points`]) re-runs only the depth network and what follows from the depth. Per
//! camera position:
//!
//! - [`Scene::preview`]: the geometric splat at [`PREVIEW_HEIGHT`] (the source at that size, one
//!   point per pixel) with push–pull filling, fast enough to follow a drag;
//! - [`Scene::learned`]: the learned view on the networks' grid;
//! - [`Scene::view`]: the learned view composited at full resolution (below).
//!
//! **The full-resolution composite.** The output has the source's resolution, at most
//! [`MAX_OUTPUT_HEIGHT`] rows. The source is splatted into it with the estimated depth
//! (edge-aware upsampled, [`pnvs_core::resample::upsample_depth`]), supersampled where the move
//! magnifies ([`pnvs_core::splat::splat_supersampled`]: the paper's splat of the 2× upsampled
//! source, with the four points of a pixel merged along each axis where they would land within
//! [`SUPERSAMPLE_SPACING`] target pixels of each other: 1.4 points per pixel instead of 4 for the
//! real bedroom moved by (0.4, 0.8, 0) m). With a given depth the source is 2× upsampled as in
//! the paper, every pixel four points, since the sharper z-buffer of [`composite_zbuffer`] weighs
//! each target pixel's points against the nearest one there and needs one on every pixel.
//!
//! Where the move magnifies a surface more than the points reach (a metre towards a bed below
//! the camera), the splat leaves cracks between them: surface the source saw. A mesh over the
//! depth ([`crack_mesh`], cut at its discontinuities) spans them, and each crack pixel takes the
//! source's colour where its ray meets the mesh ([`pnvs_core::mesh::fill_holes`]); the gaps
//! behind objects, which the source did not see, stay holes. With a given depth the mesh also
//! takes the pixels where a magnified surface's background shows through its sparse points
//! ([`FillMode::SeeThrough`]: +0.15 dB with the true depth on the held-out hard rooms). With the
//! estimate that scored the same, and over a magnified surface near the camera (a bed cover in
//! a synthetic room) the pixels between its sparse points took it while those holding one kept
//! the soft z-buffer's blend with the wall behind: a lattice. So the estimate fills holes only. With a given depth, the holes left
//! round the target's zenith and nadir, rows the target stretches round the panorama, are then
//! looked up along the room ([`FullSource::with_room`], [`pnvs_core::splat::fill_from_source`]).
//! Where the splat covers the target (`Σw >` [`HOLE_WEIGHT`], or filled) it is used, elsewhere
//! the learned view, bilinearly upsampled. The
//! weight of the splat, `α`, falls smoothly to zero at the holes' edges:
//! `α = s(clamp(2·box_r(covered) − 1, 0, 1))` inside the covered area and `0` in holes, with `box_r`
//! a box filter of radius `r = max(2, W/256)` px that wraps around the seam (and clamps at the
//! poles) and `s` the smoothstep — a ramp `r` px wide on the covered side of each hole edge, so no
//! rim of the splat's frayed border survives. `out = α·splat + (1 − α)·learned`.
//!
//! **Detail the estimate cannot place.** With the networks' estimate, `α` is also scaled by how
//! far the estimate's likely error would shift the splat's points: a point at distance `d` seen at
//! an angle `θ` from the move `t` shifts by `e·|t|·sin θ / d` radians when its distance is off by
//! the fraction `e` ([`ESTIMATE_ERROR`]), `σ` output pixels. A sharp detail shifted by a pixel or
//! more costs twice its contrast in squared error, where the learned view, drawn from the same
//! depth on the networks' grid, is smooth; so the splat keeps the share
//! `m + (1 − m) / (1 + σ²)` of the covered area, `m` [`LEAST_SPLAT_SHARE`]. After a short move
//! and along the move's axis the splat keeps nearly all of it; after a metre at 1024×512, about
//! half of what is seen across the move. A given depth is taken as exact.
//!
//! **HDR panoramas.** The networks see a tone-mapped copy ([`pnvs_core::tonemap`],
//! [`tone_mapped`]); [`Scene::set_radiance`] gives the scene the linear radiance too. The
//! composite then splats the radiance, brings the learned view back to radiance through the
//! inverse tone map, and blends the two linearly ([`Composite::radiance`]); what it shows
//! ([`Composite::image`], the stereo pair, the geometry) is that radiance tone-mapped again.

use std::borrow::Cow;

use pnvs_core::splat::SUPERSAMPLE_SPACING;
use pnvs_core::{
    CameraHeight, CornerOptions, DVec2, DVec3, Equirect, FeatureMap, FittedLayout, Room,
    SplatOptions, SplatOutput, ZBuffer, upsample_nearest_2x,
};

use crate::kernels::{join, push_pull, splat};
use crate::networks::check_panorama;
use crate::pipeline::move_in;
use crate::{
    Encoded, Estimate, LayoutInput, Models, PipelineError, Prepared, RoomTrust, Synthesis,
};
use pnvs_core::mesh::{Cut, FillMode, Mesh, depth_mesh, fill_holes};
use pnvs_core::resample::{
    fit, fit_depth, open_far_islands, snap_depth_edges, upsample_bilinear, upsample_depth_guided,
};
use pnvs_core::splat::ods::{Eye, splat_ods};
use pnvs_core::tonemap::ToneMap;

/// Largest output height of [`Scene::view`] (2048 × 1024).
pub const MAX_OUTPUT_HEIGHT: usize = 1024;

/// Height of [`Scene::preview`] (512 × 256).
pub const PREVIEW_HEIGHT: usize = 256;

pub use pnvs_core::splat::HOLE_WEIGHT;

/// The z-buffer of the full-resolution composite's splat for a depth map that was given (measured
/// or rendered, [`Scene::from_encoded`]): softmax splatting relative to the surface that owns each
/// pixel, temperature 0.1 m. The paper's soft z-buffer (`exp(−D/10 m)`, what the networks were
/// trained with and still get) weighs a point 1 m behind another at 0.9 of it, so at full
/// resolution the background shows through the edges of everything in front of it; this one
/// gives it `e^−10`. With the true depth it lifts the composite; with G_D's estimate, whose edges
/// are not where the image's are, it gains nothing and costs a second pass over the source, so
/// estimated depth keeps the paper's ([`composite_zbuffer`]; the figures are in
/// `models/MODEL_CARD.md`, the evaluation of `GIVEN_DEPTH_ZBUFFER`).
pub const GIVEN_DEPTH_ZBUFFER: ZBuffer = ZBuffer::Softmax { temperature: 0.1 };

/// The relative error of the networks' distance estimate that the composite allows for (module
/// docs, detail the estimate cannot place). Chosen on the held-out sets with
/// [`LEAST_SPLAT_SHARE`] (`models/MODEL_CARD.md`, "Detail the estimate cannot place"); G_D's
/// AbsRel there is 0.04–0.05, and its worst twentieth is off by 13 % or more.
pub const ESTIMATE_ERROR: f64 = 0.1;

/// The least share of the splat in the composite of the networks' estimate, where its likely
/// error shifts the splat's points by many pixels (module docs).
pub const LEAST_SPLAT_SHARE: f32 = 0.5;

/// The composite's z-buffer: [`GIVEN_DEPTH_ZBUFFER`] for a given depth map, the paper's soft one
/// for the networks' estimate.
///
/// # Examples
/// ```
/// use pnvs_core::ZBuffer;
/// assert_eq!(pnvs_pipeline::scene::composite_zbuffer(true), ZBuffer::Softmax { temperature: 0.1 });
/// assert_eq!(pnvs_pipeline::scene::composite_zbuffer(false), ZBuffer::Soft { d_max: 10.0 });
/// ```
#[must_use]
pub fn composite_zbuffer(depth_given: bool) -> ZBuffer {
    if depth_given {
        GIVEN_DEPTH_ZBUFFER
    } else {
        SplatOptions::default().zbuffer
    }
}

/// The source's layout.
#[derive(Clone, Copy, Debug)]
pub enum SceneLayout<'a> {
    /// Estimated by the networks and post-processed with the camera height.
    Estimated,
    /// Corner points in the file order (ceiling, floor per corner) on the grid of the image
    /// given to [`Scene::new`] — a layout file, or corners the user placed.
    Points(&'a [DVec2]),
}

/// One source panorama, encoded, with its room (module docs).
#[derive(Clone, Debug)]
pub struct Scene {
    height: CameraHeight,
    full: FeatureMap,
    /// The linear radiance at the output size and its tone map, for an HDR panorama.
    radiance: Option<(FeatureMap, ToneMap)>,
    full_source: FullSource,
    preview_source: FeatureMap,
    preview_depth: Vec<f32>,
    encoded: Encoded,
    prepared: Prepared,
    room: Room,
    points: Vec<DVec2>,
    /// The fitted room while it is the scene's room (`None` once corrected or given).
    fitted: Option<FittedLayout>,
    /// The fitted room and its points, kept through corrections: a correction undone to those
    /// points is the estimate again.
    estimate: Option<(Vec<DVec2>, FittedLayout)>,
    /// The source's distance map, metres (given, or G_D's on the network grid).
    depth: FeatureMap,
    /// Whether `depth` was given (it then does not change with the room).
    depth_given: bool,
}

/// [`Scene::preview`]'s result, `PREVIEW_HEIGHT × 2·PREVIEW_HEIGHT`.
#[derive(Clone, Debug)]
pub struct Preview {
    /// The splat with its holes filled by push–pull, `3 × H × W` in `[0, 1]`.
    pub image: FeatureMap,
    /// `true` where the splat left a hole.
    pub holes: Vec<bool>,
}

/// [`Scene::view`]'s result: the learned view and its full-resolution composite.
#[derive(Clone, Debug)]
pub struct View {
    /// The learned view on the networks' grid, with the maps it was made from.
    pub learned: Synthesis,
    /// The composite at full resolution.
    pub composite: Composite,
}

/// The full-resolution composite of a learned view (module docs): [`FullSource::composite`].
#[derive(Clone, Debug)]
pub struct Composite {
    /// The composite, `3 × H × W` in `[0, 1]` (an HDR scene's radiance tone-mapped).
    pub image: FeatureMap,
    /// The composite as linear radiance, for an HDR scene ([`Scene::set_radiance`]).
    pub radiance: Option<FeatureMap>,
    /// The splat of the source, holes black, in `[0, 1]`.
    pub geometry: FeatureMap,
    /// `true` where the splat left a hole.
    pub holes: Vec<bool>,
    /// The weight `α` of the splat in the composite.
    pub alpha: Vec<f32>,
    /// The splat's z-buffer: distance of the nearest point per pixel, metres (`0` in holes).
    pub depth: Vec<f32>,
}

/// What the full-resolution composite splats: the source at the output size with its depth,
/// supersampled where the move magnifies, or 2× upsampled (module docs).
#[derive(Clone, Debug)]
pub struct FullSource {
    height: usize,
    /// What is splatted: display values, or linear radiance with `tone`; at the output size when
    /// `supersampled`, else 2× upsampled.
    source: FeatureMap,
    /// The distance map on `source`'s grid, metres.
    depth: Vec<f32>,
    supersampled: bool,
    zbuffer: ZBuffer,
    tone: Option<ToneMap>,
    /// The room the splat's holes look back into the source along
    /// ([`pnvs_core::splat::fill_from_source`]), when known.
    room: Option<Room>,
    /// The relative error of the depth, for the splat's share of the composite (module docs);
    /// `None` for a depth taken as exact.
    depth_error: Option<f64>,
    /// The mesh over the depth that fills the splat's cracks ([`crack_mesh`]), and which pixels
    /// it fills: for a given depth also those a magnified surface's background shows through
    /// ([`FillMode::SeeThrough`]); for the estimate the holes only (module docs).
    mesh: Mesh,
    fill: FillMode,
}

impl FullSource {
    /// From a panorama at the output size (`3 × H × W`) and a distance map of any 2:1 size
    /// (metres; resampled with [`fit_depth`]), splatted through `zbuffer`
    /// ([`composite_zbuffer`]).
    ///
    /// # Errors
    /// [`PipelineError::Input`] for maps that are not 2:1 panoramas.
    pub fn new(
        source: &FeatureMap,
        depth: &FeatureMap,
        zbuffer: ZBuffer,
    ) -> Result<Self, PipelineError> {
        check_panorama(source)?;
        let height = source.height();
        let depth = fit_depth(depth, 2 * height)?;
        let mesh = crack_mesh(&depth, None)?;
        Ok(Self {
            height,
            source: upsampled_2x(source)?,
            depth: depth.into_vec(),
            supersampled: false,
            zbuffer,
            tone: None,
            room: None,
            depth_error: None,
            mesh,
            fill: FillMode::SeeThrough,
        })
    }

    /// The same source with `room` (source camera frame) to fill the splat's holes from where
    /// the source sees its surface ([`pnvs_core::splat::fill_from_source`]); `None` leaves them
    /// to the learned view.
    #[must_use]
    pub fn with_room(mut self, room: Option<&Room>) -> Self {
        self.room = room.cloned();
        self
    }

    /// From a panorama at the output size (`3 × H × W`) and the networks' distance estimate on
    /// their grid, with the room it was refined from and the panorama on that grid, splatted
    /// supersampled through the paper's soft z-buffer. The estimate's edges are sharpened before
    /// it is upsampled ([`sharpen_estimate`]), so no point floats between an object and the wall
    /// behind it, and the edges follow the panorama's at the output size. The composite gives
    /// the learned view a share where the estimate's likely error would misplace the splat's
    /// detail (module docs).
    ///
    /// # Errors
    /// [`PipelineError::Input`] for maps that are not 2:1 panoramas or a `guide` whose size is
    /// not the estimate's.
    pub fn estimated(
        source: &FeatureMap,
        depth: &FeatureMap,
        room: Option<&Room>,
        guide: &FeatureMap,
    ) -> Result<Self, PipelineError> {
        check_panorama(source)?;
        let depth = sharpen_estimate(depth, room, guide, source)?;
        let mesh = crack_mesh(&depth, room)?;
        Ok(Self {
            height: source.height(),
            source: source.clone(),
            depth: depth.into_vec(),
            supersampled: true,
            zbuffer: composite_zbuffer(false),
            tone: None,
            // The supersampled splat leaves few holes but disocclusions, and at their edges the
            // estimate is least sure which side a pixel belongs to: looking back along the room
            // moved `pnvs-full` by −0.01 dB (`models/MODEL_CARD.md`), so only a given depth does.
            room: None,
            depth_error: Some(ESTIMATE_ERROR),
            mesh,
            fill: FillMode::Holes,
        })
    }

    /// Makes the source splat linear radiance (`3 × H × W` at the output size, the display
    /// source's `tone` inverse) in place of display values (module docs, HDR panoramas).
    ///
    /// # Errors
    /// [`PipelineError::Input`] for a map that is not RGB at the output size; the source is then
    /// unchanged.
    pub fn set_radiance(
        &mut self,
        linear: &FeatureMap,
        tone: ToneMap,
    ) -> Result<(), PipelineError> {
        check_panorama(linear)?;
        if linear.height() != self.height {
            return Err(PipelineError::Input(format!(
                "a radiance map of {} rows for an output of {}",
                linear.height(),
                self.height
            )));
        }
        self.source = if self.supersampled {
            linear.clone()
        } else {
            upsampled_2x(linear)?
        };
        self.tone = Some(tone);
        Ok(())
    }

    /// The tone map of an HDR source ([`FullSource::set_radiance`]).
    #[must_use]
    pub fn tone(&self) -> Option<ToneMap> {
        self.tone
    }

    /// A map of what this source splats, as display values: tone-mapped for an HDR source.
    fn shown(&self, mut map: FeatureMap) -> FeatureMap {
        if let Some(tone) = self.tone {
            for x in map.as_mut_slice() {
                *x = tone.display(*x);
            }
        }
        map
    }

    /// The output grid's height.
    #[must_use]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The splat of the source alone into the camera moved by `translation` through `zbuffer`
    /// (the composite's geometry with another z-buffer): the image, holes black, and the hole
    /// mask.
    ///
    /// # Errors
    /// [`PipelineError::Geometry`] for a translation or z-buffer the splat refuses.
    pub fn geometry(
        &self,
        translation: DVec3,
        zbuffer: ZBuffer,
    ) -> Result<(FeatureMap, Vec<bool>), PipelineError> {
        let (image, holes, _) = self.splat(translation, zbuffer)?;
        Ok((self.shown(image), holes))
    }

    /// The splat of the source into the camera moved by `translation` through `zbuffer`:
    /// supersampled for the soft z-buffer; the others weigh each target pixel's points against
    /// its nearest one, which needs points on every pixel, so they splat the 2× upsampled source.
    fn splat(
        &self,
        translation: DVec3,
        zbuffer: ZBuffer,
    ) -> Result<(FeatureMap, Vec<bool>, Vec<f32>), PipelineError> {
        let h = self.height;
        let mut out = if !self.supersampled {
            splat_into(&self.source, &self.depth, translation, h, zbuffer, None)?
        } else if matches!(zbuffer, ZBuffer::Soft { .. }) {
            let spacing = Some(SUPERSAMPLE_SPACING);
            splat_into(&self.source, &self.depth, translation, h, zbuffer, spacing)?
        } else {
            let (source, depth) = self.upsampled()?;
            splat_into(&source, &depth, translation, h, zbuffer, None)?
        };
        let (image, holes, zbuf) = &mut out;
        fill_holes(
            &self.mesh,
            self.source.view(),
            translation,
            image.view_mut(),
            holes,
            zbuf,
            self.fill,
        )?;
        self.fill_seen_holes(translation, &mut out)?;
        Ok(out)
    }

    /// Fills the holes of a splat that the source sees on the room's surface (module docs):
    /// their colours looked up in the source, their z-buffer the room's distance.
    fn fill_seen_holes(
        &self,
        translation: DVec3,
        (image, holes, zbuffer): &mut (FeatureMap, Vec<bool>, Vec<f32>),
    ) -> Result<(), PipelineError> {
        let Some(room) = &self.room else {
            return Ok(());
        };
        if !holes.contains(&true) {
            return Ok(());
        }
        // A move out of the room has no surface to look along; the callers refuse it first.
        let Ok(moved) = room.moved(translation) else {
            return Ok(());
        };
        let mut surface = FeatureMap::zeros(1, image.height(), image.width())?;
        moved.layout_depth(surface.view_mut())?;
        let before = holes.clone();
        pnvs_core::splat::fill_from_source(
            self.source.view(),
            &self.depth,
            surface.as_slice(),
            translation,
            pnvs_core::splat::FILL_TOLERANCE,
            image.view_mut(),
            holes,
        )?;
        for ((z, (&was, &is)), &d) in zbuffer
            .iter_mut()
            .zip(before.iter().zip(holes.iter()))
            .zip(surface.as_slice())
        {
            if was && !is {
                *z = d;
            }
        }
        Ok(())
    }

    /// The source and its depth 2× upsampled, as the paper splats them.
    fn upsampled(&self) -> Result<(Cow<'_, FeatureMap>, Cow<'_, [f32]>), PipelineError> {
        if !self.supersampled {
            return Ok((Cow::Borrowed(&self.source), Cow::Borrowed(&self.depth)));
        }
        let h = self.height;
        let depth = FeatureMap::from_vec(self.depth.clone(), 1, h, 2 * h)?;
        Ok((
            Cow::Owned(upsampled_2x(&self.source)?),
            Cow::Owned(upsampled_2x(&depth)?.into_vec()),
        ))
    }

    /// The omnidirectional stereo pair of the source seen from its own position
    /// ([`pnvs_core::splat::ods`]): each eye's panorama at the output size, the source (2×
    /// upsampled, as the paper splats it) splatted from the eye's point on the viewing circle
    /// of diameter `ipd` metres, its disocclusions (the slivers behind objects one eye sees and
    /// the centre does not) filled by push–pull; top-bottom, left eye on top, `3 × 2H × W`, in
    /// `[0, 1]` (an HDR source's radiance tone-mapped).
    ///
    /// # Errors
    /// [`PipelineError::Geometry`] for an `ipd` outside `(0, 1]` metres.
    pub fn stereo(&self, ipd: f64) -> Result<FeatureMap, PipelineError> {
        Ok(self.shown(self.stereo_splat(ipd)?))
    }

    /// [`FullSource::stereo`] as linear radiance, for an HDR source (`None` for another).
    ///
    /// # Errors
    /// As [`FullSource::stereo`].
    pub fn stereo_radiance(&self, ipd: f64) -> Result<Option<FeatureMap>, PipelineError> {
        if self.tone.is_none() {
            return Ok(None);
        }
        self.stereo_splat(ipd).map(Some)
    }

    /// The stereo pair in the values the source splats.
    fn stereo_splat(&self, ipd: f64) -> Result<FeatureMap, PipelineError> {
        let (h, w) = (self.height, 2 * self.height);
        let plane = h * w;
        let mut out = FeatureMap::zeros(3, 2 * h, w)?;
        let (source, depth) = self.upsampled()?;
        for (k, eye) in [Eye::Left, Eye::Right].into_iter().enumerate() {
            let mut image = FeatureMap::zeros(3, h, w)?;
            let (mut weights, mut zbuf) = (vec![0.0; plane], vec![0.0; plane]);
            splat_ods(
                source.view(),
                &depth,
                ipd,
                eye,
                SplatOutput {
                    features: image.view_mut(),
                    weights: &mut weights,
                    depth: &mut zbuf,
                },
                SplatOptions {
                    zbuffer: self.zbuffer,
                    ..SplatOptions::default()
                },
            )?;
            let holes: Vec<bool> = weights.iter().map(|&w| w <= HOLE_WEIGHT).collect();
            push_pull(&mut image, &holes)?;
            let data = out.as_mut_slice();
            for (c, eye_plane) in image.as_slice().chunks_exact(plane).enumerate() {
                // Channel c of the top-bottom image: the left eye's rows, then the right eye's.
                let at = c * 2 * plane + k * plane;
                data[at..at + plane].copy_from_slice(eye_plane);
            }
        }
        Ok(out)
    }

    /// The distance map the composite splats (sharpened and upsampled for an estimate),
    /// reduced or resampled to `height × 2·height` with [`fit_depth`]: the lower median of each
    /// block, a reading of one side of an edge and never a point between the two, so a mesh over
    /// it can cut its triangles at the edges.
    ///
    /// # Errors
    /// [`PipelineError::Input`] for a zero or too large `height`.
    pub fn depth_at(&self, height: usize) -> Result<FeatureMap, PipelineError> {
        if height == 0 || height > 2 * self.height {
            return Err(PipelineError::Input(format!(
                "a depth map of {height} rows: at most {} for this panorama",
                2 * self.height
            )));
        }
        let rows = self.source.height();
        let depth = FeatureMap::from_vec(self.depth.clone(), 1, rows, 2 * rows)?;
        Ok(fit_depth(&depth, height)?)
    }

    /// Composites `learned` (any 2:1 size: upsampled bilinearly, or area-averaged down for an
    /// output smaller than the networks' grid) with the splat of the source into the camera
    /// moved by `translation` (module docs).
    ///
    /// # Errors
    /// [`PipelineError::Input`] for a learned view that is not 2:1 RGB,
    /// [`PipelineError::Geometry`] for a translation the splat refuses.
    pub fn composite(
        &self,
        learned: &FeatureMap,
        translation: DVec3,
    ) -> Result<Composite, PipelineError> {
        check_panorama(learned)?;
        self.blend(learned, self.covered(translation)?)
    }

    /// What the composite takes from the splat alone (no learned view yet): the splat, its
    /// holes and z-buffer, and the feathered weight `α`.
    fn covered(&self, translation: DVec3) -> Result<Covered, PipelineError> {
        let (h, w) = (self.height, 2 * self.height);
        let (geometry, holes, depth) = self.splat(translation, self.zbuffer)?;
        let mut alpha = feather(&holes, h, w, (w / 256).max(2))?;
        if let Some(error) = self.depth_error {
            share_by_parallax(&mut alpha, &depth, translation, error, geometry.grid()?)?;
        }
        Ok(Covered {
            geometry,
            holes,
            depth,
            alpha,
        })
    }

    /// The composite of a checked `learned` view with the splat's `covered` part.
    fn blend(&self, learned: &FeatureMap, covered: Covered) -> Result<Composite, PipelineError> {
        let (h, w) = (self.height, 2 * self.height);
        let Covered {
            geometry,
            holes,
            depth,
            alpha,
        } = covered;
        let mut image = if learned.height() > h {
            fit(learned, h)?
        } else {
            let mut up = FeatureMap::zeros(3, h, w)?;
            upsample_bilinear(learned.view(), up.view_mut())?;
            up
        };
        if let Some(tone) = self.tone {
            for x in image.as_mut_slice() {
                *x = tone.linear(*x);
            }
        }
        let plane = h * w;
        // Display values stay within [0, 1]; radiance only above zero.
        let top = if self.tone.is_some() { f32::MAX } else { 1.0 };
        for (c, out) in image.as_mut_slice().chunks_exact_mut(plane).enumerate() {
            let geo = &geometry.as_slice()[c * plane..(c + 1) * plane];
            for ((o, &g), &a) in out.iter_mut().zip(geo).zip(&alpha) {
                *o = (a * g + (1.0 - a) * *o).clamp(0.0, top);
            }
        }
        let (image, radiance) = match self.tone {
            Some(_) => (self.shown(image.clone()), Some(image)),
            None => (image, None),
        };
        Ok(Composite {
            image,
            radiance,
            geometry: self.shown(geometry),
            holes,
            alpha,
            depth,
        })
    }
}

/// The part of a composite that does not depend on the learned view ([`FullSource::covered`]).
struct Covered {
    geometry: FeatureMap,
    holes: Vec<bool>,
    depth: Vec<f32>,
    alpha: Vec<f32>,
}

/// Rows of the mesh that fills the composite's cracks ([`crack_mesh`]; the output's own rows
/// when it has fewer).
pub const CRACK_MESH_ROWS: usize = 256;

/// Where the mesh that fills the composite's cracks is cut ([`crack_mesh`]).
pub const CRACK_CUT: Cut = Cut {
    edge: 0.1,
    strong: 0.1,
};

/// The mesh over a composite's depth (at the output size) that fills the cracks of its splat
/// ([`pnvs_core::mesh::fill_holes`]): [`mesh_over`] at most [`CRACK_MESH_ROWS`] rows of the
/// depth's lower block medians, cut against `room`'s layout depth as [`CRACK_CUT`] says.
///
/// # Errors
/// As [`mesh_over`]; [`PipelineError::Input`] for a depth that is not 2:1.
pub fn crack_mesh(depth: &FeatureMap, room: Option<&Room>) -> Result<Mesh, PipelineError> {
    let rows = depth.height().min(CRACK_MESH_ROWS);
    mesh_over(&fit_depth(depth, rows)?, room, CRACK_CUT)
}

/// The mesh over a distance map ([`pnvs_core::mesh::depth_mesh`]), its discontinuities found
/// against `room`'s layout depth on the same grid (the flat prior without a room) and cut as
/// `cut` says: the walk view's mesh ([`Scene::mesh`]) and the composite's crack mesh.
///
/// # Errors
/// [`PipelineError::Geometry`] when the room cannot be drawn or `cut` is refused.
pub fn mesh_over(depth: &FeatureMap, room: Option<&Room>, cut: Cut) -> Result<Mesh, PipelineError> {
    let layout = crate::pipeline::prior_depth(room, depth.height())?;
    Ok(depth_mesh(depth.view(), layout.view(), cut)?)
}

/// Radius of the neighbourhood in which [`sharpen_estimate`] looks for an edge's two sides,
/// pixels of the network grid, in each of its [`EDGE_PASSES`] passes.
pub const EDGE_RADIUS: usize = 1;

/// How often [`sharpen_estimate`] snaps the estimate's edges. A network's depth ramps over 2–4
/// pixels at a silhouette; each pass of the 3×3 snap moves a ramp's readings one pixel further
/// onto its sides, so two passes split a three-pixel ramp, while a surface two or more pixels
/// wide between a nearer and a farther one (a chair between a table and the wall) stays, where
/// one pass over 5×5 neighbourhoods gave it to one of them (measured in `models/MODEL_CARD.md`,
/// "The depth-edge snap").
pub const EDGE_PASSES: usize = 2;

/// Radius of the windows in which [`sharpen_estimate`] brings the estimate's far islands
/// forward, pixels of the network grid (5×5, about 7° at 128×256). G_D reads parts of one
/// object at the wall behind it, a few pixels across (a door's panels, a mirror's reflection);
/// each opened a hole in the object from a metre away, in the composite and in the walk view's
/// mesh. Scored on the validation rooms with radius 1, 2, 3 and 5: `pnvs-full` within 0.05 dB of
/// none (measured in `models/MODEL_CARD.md`).
pub const ISLAND_RADIUS: usize = 2;

/// The networks' distance estimate (on their grid) brought to the size of `image`, its edges
/// sharpened: snapped to their sides relative to the room's layout depth
/// ([`pnvs_core::resample::snap_depth_edges`] of `depth / layout depth`, so a floor or a wall
/// seen at a grazing angle, steep but smooth, is left as it is), its far islands brought forward
/// ([`pnvs_core::resample::open_far_islands`], [`ISLAND_RADIUS`]), then upsampled guided by
/// `image` ([`pnvs_core::resample::upsample_depth_guided`], `guide` being the panorama on the
/// estimate's grid). Without a room the estimate is snapped as it is.
///
/// # Errors
/// [`PipelineError::Input`] for maps that are not 2:1 or a `guide` whose size is not the
/// estimate's.
pub fn sharpen_estimate(
    depth: &FeatureMap,
    room: Option<&Room>,
    guide: &FeatureMap,
    image: &FeatureMap,
) -> Result<FeatureMap, PipelineError> {
    check_panorama(image)?;
    let (h, w) = (depth.height(), depth.width());
    // Snap the ratio to the layout depth, whose slopes are the room's, then undo it.
    let layout = crate::pipeline::prior_depth(room, h)?;
    let ratio: Vec<f32> = depth
        .as_slice()
        .iter()
        .zip(layout.as_slice())
        .map(|(&d, &l)| if l > 0.0 { d / l } else { d })
        .collect();
    let mut snapped = FeatureMap::from_vec(ratio, 1, h, w)?;
    for _ in 0..EDGE_PASSES {
        snap_depth_edges(snapped.view_mut(), EDGE_RADIUS)?;
    }
    open_far_islands(snapped.view_mut(), ISLAND_RADIUS)?;
    for (r, &l) in snapped.as_mut_slice().iter_mut().zip(layout.as_slice()) {
        if l > 0.0 {
            *r *= l;
        }
    }
    let out_h = image.height();
    if out_h <= h {
        return Ok(fit_depth(&snapped, out_h)?);
    }
    let mut out = FeatureMap::zeros(1, out_h, 2 * out_h)?;
    upsample_depth_guided(snapped.view(), guide.view(), image.view(), out.view_mut())?;
    Ok(out)
}

/// An RGB panorama `3 × H × W` in `[0, 1]` from interleaved 8-bit pixels of `stride` bytes each
/// (3: RGB, 4: RGBA, the alpha ignored), row by row.
///
/// # Errors
/// [`PipelineError::Input`] for a stride below 3 or a buffer that is not `width · height · stride`
/// bytes long.
///
/// # Examples
/// ```
/// let map = pnvs_pipeline::scene::panorama_from_bytes(&[255, 0, 51, 9, 0, 255, 0, 9], 4, 2, 1).unwrap();
/// assert_eq!(map.as_slice(), &[1.0, 0.0, 0.0, 1.0, 0.2, 0.0]);
/// assert!(pnvs_pipeline::scene::panorama_from_bytes(&[0; 7], 4, 2, 1).is_err());
/// ```
pub fn panorama_from_bytes(
    bytes: &[u8],
    stride: usize,
    width: usize,
    height: usize,
) -> Result<FeatureMap, PipelineError> {
    let plane = width * height;
    if stride < 3 || Some(bytes.len()) != plane.checked_mul(stride) {
        return Err(PipelineError::Input(format!(
            "{} bytes of pixels for a {width}×{height} image of {stride} bytes a pixel (need {})",
            bytes.len(),
            plane.saturating_mul(stride)
        )));
    }
    let mut map = FeatureMap::zeros(3, height, width)?;
    let data = map.as_mut_slice();
    for (k, px) in bytes.chunks_exact(stride).enumerate() {
        for c in 0..3 {
            data[c * plane + k] = f32::from(px[c]) / 255.0;
        }
    }
    Ok(map)
}

/// The display copy of a linear RGB panorama that the networks see, and the tone map that made
/// it ([`ToneMap::for_image`]).
///
/// # Errors
/// [`PipelineError::Geometry`] for a map that is not RGB or holds a negative or non-finite value.
///
/// # Examples
/// ```
/// let mut hall = pnvs_core::FeatureMap::zeros(3, 2, 4).unwrap();
/// hall.as_mut_slice().fill(0.3);
/// hall.as_mut_slice()[0] = 400.0; // a lamp
/// let (shown, tone) = pnvs_pipeline::scene::tone_mapped(&hall).unwrap();
/// assert!(shown.as_slice().iter().all(|&y| (0.0..=1.0).contains(&y)));
/// assert_eq!(tone.peak(), 400.0);
/// ```
pub fn tone_mapped(linear: &FeatureMap) -> Result<(FeatureMap, ToneMap), PipelineError> {
    let tone = ToneMap::for_image(linear.view())?;
    let mut shown = FeatureMap::zeros(linear.channels(), linear.height(), linear.width())?;
    tone.to_display(linear.view(), shown.view_mut())?;
    Ok((shown, tone))
}

fn upsampled_2x(map: &FeatureMap) -> Result<FeatureMap, PipelineError> {
    let mut out = FeatureMap::zeros(map.channels(), 2 * map.height(), 2 * map.width())?;
    upsample_nearest_2x(map.view(), out.view_mut())?;
    Ok(out)
}

/// Splats `source` (with `depth` on its grid) into a `3 × height × 2·height` target through
/// `zbuffer`, supersampled with a `spacing`.
fn splat_into(
    source: &FeatureMap,
    depth: &[f32],
    translation: DVec3,
    height: usize,
    zbuffer: ZBuffer,
    spacing: Option<f32>,
) -> Result<(FeatureMap, Vec<bool>, Vec<f32>), PipelineError> {
    let mut image = FeatureMap::zeros(source.channels(), height, 2 * height)?;
    let n = image.plane_len();
    let (mut weights, mut zbuf) = (vec![0.0; n], vec![0.0; n]);
    let out = SplatOutput {
        features: image.view_mut(),
        weights: &mut weights,
        depth: &mut zbuf,
    };
    let options = SplatOptions {
        zbuffer,
        ..SplatOptions::default()
    };
    splat(source.view(), depth, translation, out, options, spacing)?;
    let holes = weights.iter().map(|&w| w <= HOLE_WEIGHT).collect();
    Ok((image, holes, zbuf))
}

/// Scales the splat's weight `alpha` by the share it keeps where a distance error of the fraction
/// `error` would shift its points (module docs, detail the estimate cannot place): `depth` is the
/// splat's z-buffer on `grid` (metres; pixels without a positive distance keep their weight),
/// `translation` the move. What the composite of [`FullSource::estimated`] runs, with
/// [`ESTIMATE_ERROR`].
///
/// # Errors
/// [`PipelineError::Input`] for maps that are not of `grid`'s size, a non-finite move or an
/// error that is not finite and non-negative; `alpha` is then unchanged.
///
/// # Examples
/// ```
/// use pnvs_core::{DVec3, FeatureMap};
/// use pnvs_pipeline::scene::{LEAST_SPLAT_SHARE, share_by_parallax};
/// let grid = FeatureMap::zeros(1, 32, 64).unwrap().grid().unwrap();
/// let (mut alpha, depth) = (vec![1.0; 32 * 64], vec![1.0; 32 * 64]);
/// share_by_parallax(&mut alpha, &depth, DVec3::new(1.0, 0.0, 0.0), 0.1, grid).unwrap();
/// // Seen across the move (column 32 looks along +y) the splat gives way, along it (48) not.
/// assert!(alpha[16 * 64 + 32] < 0.8 && alpha[16 * 64 + 48] > 0.99);
/// assert!(alpha.iter().all(|&a| a >= LEAST_SPLAT_SHARE));
/// assert!(share_by_parallax(&mut alpha, &depth[1..], DVec3::X, 0.1, grid).is_err());
/// ```
pub fn share_by_parallax(
    alpha: &mut [f32],
    depth: &[f32],
    translation: DVec3,
    error: f64,
    grid: Equirect,
) -> Result<(), PipelineError> {
    let (w, h) = (grid.width() as usize, grid.height() as usize);
    if alpha.len() != w * h || depth.len() != w * h {
        return Err(PipelineError::Input(format!(
            "weights of {} and distances of {} pixels for a {w}×{h} grid",
            alpha.len(),
            depth.len()
        )));
    }
    if !translation.is_finite() || !error.is_finite() || error < 0.0 {
        return Err(PipelineError::Input(format!(
            "a move by {translation} with a distance error of {error}"
        )));
    }
    let length = translation.length();
    if length == 0.0 {
        return Ok(());
    }
    let axis = translation / length;
    // Radians to output pixels, and the spread of a unit distance error in pixels.
    let spread = error * length * w as f64 / core::f64::consts::TAU;
    let least = f64::from(LEAST_SPLAT_SHARE);
    let has = |d: f32| d > 0.0;
    // The nearest distance around (i, j), across the seam, for a pixel the z-buffer left empty.
    let around = |i: usize, j: usize| {
        let mut nearest = f32::INFINITY;
        for y in j.saturating_sub(1)..(j + 2).min(h) {
            for x in [(i + w - 1) % w, i, (i + 1) % w] {
                let d = depth[y * w + x];
                if has(d) && d < nearest {
                    nearest = d;
                }
            }
        }
        nearest.is_finite().then_some(nearest)
    };
    for (j, row_alpha) in alpha.chunks_exact_mut(w).enumerate() {
        for (i, a) in row_alpha.iter_mut().enumerate() {
            if *a == 0.0 {
                continue;
            }
            let d = depth[j * w + i];
            let Some(d) = (if has(d) { Some(d) } else { around(i, j) }) else {
                *a *= LEAST_SPLAT_SHARE;
                continue;
            };
            let along = grid
                .uv_to_direction(DVec2::new(i as f64 + 0.5, j as f64 + 0.5))?
                .dot(axis);
            let sigma = spread * (1.0 - along * along).max(0.0).sqrt() / f64::from(d);
            *a *= (least + (1.0 - least) / (1.0 + sigma * sigma)) as f32;
        }
    }
    Ok(())
}

/// The splat's weight `α` in the composite (module docs): `0` in holes, rising over `radius`
/// pixels inside the covered area, `1` further in (a `radius` wider than a row counts as the row).
///
/// # Errors
/// [`PipelineError::Input`] unless `holes` has `height · width` entries.
///
/// # Examples
/// ```
/// // One row of 16 pixels, holes at 0..4: α is 0 there, then rises to 1.
/// let holes: Vec<bool> = (0..16).map(|i| i < 4).collect();
/// let alpha = pnvs_pipeline::scene::feather(&holes, 1, 16, 2).unwrap();
/// assert!(alpha[..4].iter().all(|&a| a == 0.0));
/// assert!(alpha[4] < alpha[5] && alpha[5] < alpha[6] && alpha[9] == 1.0);
/// ```
pub fn feather(
    holes: &[bool],
    height: usize,
    width: usize,
    radius: usize,
) -> Result<Vec<f32>, PipelineError> {
    if holes.len() != height * width {
        return Err(PipelineError::Input(format!(
            "a hole mask of {} entries for a {width}×{height} image",
            holes.len()
        )));
    }
    if width == 0 {
        return Ok(Vec::new());
    }
    // Box sums of the covered pixels in whole numbers (exact, so running sums do not drift):
    // across each row, wrapping at the seam, through a prefix sum of the row extended by
    // `radius` on both sides; then down the columns, clamped at the poles, a row at a time.
    let r = radius.min(width);
    let mut across = vec![0u32; holes.len()];
    let mut prefix = vec![0u32; width + 2 * r + 1];
    for (row, out) in holes
        .chunks_exact(width)
        .zip(across.chunks_exact_mut(width))
    {
        for (k, i) in (0..width + 2 * r).enumerate() {
            let covered = !row[(i + width - r) % width];
            prefix[k + 1] = prefix[k] + u32::from(covered);
        }
        for (i, out) in out.iter_mut().enumerate() {
            *out = prefix[i + 2 * r + 1] - prefix[i];
        }
    }
    let row = |j: isize| {
        let j = j.clamp(0, height as isize - 1) as usize;
        &across[j * width..(j + 1) * width]
    };
    let ri = r as isize;
    let mut sum = vec![0u32; width];
    for j in -ri..=ri {
        for (s, &a) in sum.iter_mut().zip(row(j)) {
            *s += a;
        }
    }
    let area = ((2 * r + 1) * (2 * r + 1)) as f32;
    let mut alpha = vec![0.0f32; holes.len()];
    for j in 0..height {
        let k = j * width;
        let (out, hole) = (&mut alpha[k..k + width], &holes[k..k + width]);
        for ((a, &s), &hole) in out.iter_mut().zip(&sum).zip(hole) {
            let x = (2.0 * s as f32 / area - 1.0).clamp(0.0, 1.0);
            *a = if hole { 0.0 } else { x * x * (3.0 - 2.0 * x) };
        }
        let j = j as isize;
        let (add, sub) = (row(j + ri + 1), row(j - ri));
        for ((s, &a), &b) in sum.iter_mut().zip(add).zip(sub) {
            *s = *s + a - b;
        }
    }
    Ok(alpha)
}

/// Where a scene's room comes from.
enum RoomFrom<'a> {
    /// The room post-processing fitted to the networks' layout.
    Fitted(Box<FittedLayout>),
    /// The room post-processing is yet to fit to the encoder's layout outputs.
    Fit,
    /// Layout corner points on the input's grid (a file, the user).
    Points(&'a [DVec2]),
}

/// Where a scene's depth comes from.
enum DepthFrom {
    /// G_D over the scene's room: already estimated, or (`None`) to estimate.
    Network(Option<FeatureMap>),
    /// A given distance map (metres, any 2:1 size), splatted with [`GIVEN_DEPTH_ZBUFFER`].
    Given(FeatureMap),
}

/// What [`Scene::build`] makes from the room and the depth, beside the upsampled features.
struct Geometry {
    room: Room,
    points: Vec<DVec2>,
    fitted: Option<FittedLayout>,
    depth: FeatureMap,
    depth_given: bool,
    full_source: FullSource,
}

impl Geometry {
    /// The room (given, fitted or to fit), its corner points at the output size (`full`, the
    /// output-size copy of `image`), G_D's depth over it (unless given or already estimated)
    /// and the composite's source.
    fn new(
        models: &Models,
        image: &FeatureMap,
        full: &FeatureMap,
        encoded: &Encoded,
        room: RoomFrom<'_>,
        depth: DepthFrom,
        height: CameraHeight,
    ) -> Result<Self, PipelineError> {
        let fitted_room = |fitted: FittedLayout| -> Result<_, PipelineError> {
            let points = layout_points(&fitted.room, full.grid()?)?;
            Ok((fitted.room.clone(), points, Some(fitted)))
        };
        let (room, points, fitted) = match room {
            RoomFrom::Points(given) => {
                let scale = full.height() as f64 / image.height() as f64;
                let points: Vec<DVec2> = given.iter().map(|&p| p * scale).collect();
                (room_from(full.grid()?, &points, height)?, points, None)
            }
            RoomFrom::Fitted(fitted) => fitted_room(*fitted)?,
            RoomFrom::Fit => fitted_room(models.fit_room(encoded, height)?)?,
        };
        let (depth, depth_given) = match depth {
            DepthFrom::Network(Some(d)) => (d, false),
            DepthFrom::Network(None) => {
                let trust = RoomTrust::of(fitted.is_some());
                (models.estimate_depth(encoded, Some(&room), trust)?, false)
            }
            DepthFrom::Given(d) => (d, true),
        };
        let full_source = if depth_given {
            FullSource::new(full, &depth, composite_zbuffer(true))?.with_room(Some(&room))
        } else {
            FullSource::estimated(full, &depth, Some(&room), &encoded.image)?
        };
        Ok(Self {
            room,
            points,
            fitted,
            depth,
            depth_given,
            full_source,
        })
    }
}

impl Scene {
    /// Encodes a panorama (`3 × H × W`, `W = 2H`, values in `[0, 1]`) and fits its room.
    ///
    /// # Errors
    /// An image that is not a 2:1 RGB panorama, a layout that is not a room around the camera,
    /// [`PipelineError::NoRoom`] when the networks' layout fits no room, a network failure.
    pub fn new(
        models: &Models,
        image: &FeatureMap,
        layout: SceneLayout<'_>,
        height: CameraHeight,
    ) -> Result<Self, PipelineError> {
        // The same steps as `Models::estimate` for an estimated layout, but the room and G_D
        // run beside `upsample.onnx` ([`Scene::build`]).
        let encoded = models.encode(&models.fit_image(image)?)?;
        Self::from_encoded(models, image, encoded, None, layout, height)
    }

    /// [`Scene::new`] with the estimated layout, for a caller that already has the networks'
    /// [`Estimate`] of `image` ([`Models::estimate`], as the evaluation tools open a panorama;
    /// `Scene::new` takes the same steps): its room and G_D's depth over it.
    ///
    /// # Errors
    /// [`PipelineError::NoRoom`] when no room fits the estimate; as [`Scene::new`] otherwise.
    pub fn from_estimate(
        models: &Models,
        image: &FeatureMap,
        estimate: Estimate,
        height: CameraHeight,
    ) -> Result<Self, PipelineError> {
        let Estimate {
            encoded,
            fitted,
            depth,
        } = estimate;
        Self::build(
            models,
            image,
            encoded,
            RoomFrom::Fitted(Box::new(fitted?)),
            DepthFrom::Network(Some(depth)),
            height,
        )
    }

    /// [`Scene::new`] from the encoder's outputs for `image`, and optionally a given distance
    /// map (metres, any 2:1 size: ground truth) in place of the network's.
    ///
    /// # Errors
    /// As [`Scene::new`].
    pub fn from_encoded(
        models: &Models,
        image: &FeatureMap,
        encoded: Encoded,
        depth: Option<&FeatureMap>,
        layout: SceneLayout<'_>,
        height: CameraHeight,
    ) -> Result<Self, PipelineError> {
        check_panorama(image)?;
        let room = match layout {
            SceneLayout::Estimated => RoomFrom::Fit,
            SceneLayout::Points(points) => RoomFrom::Points(points),
        };
        let depth = depth.map_or(DepthFrom::Network(None), |d| DepthFrom::Given(d.clone()));
        Self::build(models, image, encoded, room, depth, height)
    }

    /// The scene of `image` from the encoder's outputs, its room and its depth.
    fn build(
        models: &Models,
        image: &FeatureMap,
        encoded: Encoded,
        room: RoomFrom<'_>,
        depth: DepthFrom,
        height: CameraHeight,
    ) -> Result<Self, PipelineError> {
        check_panorama(image)?;
        let full = fit(image, image.height().min(MAX_OUTPUT_HEIGHT))?;
        // The upsampled features depend on the encoder's outputs alone, so `upsample.onnx` runs
        // beside the room, G_D and the composite's depth, each of which waits on the one before.
        let (features, geometry) = join(
            || models.prepare_features(&encoded),
            || Geometry::new(models, image, &full, &encoded, room, depth, height),
        );
        let Geometry {
            room,
            points,
            fitted,
            depth,
            depth_given,
            full_source,
        } = geometry?;
        let prepared = Prepared {
            features: features?,
            depth: models.prepare_depth(fit_depth(&depth, models.info().height)?.as_slice())?,
        };
        // The preview splats the source at its own size, one point per pixel (fewer than the
        // composite's supersampled points): push–pull closes the cracks that leaves.
        let preview_source = fit(&full, PREVIEW_HEIGHT)?;
        let preview_depth = fit_depth(&depth, PREVIEW_HEIGHT)?.into_vec();
        let estimate = fitted.clone().map(|f| (points.clone(), f));
        Ok(Self {
            height,
            radiance: None,
            full_source,
            prepared,
            full,
            preview_source,
            preview_depth,
            encoded,
            room,
            points,
            fitted,
            estimate,
            depth,
            depth_given,
        })
    }

    /// Re-runs G_D over the current room's layout depth (the encoder's outputs stay) and
    /// everything the splats take from the depth.
    fn refresh_depth(&mut self, models: &Models) -> Result<(), PipelineError> {
        if self.depth_given {
            return Ok(());
        }
        // The upsampled features stay: they do not depend on the room.
        let trust = RoomTrust::of(self.fitted.is_some());
        let depth = models.estimate_depth(&self.encoded, Some(&self.room), trust)?;
        let prepared_depth = models.prepare_depth(depth.as_slice())?;
        let mut full_source =
            FullSource::estimated(&self.full, &depth, Some(&self.room), &self.encoded.image)?;
        self.prepared.depth = prepared_depth;
        self.preview_depth = fit_depth(&depth, PREVIEW_HEIGHT)?.into_vec();
        if let Some((linear, tone)) = &self.radiance {
            full_source.set_radiance(linear, *tone)?;
        }
        self.full_source = full_source;
        self.depth = depth;
        Ok(())
    }

    /// Makes this scene, made from an HDR panorama's tone-mapped copy ([`tone_mapped`]), the
    /// scene of the HDR panorama: given its linear radiance (`3 × H × W`, any 2:1 size, area
    /// averaged to the output size) and that tone map, the full-resolution composite and the
    /// stereo pair carry radiance (module docs); the networks, the preview and the room are
    /// unchanged.
    ///
    /// # Errors
    /// [`PipelineError::Input`] for a map that is not a 2:1 RGB panorama; the scene is then
    /// unchanged.
    pub fn set_radiance(
        &mut self,
        linear: &FeatureMap,
        tone: ToneMap,
    ) -> Result<(), PipelineError> {
        check_panorama(linear)?;
        let linear = fit(linear, self.full.height())?;
        self.full_source.set_radiance(&linear, tone)?;
        self.radiance = Some((linear, tone));
        Ok(())
    }

    /// The tone map of an HDR scene ([`Scene::set_radiance`]).
    #[must_use]
    pub fn tone(&self) -> Option<ToneMap> {
        self.radiance.as_ref().map(|(_, tone)| *tone)
    }

    /// The linear radiance at the output size, for an HDR scene.
    #[must_use]
    pub fn radiance(&self) -> Option<&FeatureMap> {
        self.radiance.as_ref().map(|(linear, _)| linear)
    }

    /// The source's distance map, metres: the given one, or G_D's on the network grid over the
    /// current room.
    #[must_use]
    pub fn depth(&self) -> &FeatureMap {
        &self.depth
    }

    /// The output grid (the source's resolution, at most [`MAX_OUTPUT_HEIGHT`] rows).
    ///
    /// # Errors
    /// Never for a scene [`Scene::new`] made.
    pub fn grid(&self) -> Result<Equirect, PipelineError> {
        Ok(self.full.grid()?)
    }

    /// The source's splat into the camera moved by `translation` through `zbuffer`
    /// ([`FullSource::geometry`]).
    ///
    /// # Errors
    /// As [`FullSource::geometry`].
    pub fn geometry(
        &self,
        translation: DVec3,
        zbuffer: ZBuffer,
    ) -> Result<(FeatureMap, Vec<bool>), PipelineError> {
        self.full_source.geometry(translation, zbuffer)
    }

    /// The omnidirectional stereo pair at the source's position, top-bottom, left eye on top
    /// ([`FullSource::stereo`]).
    ///
    /// # Errors
    /// As [`FullSource::stereo`].
    pub fn stereo(&self, ipd: f64) -> Result<FeatureMap, PipelineError> {
        self.full_source.stereo(ipd)
    }

    /// [`Scene::stereo`] as linear radiance, for an HDR scene ([`FullSource::stereo_radiance`]).
    ///
    /// # Errors
    /// As [`FullSource::stereo`].
    pub fn stereo_radiance(&self, ipd: f64) -> Result<Option<FeatureMap>, PipelineError> {
        self.full_source.stereo_radiance(ipd)
    }

    /// The distance map of the full-resolution composite at `height × 2·height`
    /// ([`FullSource::depth_at`]): what a mesh of the source needs.
    ///
    /// # Errors
    /// As [`FullSource::depth_at`].
    pub fn composite_depth(&self, height: usize) -> Result<FeatureMap, PipelineError> {
        self.full_source.depth_at(height)
    }

    /// The mesh of the source over [`Scene::composite_depth`] at `rows × 2·rows` vertices, cut
    /// against the room's layout depth as `cut` says ([`mesh_over`]): what a renderer that walks
    /// inside the panorama draws (the page's walk view).
    ///
    /// # Errors
    /// As [`Scene::composite_depth`] and [`mesh_over`].
    pub fn mesh(&self, rows: usize, cut: Cut) -> Result<Mesh, PipelineError> {
        mesh_over(&self.composite_depth(rows)?, Some(&self.room), cut)
    }

    /// The source at the output grid, `3 × H × W`.
    #[must_use]
    pub fn source(&self) -> &FeatureMap {
        &self.full
    }

    /// The encoder's outputs.
    #[must_use]
    pub fn encoded(&self) -> &Encoded {
        &self.encoded
    }

    /// The room the views use, source camera frame.
    #[must_use]
    pub fn room(&self) -> &Room {
        &self.room
    }

    /// The room's corner points on the output grid, file order (ceiling, floor per corner).
    #[must_use]
    pub fn points(&self) -> &[DVec2] {
        &self.points
    }

    /// The post-processing result when the layout was estimated and not edited since.
    #[must_use]
    pub fn fitted(&self) -> Option<&FittedLayout> {
        self.fitted.as_ref()
    }

    /// The camera height the room was built with.
    #[must_use]
    pub fn camera_height(&self) -> CameraHeight {
        self.height
    }

    /// Replaces the room with the one `points` (on the output grid, file order) describe — a
    /// corrected layout, which G_D follows ([`RoomTrust::Given`]) — and re-estimates the depth
    /// over it (G_D only: the encoder's outputs do not depend on the room); the scene is
    /// unchanged when they describe none. The fitted room's own points restore it, read as the
    /// estimate again.
    ///
    /// # Errors
    /// [`PipelineError::Geometry`] with the core's reason when the points are not a room around
    /// the camera; a network failure.
    pub fn set_points(&mut self, models: &Models, points: &[DVec2]) -> Result<(), PipelineError> {
        let room = room_from(self.grid()?, points, self.height)?;
        // A corrected room is given: G_D follows it ([`RoomTrust::Given`]). The estimate's own
        // points (a correction undone) are the estimate again.
        let fitted = self
            .estimate
            .as_ref()
            .filter(|(p, _)| p.as_slice() == points)
            .map(|(_, f)| f.clone());
        let previous = (
            std::mem::replace(&mut self.room, room),
            std::mem::replace(&mut self.fitted, fitted),
        );
        if let Err(e) = self.refresh_depth(models) {
            (self.room, self.fitted) = previous;
            return Err(e);
        }
        self.points = points.to_vec();
        Ok(())
    }

    /// The room seen from the camera moved by `translation`.
    ///
    /// # Errors
    /// [`PipelineError::LeavesRoom`] unless the moved camera is strictly inside the room.
    pub fn moved(&self, translation: DVec3) -> Result<Room, PipelineError> {
        move_in(&self.room, translation)
    }

    /// The geometric preview from the camera moved by `translation` (module docs).
    ///
    /// # Errors
    /// [`PipelineError::LeavesRoom`] for a move out of the room.
    pub fn preview(&self, translation: DVec3) -> Result<Preview, PipelineError> {
        self.moved(translation)?;
        let (mut image, holes, _) = splat_into(
            &self.preview_source,
            &self.preview_depth,
            translation,
            PREVIEW_HEIGHT,
            SplatOptions::default().zbuffer,
            None,
        )?;
        push_pull(&mut image, &holes)?;
        Ok(Preview { image, holes })
    }

    /// The learned view from the camera moved by `translation`, on the networks' grid.
    ///
    /// # Errors
    /// [`PipelineError::LeavesRoom`] for a move out of the room, a network failure.
    pub fn learned(&self, models: &Models, translation: DVec3) -> Result<Synthesis, PipelineError> {
        models.synthesize_prepared(
            &self.encoded,
            &self.prepared,
            translation,
            LayoutInput::Room(&self.room),
        )
    }

    /// The learned view and its full-resolution composite (module docs). The splat of the
    /// composite runs beside the networks (on the pool's threads where the pipeline has them:
    /// the networks on this grid gain little from a second thread), and the two meet in the
    /// blend.
    ///
    /// # Errors
    /// As [`Scene::learned`].
    pub fn view(&self, models: &Models, translation: DVec3) -> Result<View, PipelineError> {
        let (learned, covered) = join(
            || self.learned(models, translation),
            || self.full_source.covered(translation),
        );
        let learned = learned?;
        check_panorama(&learned.image)?;
        let composite = self.full_source.blend(&learned.image, covered?)?;
        Ok(View { learned, composite })
    }
}

fn room_from(
    grid: Equirect,
    points: &[DVec2],
    height: CameraHeight,
) -> Result<Room, PipelineError> {
    Ok(Room::from_corners(
        grid,
        points,
        height,
        CornerOptions::default(),
    )?)
}

fn layout_points(room: &Room, grid: Equirect) -> Result<Vec<DVec2>, PipelineError> {
    let mut points = vec![DVec2::ZERO; 2 * room.corners().len()];
    room.layout_points(grid, &mut points)?;
    Ok(points)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feather_wraps_across_the_seam() {
        // Holes in the last two columns: the first columns are near them across the seam.
        let (h, w) = (4, 32);
        let holes: Vec<bool> = (0..h * w).map(|k| k % w >= w - 2).collect();
        let alpha = feather(&holes, h, w, 3).unwrap();
        assert!(
            alpha[0] < 0.5,
            "column 0 is next to the hole across the seam"
        );
        assert!(alpha[w / 2] == 1.0);
    }

    #[test]
    fn the_splat_gives_way_where_the_estimate_would_misplace_it() {
        // Everything 1 m away on a 64-column grid, moved 1 m along x: a tenth of the distance
        // off shifts a point seen across the move by 64 / 2π ≈ 1.02 px, along it by nothing.
        let (h, w) = (32, 64);
        let grid = FeatureMap::zeros(1, h, w).unwrap().grid().unwrap();
        let share = |d: f32, t: DVec3| {
            let mut alpha = vec![1.0; h * w];
            alpha[0] = 0.0;
            let mut depth = vec![d; h * w];
            // The z-buffer's empty pixels: one beside others, and a block of 3×3 and more.
            depth[1] = 0.0;
            for j in 20..25 {
                depth[j * w + 4..j * w + 9].fill(f32::NAN);
            }
            share_by_parallax(&mut alpha, &depth, t, 0.1, grid).unwrap();
            alpha
        };
        let row = (h / 2) * w;
        let near = share(1.0, DVec3::X);
        // Column 48 looks along +x, column 16 along −x, column 32 along +y (across the move).
        assert!(near[row + 48] > 0.99 && near[row + 16] > 0.99);
        let across = 0.5 + 0.5 / (1.0 + 1.02 * 1.02);
        assert!((near[row + 32] - across).abs() < 0.01, "{}", near[row + 32]);
        assert!(
            near.iter()
                .skip(2)
                .all(|a| (LEAST_SPLAT_SHARE..=1.0).contains(a))
        );
        // A hole stays one; an empty pixel takes its neighbours' distance, and one with none
        // around it the least share.
        assert_eq!(near[0], 0.0);
        assert!((near[1] - near[2]).abs() < 1e-3, "{} {}", near[1], near[2]);
        assert_eq!(near[22 * w + 6], LEAST_SPLAT_SHARE);
        assert!((near[22 * w + 4] - near[22 * w + 3]).abs() < 0.05);
        // Far away or not moved, the splat keeps all of it.
        let far = share(100.0, DVec3::X);
        assert!(
            far.iter()
                .skip(1)
                .all(|&a| a > 0.999 || a == LEAST_SPLAT_SHARE)
        );
        assert!(share(1.0, DVec3::ZERO).iter().skip(1).all(|&a| a == 1.0));
        // Twice the move, twice the shift: less of the splat.
        assert!(share(1.0, 2.0 * DVec3::X)[row + 32] < near[row + 32] - 0.1);
    }

    #[test]
    fn the_composite_keeps_the_background_behind_what_is_in_front() {
        // A red pillar 1 m away (columns 28..36) in front of blue walls 3 m away; moved sideways,
        // the pillar passes over walls that the source saw beside it, and both land on the
        // same pixels.
        let (h, w) = (32, 64);
        let plane = h * w;
        let pillar = |k: usize| (28..36).contains(&(k % w)) && (10..22).contains(&(k / w));
        let mut source = FeatureMap::zeros(3, h, w).unwrap();
        let mut depth = FeatureMap::zeros(1, h, w).unwrap();
        for k in 0..plane {
            let near = pillar(k);
            source.as_mut_slice()[k] = if near { 1.0 } else { 0.0 };
            source.as_mut_slice()[2 * plane + k] = if near { 0.0 } else { 1.0 };
            depth.as_mut_slice()[k] = if near { 1.0 } else { 3.0 };
        }
        let learned = FeatureMap::from_vec(vec![0.5; 3 * plane], 3, h, w).unwrap();
        // The blue of the walls where the pillar owns the pixel.
        let wall_through_pillar = |given: bool| {
            let out = FullSource::new(&source, &depth, composite_zbuffer(given))
                .unwrap()
                .composite(&learned, DVec3::new(0.3, 0.0, 0.0))
                .unwrap();
            let owned: Vec<usize> = (0..plane)
                .filter(|&k| out.alpha[k] == 1.0 && out.depth[k] > 0.0 && out.depth[k] < 2.0)
                .collect();
            assert!(owned.len() > 20, "the pillar covers {} pixels", owned.len());
            owned
                .iter()
                .map(|&k| out.image.as_slice()[2 * plane + k])
                .fold(0.0f32, f32::max)
        };
        let worst = wall_through_pillar(true);
        // The paper's exp(−D/10 m), kept for the networks' estimate, mixes the walls in.
        let paper = wall_through_pillar(false);
        assert!(paper > 0.3, "the soft z-buffer mixed in only {paper}");
        assert!(worst < 0.01, "the wall shows through the pillar at {worst}");
    }

    /// A 4 m square room around the camera (1.5 m above the floor, ceiling 1 m above it) and
    /// its layout depth on the `h`-row grid.
    fn square_room(h: usize) -> (Room, FeatureMap) {
        let square = [
            DVec2::new(-2.0, -2.0),
            DVec2::new(2.0, -2.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(-2.0, 2.0),
        ];
        let room = Room::new(&square, -1.5, 1.0).unwrap();
        let layout = crate::pipeline::prior_depth(Some(&room), h).unwrap();
        (room, layout)
    }

    /// An estimate to sharpen in the square room, `h × 2h`: its layout depth times
    /// `ratio(row, column)`, with a flat grey guide. Returns the room, its layout depth, the
    /// estimate and the guide.
    fn square_room_estimate(
        h: usize,
        ratio: impl Fn(usize, usize) -> f32,
    ) -> (Room, FeatureMap, FeatureMap, FeatureMap) {
        let (room, layout) = square_room(h);
        let w = 2 * h;
        let mut depth = layout.clone();
        for (k, d) in depth.as_mut_slice().iter_mut().enumerate() {
            *d *= ratio(k / w, k % w);
        }
        let mut guide = FeatureMap::zeros(3, h, w).unwrap();
        guide.as_mut_slice()[..h * w].fill(0.5);
        (room, layout, depth, guide)
    }

    /// The pixels that are holes of `without` and not of `with`, after checking that `without`
    /// has more than `w` holes and `with` fills all but a tenth of them.
    fn most_holes_filled(with: &Composite, without: &Composite, w: usize) -> Vec<usize> {
        let count = |holes: &[bool]| holes.iter().filter(|&&x| x).count();
        let (left, before) = (count(&with.holes), count(&without.holes));
        assert!(before > w, "{before} holes");
        assert!(left * 10 < before, "{left} of {before} holes left");
        (0..with.holes.len())
            .filter(|&k| without.holes[k] && !with.holes[k])
            .collect()
    }

    #[test]
    fn the_holes_of_a_given_depth_look_back_along_the_room() {
        // The square room's own layout depth, its ceiling coloured by where it is; moved 1 m,
        // the 2× upsampled splat cannot cover the stretched rows round the target's zenith and
        // nadir. With the room those holes get the source's colours of the surface they see.
        let (h, w) = (32, 64);
        let (room, layout) = square_room(h);
        let plane = h * w;
        let mut source = FeatureMap::zeros(3, h, w).unwrap();
        for k in 0..plane {
            let (i, j) = ((k % w) as f32, (k / w) as f32);
            source.as_mut_slice()[k] = i / w as f32;
            source.as_mut_slice()[plane + k] = j / h as f32;
            source.as_mut_slice()[2 * plane + k] = 0.5;
        }
        let learned = FeatureMap::from_vec(vec![0.0; 3 * plane], 3, h, w).unwrap();
        let t = DVec3::new(1.0, 0.0, 0.0);
        // Without the crack mesh, whose triangles span these holes too (the next test).
        let plain = FullSource {
            mesh: Mesh::default(),
            ..FullSource::new(&source, &layout, composite_zbuffer(true)).unwrap()
        };
        let without = plain.clone().composite(&learned, t).unwrap();
        let with = plain.with_room(Some(&room)).composite(&learned, t).unwrap();
        // A filled pixel has the blue of the room's surface (the learned view is black) and the
        // room's distance in the z-buffer.
        let moved = room.moved(t).unwrap();
        let surface = crate::pipeline::prior_depth(Some(&moved), h).unwrap();
        for k in most_holes_filled(&with, &without, w) {
            assert!((with.geometry.as_slice()[2 * plane + k] - 0.5).abs() < 1e-5);
            assert!((with.depth[k] - surface.as_slice()[k]).abs() < 1e-5);
        }
        // Inside the covered area nothing changes.
        let deep: Vec<usize> = (0..plane).filter(|&k| without.alpha[k] == 1.0).collect();
        assert!(
            deep.iter()
                .all(|&k| with.image.as_slice()[k] == without.image.as_slice()[k])
        );
    }

    #[test]
    fn the_crack_mesh_fills_the_stretched_rows_of_a_move() {
        // The room of the test before (at twice the rows, so that the mesh's triangles span
        // less than `pnvs_core::mesh::MAX_FILL_ANGLE` from the moved camera), moved 1 m,
        // without the room to look along: the mesh over the depth fills the stretched rows
        // round the target's zenith and nadir with the surface's colours and distances.
        let (h, w) = (64, 128);
        let (room, layout) = square_room(h);
        let plane = h * w;
        let mut source = FeatureMap::zeros(3, h, w).unwrap();
        source.as_mut_slice()[2 * plane..].fill(0.5);
        let learned = FeatureMap::zeros(3, h, w).unwrap();
        let t = DVec3::new(1.0, 0.0, 0.0);
        let full = FullSource::new(&source, &layout, composite_zbuffer(true)).unwrap();
        let without = FullSource {
            mesh: Mesh::default(),
            ..full.clone()
        };
        let (with, without) = (
            full.composite(&learned, t).unwrap(),
            without.composite(&learned, t).unwrap(),
        );
        let moved = room.moved(t).unwrap();
        let surface = crate::pipeline::prior_depth(Some(&moved), h).unwrap();
        for k in most_holes_filled(&with, &without, w) {
            assert!((with.geometry.as_slice()[2 * plane + k] - 0.5).abs() < 1e-5);
            let (z, truth) = (with.depth[k], surface.as_slice()[k]);
            assert!((z - truth).abs() < 0.02 * truth, "{k}: {z} against {truth}");
        }
    }

    #[test]
    fn a_surface_between_a_nearer_and_a_farther_one_keeps_its_depth() {
        let (h, w) = (32, 64);
        // A table at 0.6 of the wall's distance over columns 20..30, a chair at 0.8 behind it
        // over columns 30..33, then the wall: sharp edges, as the true depth has them.
        let (room, layout, depth, guide) = square_room_estimate(h, |_, i| match i {
            20..30 => 0.6,
            30..33 => 0.8,
            _ => 1.0,
        });
        let out = sharpen_estimate(&depth, Some(&room), &guide, &guide).unwrap();
        for j in 4..h - 4 {
            for i in 30..33 {
                let r = out.as_slice()[j * w + i] / layout.as_slice()[j * w + i];
                assert!((r - 0.8).abs() < 1e-4, "row {j}, column {i}: {r}");
            }
        }
    }

    #[test]
    fn an_objects_far_islands_come_forward_and_a_gap_to_the_wall_stays() {
        let (h, w) = (32, 64);
        // Two objects at 0.6 of the wall's distance over columns 8..24 and 30..46, the wall
        // between them six columns wide; inside the first, a 2 × 2 island read at the wall.
        let (room, layout, depth, guide) = square_room_estimate(h, |j, i| match (j, i) {
            (14..16, 14..16) => 1.0,
            (_, 8..24 | 30..46) => 0.6,
            _ => 1.0,
        });
        let out = sharpen_estimate(&depth, Some(&room), &guide, &guide).unwrap();
        let r = |j: usize, i: usize| out.as_slice()[j * w + i] / layout.as_slice()[j * w + i];
        for (j, i) in [(14, 14), (15, 15)] {
            assert!(
                (r(j, i) - 0.6).abs() < 1e-4,
                "the island at ({j}, {i}): {}",
                r(j, i)
            );
        }
        for i in 24..30 {
            assert!(
                (r(15, i) - 1.0).abs() < 1e-4,
                "the gap, column {i}: {}",
                r(15, i)
            );
        }
    }

    #[test]
    fn sharpened_estimates_have_no_readings_between_an_object_and_its_wall() {
        let (h, w) = (32, 64);
        // An object at 0.6 of the wall's distance over columns 24..40, its edges ramping over
        // three columns as a network's do; the rest is the room itself (floor and ceiling
        // steep near the horizon).
        let (room, _, depth, guide) = square_room_estimate(h, |_, i| {
            let d = |a: f32, b: f32| ((i as f32 - a) / (b - a)).clamp(0.0, 1.0);
            1.0 - 0.4 * d(21.0, 24.0) * (1.0 - d(40.0, 43.0))
        });
        let image = fit(&guide, 2 * h).unwrap();
        let out = sharpen_estimate(&depth, Some(&room), &guide, &image).unwrap();
        let big_layout = crate::pipeline::prior_depth(Some(&room), 2 * h).unwrap();
        let mut object = 0;
        for (&d, &l) in out.as_slice().iter().zip(big_layout.as_slice()) {
            let r = d / l;
            // Away from the edges the bilinear layout of the network grid is within a few per
            // cent of the exact one; no reading lies in the gap.
            assert!(
                !(0.66..=0.94).contains(&r),
                "a reading at {r} of the wall's distance"
            );
            object += usize::from(r < 0.8);
        }
        // The object keeps about its width (16 of 64 columns, and the ramps split between the sides).
        let share = object as f64 / (4 * h * w) as f64;
        assert!((share - 0.3).abs() < 0.06, "{share}");
    }
}
