//! The learned view synthesis pipeline (crate docs).
//!
//! The networks run at the fixed size they were exported for ([`crate::ModelInfo`]); callers bring the
//! panorama to that size ([`Models::fit_image`]: any 2:1 size, area-averaged down or bilinear up,
//! [`pnvs_core::resample`]).

use pnvs_core::{
    CameraHeight, DVec3, FeatureMap, FeatureMapRef, FitOptions, FittedLayout, Room, Sigma,
    SplatOptions, SplatOutput, fit_layout_views, upsample_nearest_2x,
};
use tract_onnx::prelude::*;

use crate::kernels::{draw_layout_maps, splat};
use crate::networks::{check_panorama, output, run, tensor};
use crate::{Extent, Models, PipelineError};

/// What G_D is to do with the room it refines, for a model that reads the room's trust
/// ([`crate::ModelInfo::room_trust`]; others read every room as an estimate).
///
/// An estimated room is wrong in places (a corner missed, a wall placed on the furniture), and
/// G_D, trained to correct such rooms, trusts the image over it where the two disagree. A room
/// from a layout file or a person's correction is to be followed: with it, G_D puts the walls
/// where the room says and leaves the furniture where the image shows it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RoomTrust {
    /// The room post-processing fitted to G_L's maps.
    Estimated,
    /// A room from a layout file or a person's correction.
    Given,
}

impl RoomTrust {
    /// The trust of a room by where it came from: the room fitted to G_L's maps is the
    /// estimate, any other is given.
    ///
    /// ```
    /// use pnvs_pipeline::RoomTrust;
    /// assert_eq!(RoomTrust::of(true), RoomTrust::Estimated);
    /// assert_eq!(RoomTrust::of(false), RoomTrust::Given);
    /// ```
    #[must_use]
    pub const fn of(fitted: bool) -> Self {
        if fitted { Self::Estimated } else { Self::Given }
    }
}

/// Where the source depth comes from.
#[derive(Clone, Copy, Debug)]
pub enum DepthInput<'a> {
    /// G_D's estimate over the layout depth of the source room in use (the fitted or given one;
    /// a flat [`FLAT_PRIOR_M`] when no room fits).
    Network,
    /// A given distance map on the network grid, metres (e.g. ground truth).
    Given(&'a [f32]),
}

/// Where the source layout comes from.
#[derive(Clone, Copy, Debug)]
pub enum LayoutInput<'a> {
    /// G_L's maps, post-processed with the camera height; an error when no room fits them or
    /// the move leaves the room.
    Network(CameraHeight),
    /// The same, but without a layout (zero maps, [`Synthesis::layout_error`] says why) when no
    /// room fits or the move leaves the estimated room: for scoring on data whose target camera
    /// is known to be inside the real room, which the estimate may underestimate.
    NetworkIfFits(CameraHeight),
    /// A given room in the source camera frame (a layout file, the user, ground truth).
    Room(&'a Room),
}

/// The distance prior G_D refines when no room is known, metres.
pub const FLAT_PRIOR_M: f32 = 2.5;

/// The layout depth of `room` on the `2h × h` grid, or a flat [`FLAT_PRIOR_M`] without a room:
/// G_D's prior at the networks' size ([`Models::layout_depth`]), and the depth of the layout-only
/// baseline at any size.
///
/// # Errors
/// [`PipelineError::Geometry`] when the room cannot be drawn, an empty grid.
///
/// # Examples
/// ```
/// let flat = pnvs_pipeline::pipeline::prior_depth(None, 4).unwrap();
/// assert_eq!((flat.height(), flat.width()), (4, 8));
/// assert!(flat.as_slice().iter().all(|&d| d == pnvs_pipeline::pipeline::FLAT_PRIOR_M));
/// ```
pub fn prior_depth(room: Option<&Room>, h: usize) -> Result<FeatureMap, PipelineError> {
    let mut prior = FeatureMap::zeros(1, h, 2 * h)?;
    match room {
        Some(room) => room.layout_depth(prior.view_mut())?,
        None => prior.as_mut_slice().fill(FLAT_PRIOR_M),
    }
    Ok(prior)
}

/// The encoder's outputs on the network grid (what does not depend on the room), with its
/// input, which G_D reads again whenever the room changes.
#[derive(Clone, Debug)]
pub struct Encoded {
    /// The panorama on the network grid, `3 × H × W`.
    pub image: FeatureMap,
    /// `F_s`, `C × H × W`.
    pub features: FeatureMap,
    /// `B_s`, `3 × H × W`.
    pub boundary: FeatureMap,
    /// `C_s`, `1 × H × W`.
    pub corner: FeatureMap,
    /// G_L's free-floor mask, `1 × H × W` in `[0, 1]`, for a model that has one
    /// ([`crate::ModelInfo::free_floor`]).
    pub free_floor: Option<FeatureMap>,
}

/// The turn, in columns of a `w`-column network grid, of the second view G_L reads for the
/// room: `w / 32` (8 at 256). The encoder downsamples by 16, so it reads a panorama turned by a
/// multiple of 16 columns the same (to float rounding); half of that samples it the most
/// differently.
#[must_use]
pub fn layout_turn(w: usize) -> usize {
    w / 32
}

/// `map` with its columns mirrored (`i → W − 1 − i`: longitude `φ → −φ`, so `x → −x` in the
/// camera frame): the second view G_L ([`Models::layout_views`]) and G_D
/// ([`Models::estimate_depth`]) read.
///
/// ```
/// use pnvs_pipeline::pipeline::mirrored;
/// let map = pnvs_core::FeatureMap::from_vec((0..8).map(|v| v as f32).collect(), 1, 2, 4).unwrap();
/// assert_eq!(mirrored(&map).as_slice(), &[3.0, 2.0, 1.0, 0.0, 7.0, 6.0, 5.0, 4.0]);
/// ```
#[must_use]
pub fn mirrored(map: &FeatureMap) -> FeatureMap {
    let mut out = map.clone();
    let w = map.width();
    out.as_mut_slice().chunks_mut(w).for_each(<[f32]>::reverse);
    out
}

/// `map` turned by `columns` (column `i` moves to `i + columns`, around the seam): the same room
/// seen by the camera turned about the vertical.
///
/// ```
/// use pnvs_pipeline::pipeline::turned;
/// let map = pnvs_core::FeatureMap::from_vec((0..8).map(|v| v as f32).collect(), 1, 2, 4).unwrap();
/// assert_eq!(turned(&map, 1).as_slice(), &[3.0, 0.0, 1.0, 2.0, 7.0, 4.0, 5.0, 6.0]);
/// assert_eq!(turned(&map, 5).as_slice(), turned(&map, 1).as_slice());
/// ```
#[must_use]
pub fn turned(map: &FeatureMap, columns: usize) -> FeatureMap {
    let mut out = map.clone();
    let w = map.width();
    for o in out.as_mut_slice().chunks_mut(w) {
        o.rotate_right(columns % w);
    }
    out
}

/// The result of [`Models::synthesize`].
#[derive(Clone, Debug)]
pub struct Synthesis {
    /// The synthesized target panorama, `3 × H × W`, values in `[0, 1]`.
    pub image: FeatureMap,
    /// `Σw` of the splat per target pixel (`0` in holes).
    pub coverage: Vec<f32>,
    /// The splat's z-buffer: distance of the nearest splatted point per target pixel, metres
    /// (`0` in holes).
    pub depth: Vec<f32>,
    /// The source room used (fitted or given), source camera frame; `None` only with
    /// [`LayoutInput::NetworkIfFits`] when the estimate was dropped (the view is then synthesized
    /// without a layout: zero maps).
    pub room: Option<Room>,
    /// The same room seen from the moved camera.
    pub moved: Option<Room>,
    /// The post-processing result when the layout came from the network and a room fits.
    pub fitted: Option<FittedLayout>,
    /// Why the estimated layout was not used, when it was not ([`LayoutInput::NetworkIfFits`]).
    pub layout_error: Option<PipelineError>,
    /// The moved layout's boundary map `B_t`, `3 × H × W`.
    pub boundary: FeatureMap,
    /// The moved layout's corner map `C_t`, `1 × H × W`.
    pub corner: FeatureMap,
}

impl Models {
    /// Brings a `3 × H' × W'` panorama of any 2:1 size (`W' = 2H'`) to the network grid: area
    /// averages when larger (the block mean for whole factors), bilinear when smaller.
    ///
    /// # Errors
    /// [`PipelineError::Input`] for another channel count or a panorama that is not 2:1.
    pub fn fit_image(&self, image: &FeatureMap) -> Result<FeatureMap, PipelineError> {
        check_panorama(image)?;
        Ok(pnvs_core::resample::fit(image, self.info.height)?)
    }

    /// Runs `encoder.onnx` (G_F, G_L) on a panorama on the network grid.
    ///
    /// # Errors
    /// [`PipelineError::Input`] for an image of another size, [`PipelineError::Model`] when
    /// tract fails or the outputs are not finite.
    pub fn encode(&self, image: &FeatureMap) -> Result<Encoded, PipelineError> {
        let (h, c) = (self.info.height, self.info.channels);
        let w = 2 * h;
        self.check(image, 3, "the panorama")?;
        let out = self.encoder.run(tvec![tensor(image.view())?])?;
        let expected = 3 + usize::from(self.info.free_floor);
        if out.len() != expected {
            return Err(PipelineError::Model {
                name: "encoder",
                message: format!("{} outputs, expected {expected}", out.len()),
            });
        }
        Ok(Encoded {
            image: image.clone(),
            features: output("encoder", &out[0], c, h, w)?,
            boundary: output("encoder", &out[1], 3, h, w)?,
            corner: output("encoder", &out[2], 1, h, w)?,
            free_floor: out
                .get(3)
                .map(|m| output("encoder", m, 1, h, w))
                .transpose()?,
        })
    }

    /// The layout depth of `room` on the network grid — G_D's prior — or a flat
    /// [`FLAT_PRIOR_M`] without a room.
    ///
    /// # Errors
    /// [`PipelineError::Geometry`] when the room cannot be drawn.
    pub fn layout_depth(&self, room: Option<&Room>) -> Result<FeatureMap, PipelineError> {
        prior_depth(room, self.info.height)
    }

    /// The free-floor depth G_D of a free-floor model reads beside the layout depth `prior`:
    /// the prior with an upright face where each column's free floor ends
    /// ([`pnvs_core::free_floor`]), from `encoded`'s mask and the camera height of `room`;
    /// without a room (a flat prior, no camera height) the prior itself.
    ///
    /// # Errors
    /// [`PipelineError::Input`] when `encoded` has no free-floor mask.
    pub fn free_floor_depth(
        &self,
        encoded: &Encoded,
        room: Option<&Room>,
        prior: &FeatureMap,
    ) -> Result<FeatureMap, PipelineError> {
        let mask = encoded.free_floor.as_ref().ok_or_else(|| {
            PipelineError::Input("the encoder's outputs have no free-floor mask".into())
        })?;
        self.check(mask, 1, "the free-floor mask")?;
        let mut depth = prior.clone();
        if let Some(room) = room {
            let mut rows = vec![0.0f32; mask.width()];
            pnvs_core::free_floor::rows(mask.view(), &mut rows)?;
            pnvs_core::free_floor::depth(depth.view_mut(), &rows, room.camera_height())?;
        }
        Ok(depth)
    }

    /// What `depth.onnx` (G_D) reads beside the panorama, in its input order: the layout depth
    /// of `room` ([`Models::layout_depth`]), for a free-floor model its free-floor depth
    /// ([`Models::free_floor_depth`]) and, for a model that reads it
    /// ([`crate::ModelInfo::room_trust`]), the room's trust: 1 everywhere for a given room, 0 for
    /// an estimated one or none (a flat prior is nothing to follow).
    ///
    /// # Errors
    /// [`PipelineError::Geometry`] when the room cannot be drawn, [`PipelineError::Input`]
    /// when a free-floor model's `encoded` has no free-floor mask.
    pub fn depth_priors(
        &self,
        encoded: &Encoded,
        room: Option<&Room>,
        trust: RoomTrust,
    ) -> Result<Vec<FeatureMap>, PipelineError> {
        let prior = self.layout_depth(room)?;
        let free_floor = if self.info.free_floor {
            Some(self.free_floor_depth(encoded, room, &prior)?)
        } else {
            None
        };
        let trust = if self.info.room_trust {
            let given = room.is_some() && trust == RoomTrust::Given;
            let value = if given { 1.0 } else { 0.0 };
            let (h, w) = (prior.height(), prior.width());
            Some(FeatureMap::from_vec(vec![value; h * w], 1, h, w)?)
        } else {
            None
        };
        Ok(std::iter::once(prior)
            .chain(free_floor)
            .chain(trust)
            .collect())
    }

    /// Runs `depth.onnx` (G_D): the source's distance map on the network grid, metres, refined
    /// from the layout depth of `room` ([`Models::layout_depth`]) and, for a free-floor model,
    /// its free-floor depth ([`Models::free_floor_depth`]), following a given room and
    /// correcting an estimated one where the model reads the room's `trust`
    /// ([`Models::depth_priors`]). Cheap next to the encoder, so a corrected room only re-runs
    /// this.
    ///
    /// The estimate is the mean of G_D's reading of the panorama and of its mirror image
    /// (brought back), as G_L's room is the consensus of views ([`Models::layout_views`]): two
    /// passes side by side on the pool. G_D was trained on mirrored rooms, but it reads the two
    /// differently where it is unsure, and their mean gains 0.07–0.10 dB on the held-out hard
    /// set's `pnvs-full` (`models/MODEL_CARD.md`). Turning the panorama instead gains nothing:
    /// G_D pads around the seam, so it reads a turned panorama the same.
    ///
    /// # Errors
    /// [`PipelineError::Model`] when tract fails or the output is not finite.
    pub fn estimate_depth(
        &self,
        encoded: &Encoded,
        room: Option<&Room>,
        trust: RoomTrust,
    ) -> Result<FeatureMap, PipelineError> {
        let h = self.info.height;
        self.check(&encoded.image, 3, "the panorama")?;
        let priors = self.depth_priors(encoded, room, trust)?;
        let read = |image: &FeatureMap, priors: &[FeatureMap]| {
            let mut inputs = tvec![tensor(image.view())?];
            for prior in priors {
                inputs.push(tensor(prior.view())?);
            }
            let out = run("depth", &self.depth, inputs)?;
            let first = out.first().ok_or(PipelineError::Model {
                name: "depth",
                message: "no output".into(),
            })?;
            output("depth", first, 1, h, 2 * h)
        };
        let (depth, mirror) = crate::join(
            || read(&encoded.image, &priors),
            || {
                let priors: Vec<_> = priors.iter().map(mirrored).collect();
                Ok::<_, PipelineError>(mirrored(&read(&mirrored(&encoded.image), &priors)?))
            },
        );
        let (mut depth, mirror) = (depth?, mirror?);
        for (d, m) in depth.as_mut_slice().iter_mut().zip(mirror.as_slice()) {
            *d = 0.5 * (*d + m);
        }
        Ok(depth)
    }

    fn check(&self, map: &FeatureMap, channels: usize, what: &str) -> Result<(), PipelineError> {
        let h = self.info.height;
        if map.channels() != channels || map.height() != h || map.width() != 2 * h {
            return Err(PipelineError::Input(format!(
                "{what} is {}×{}×{}, the networks take {channels}×{h}×{}",
                map.channels(),
                map.height(),
                map.width(),
                2 * h
            )));
        }
        Ok(())
    }

    /// Synthesizes the view from the camera moved by `translation` (metres, source camera frame:
    /// X right, Y forward, Z up) from a panorama on the network grid.
    ///
    /// # Errors
    /// Bad inputs, a network failure, [`PipelineError::NoRoom`] when no room fits an estimated
    /// layout and [`PipelineError::LeavesRoom`] when the translation leaves the room used
    /// (estimated or given; [`LayoutInput::NetworkIfFits`] drops the estimate instead).
    pub fn synthesize(
        &self,
        image: &FeatureMap,
        translation: DVec3,
        depth: DepthInput<'_>,
        layout: LayoutInput<'_>,
    ) -> Result<Synthesis, PipelineError> {
        let encoded = self.encode(image)?;
        self.synthesize_encoded(&encoded, translation, depth, layout)
    }

    /// [`Models::synthesize`] from the encoder's outputs (so one source serves many targets).
    ///
    /// # Errors
    /// As [`Models::synthesize`].
    pub fn synthesize_encoded(
        &self,
        encoded: &Encoded,
        translation: DVec3,
        depth: DepthInput<'_>,
        layout: LayoutInput<'_>,
    ) -> Result<Synthesis, PipelineError> {
        let source = self.source_layout(encoded, layout)?;
        let estimated;
        let depth = match depth {
            DepthInput::Network => {
                let trust = RoomTrust::of(source.fitted.is_some());
                estimated = self.estimate_depth(encoded, source.room.as_ref(), trust)?;
                estimated.as_slice()
            }
            DepthInput::Given(d) => d,
        };
        let prepared = self.prepare(encoded, depth)?;
        self.synthesize_with(&prepared, translation, source)
    }

    /// What `upsample.onnx` takes for the features `F_s`: their nearest 2× upsampling when the
    /// file expects the core to do it ([`crate::ModelInfo::core_upsampling`]), else `F_s` itself.
    ///
    /// # Errors
    /// Features too large to upsample.
    pub fn upsample_input<'a>(
        &self,
        features: &'a FeatureMap,
    ) -> Result<std::borrow::Cow<'a, FeatureMap>, PipelineError> {
        if !self.info.core_upsampling {
            return Ok(std::borrow::Cow::Borrowed(features));
        }
        let (c, h, w) = (features.channels(), features.height(), features.width());
        let mut up = FeatureMap::zeros(c, 2 * h, 2 * w)?;
        upsample_nearest_2x(features.view(), up.view_mut())?;
        Ok(std::borrow::Cow::Owned(up))
    }

    /// What the splat takes from one source whatever the camera: the features and the depth
    /// (`H × W` metres on the network grid), both 2× upsampled when the model has
    /// `upsample.onnx` ([`Models::prepare_features`], [`Models::prepare_depth`]).
    ///
    /// # Errors
    /// A depth map of the wrong size, or a network failure.
    pub fn prepare(&self, encoded: &Encoded, depth: &[f32]) -> Result<Prepared, PipelineError> {
        Ok(Prepared {
            depth: self.prepare_depth(depth)?,
            features: self.prepare_features(encoded)?,
        })
    }

    /// `F_s` as the splat takes it: the encoder's features, 2× upsampled by `upsample.onnx`
    /// when the model has it. They depend on neither the room nor the depth, so a scene runs
    /// this beside G_D and keeps the result when its room changes.
    ///
    /// # Errors
    /// A network failure.
    pub fn prepare_features(&self, encoded: &Encoded) -> Result<FeatureMap, PipelineError> {
        let (h, c) = (self.info.height, self.info.channels);
        let Some(plan) = &self.upsample else {
            return Ok(encoded.features.clone());
        };
        let input = self.upsample_input(&encoded.features)?;
        let out = run("upsample", plan, tvec![tensor(input.view())?])?;
        let first = out.first().ok_or(PipelineError::Model {
            name: "upsample",
            message: "no output".into(),
        })?;
        output("upsample", first, c, 2 * h, 4 * h)
    }

    /// `D_s` on the grid of [`Models::prepare_features`]: `depth` (`H × W` metres on the
    /// network grid), nearest 2× upsampled when the model has `upsample.onnx`.
    ///
    /// # Errors
    /// A depth map of the wrong size.
    pub fn prepare_depth(&self, depth: &[f32]) -> Result<Vec<f32>, PipelineError> {
        let h = self.info.height;
        let w = 2 * h;
        if depth.len() != h * w {
            return Err(PipelineError::Input(format!(
                "the depth map has {} values, the networks take {h}×{w}",
                depth.len()
            )));
        }
        if self.upsample.is_none() {
            return Ok(depth.to_vec());
        }
        let mut d2 = FeatureMap::zeros(1, 2 * h, 2 * w)?;
        upsample_nearest_2x(FeatureMapRef::from_slice(depth, 1, h, w)?, d2.view_mut())?;
        Ok(d2.into_vec())
    }

    /// The source room a layout input gives (fitted with the camera height, or given).
    fn source_layout(
        &self,
        encoded: &Encoded,
        layout: LayoutInput<'_>,
    ) -> Result<SourceLayout, PipelineError> {
        Ok(match layout {
            LayoutInput::Network(height) => {
                let fitted = self.fit_room(encoded, height)?;
                SourceLayout {
                    room: Some(fitted.room.clone()),
                    fitted: Some(fitted),
                    error: None,
                    strict: true,
                }
            }
            LayoutInput::NetworkIfFits(height) => match self.fit_room(encoded, height) {
                Ok(fitted) => SourceLayout {
                    room: Some(fitted.room.clone()),
                    fitted: Some(fitted),
                    error: None,
                    strict: false,
                },
                Err(e) => SourceLayout {
                    room: None,
                    fitted: None,
                    error: Some(e),
                    strict: false,
                },
            },
            LayoutInput::Room(room) => SourceLayout {
                room: Some(room.clone()),
                fitted: None,
                error: None,
                strict: true,
            },
        })
    }

    /// [`Models::synthesize_encoded`] from [`Models::prepare`]'s result.
    ///
    /// # Errors
    /// As [`Models::synthesize`].
    pub fn synthesize_prepared(
        &self,
        encoded: &Encoded,
        prepared: &Prepared,
        translation: DVec3,
        layout: LayoutInput<'_>,
    ) -> Result<Synthesis, PipelineError> {
        let source = self.source_layout(encoded, layout)?;
        self.synthesize_with(prepared, translation, source)
    }

    fn synthesize_with(
        &self,
        prepared: &Prepared,
        translation: DVec3,
        source: SourceLayout,
    ) -> Result<Synthesis, PipelineError> {
        let (h, c) = (self.info.height, self.info.channels);
        let w = 2 * h;
        let SourceLayout {
            mut room,
            mut fitted,
            error: mut layout_error,
            strict,
        } = source;
        let moved = match room.as_ref().map(|r| move_in(r, translation)) {
            Some(Ok(moved)) => Some(moved),
            Some(Err(e)) if strict => return Err(e),
            Some(Err(e)) => {
                // The estimate is too small for a move known to stay in the real room.
                room = None;
                fitted = None;
                layout_error = Some(e);
                None
            }
            None => None,
        };
        let mut boundary = FeatureMap::zeros(3, h, w)?;
        let mut corner = FeatureMap::zeros(1, h, w)?;
        if let Some(moved) = &moved {
            draw_layout_maps(
                moved,
                boundary.view_mut(),
                corner.view_mut(),
                Sigma::default(),
            )?;
        }
        let mut warped = FeatureMap::zeros(c, h, w)?;
        let (mut coverage, mut zbuf) = (vec![0.0; h * w], vec![0.0; h * w]);
        splat(
            prepared.features.view(),
            &prepared.depth,
            translation,
            SplatOutput {
                features: warped.view_mut(),
                weights: &mut coverage,
                depth: &mut zbuf,
            },
            SplatOptions::default(),
            None,
        )?;
        let out = run(
            "synth",
            &self.synth,
            tvec![
                tensor(warped.view())?,
                tensor(boundary.view())?,
                tensor(corner.view())?
            ],
        )?;
        let first = out.first().ok_or(PipelineError::Model {
            name: "synth",
            message: "no output".into(),
        })?;
        let mut image = output("synth", first, 3, h, w)?;
        keep_base_in_holes(&mut image, &warped)?;
        Ok(Synthesis {
            image,
            coverage,
            depth: zbuf,
            room,
            moved,
            fitted,
            layout_error,
            boundary,
            corner,
        })
    }
}

/// The same room seen from the camera moved by `translation`.
///
/// # Errors
/// [`PipelineError::LeavesRoom`] (with the room's extent) unless the moved camera is strictly
/// inside the room, [`PipelineError::Geometry`] for a non-finite translation.
///
/// # Examples
/// ```
/// # use pnvs_core::{DVec2, DVec3, Room};
/// let square = [DVec2::new(-2.0, -2.0), DVec2::new(2.0, -2.0), DVec2::new(2.0, 2.0), DVec2::new(-2.0, 2.0)];
/// let room = Room::new(&square, -1.5, 1.0).unwrap();
/// assert!(pnvs_pipeline::pipeline::move_in(&room, DVec3::new(1.0, 0.0, 0.0)).is_ok());
/// let e = pnvs_pipeline::pipeline::move_in(&room, DVec3::new(3.0, 0.0, 0.0)).unwrap_err();
/// assert!(e.to_string().starts_with("a move by (3, 0, 0) m leaves the room"));
/// ```
pub fn move_in(room: &Room, translation: DVec3) -> Result<Room, PipelineError> {
    room.moved(translation).map_err(|e| match e {
        pnvs_core::Error::CameraOutsideRoom => PipelineError::LeavesRoom {
            translation,
            extent: Extent::of(room),
        },
        e => PipelineError::Geometry(e),
    })
}

/// Where the splat leaves holes, replaces G_S's view by the push–pull fill of the warped
/// colours, blended as G_S's own base is (`a = clamp(2·coverage, 0, 1)`, `image = a·image +
/// (1 − a)·fill`; the coverage is channel 3 of the warped features).
///
/// G_S predicts a correction of a push–pull base; measured on the held-out hard rooms, that
/// correction makes the pixels the source does not see 2.5 dB worse than the base alone
/// (`models/MODEL_CARD.md`), so it is kept only where the source sees.
fn keep_base_in_holes(image: &mut FeatureMap, warped: &FeatureMap) -> Result<(), PipelineError> {
    let plane = image.plane_len();
    let (colours, rest) = warped.as_slice().split_at(3 * plane);
    let coverage = &rest[..plane];
    let holes: Vec<bool> = coverage.iter().map(|&c| c < 0.5).collect();
    if !holes.contains(&true) {
        return Ok(());
    }
    // The splat's colours are premultiplied by the coverage (F = Σw·F_s / (Σw + ε)).
    let unpremultiplied: Vec<f32> = colours
        .chunks_exact(plane)
        .flat_map(|ch| ch.iter().zip(coverage).map(|(&x, &c)| x / c.max(1e-6)))
        .collect();
    let mut base = FeatureMap::from_vec(unpremultiplied, 3, image.height(), image.width())?;
    crate::kernels::push_pull(&mut base, &holes)?;
    for (out, fill) in image
        .as_mut_slice()
        .chunks_exact_mut(plane)
        .zip(base.as_slice().chunks_exact(plane))
    {
        for ((o, &f), &c) in out.iter_mut().zip(fill).zip(coverage) {
            let a = (2.0 * c).clamp(0.0, 1.0);
            *o = a * *o + (1.0 - a) * f.clamp(0.0, 1.0);
        }
    }
    Ok(())
}

impl Models {
    /// G_L's boundary and corner maps of the panorama of `encoded` mirrored left–right and
    /// turned by [`layout_turn`] columns, each brought back to the panorama's frame: the views
    /// [`Models::fit_room`] takes the consensus of beside the encoder's own. Two G_L passes,
    /// side by side on the pool.
    ///
    /// # Errors
    /// [`PipelineError::Model`] when tract fails or the outputs are not finite.
    pub fn layout_views(
        &self,
        encoded: &Encoded,
    ) -> Result<[(FeatureMap, FeatureMap); 2], PipelineError> {
        let image = &encoded.image;
        self.check(image, 3, "the panorama")?;
        let (h, w) = (image.height(), image.width());
        let turn = layout_turn(w);
        let read = |view: FeatureMap, back: &(dyn Fn(&FeatureMap) -> FeatureMap + Sync)| {
            let out = self.encoder.layout(tvec![tensor(view.view())?])?;
            let (Some(boundary), Some(corner)) = (out.first(), out.get(1)) else {
                return Err(PipelineError::Model {
                    name: "encoder",
                    message: format!("{} layout outputs, expected at least 2", out.len()),
                });
            };
            Ok((
                back(&output("encoder", boundary, 3, h, w)?),
                back(&output("encoder", corner, 1, h, w)?),
            ))
        };
        let (mirror, turn_view) = crate::join(
            || read(mirrored(image), &mirrored),
            || read(turned(image, turn), &|m| turned(m, w - turn)),
        );
        Ok([mirror?, turn_view?])
    }

    /// The room post-processing fits to G_L's maps with the camera `height`: the consensus of
    /// the rooms fitted to the encoder's maps and to [`Models::layout_views`]
    /// ([`pnvs_core::fit_layout_views`]).
    ///
    /// # Errors
    /// [`PipelineError::NoRoom`] with the core's reason when none fits; a network failure.
    pub fn fit_room(
        &self,
        encoded: &Encoded,
        height: CameraHeight,
    ) -> Result<FittedLayout, PipelineError> {
        let others = self.layout_views(encoded)?;
        let views: Vec<_> = core::iter::once((encoded.boundary.view(), encoded.corner.view()))
            .chain(others.iter().map(|(b, c)| (b.view(), c.view())))
            .collect();
        fit_layout_views(&views, height, FitOptions::default()).map_err(PipelineError::NoRoom)
    }
}

/// What the networks make of one panorama on their grid, whatever the camera: the encoder's
/// outputs, the room post-processing fits to G_L's maps with the camera height (or why none
/// fits), and G_D's depth over that room's layout depth (over the flat [`FLAT_PRIOR_M`] without
/// one). The one way the evaluation tools open a panorama; [`crate::Scene`] adds the
/// full-resolution caches and needs a room.
#[derive(Clone, Debug)]
pub struct Estimate {
    /// The encoder's outputs.
    pub encoded: Encoded,
    /// The fitted room, or [`PipelineError::NoRoom`].
    pub fitted: Result<FittedLayout, PipelineError>,
    /// G_D's depth on the network grid, metres.
    pub depth: FeatureMap,
}

impl Estimate {
    /// The fitted room, if one fits.
    #[must_use]
    pub fn room(&self) -> Option<&Room> {
        self.fitted.as_ref().ok().map(|f| &f.room)
    }
}

impl Models {
    /// The encoder's outputs for `image` (any 2:1 size, fitted to the network grid) and the room
    /// post-processing fits to them with the camera `height` (or why none fits).
    ///
    /// # Errors
    /// As [`Models::fit_image`] and [`Models::encode`]; no fitting room is not an error here.
    pub fn encode_and_fit(
        &self,
        image: &FeatureMap,
        height: CameraHeight,
    ) -> Result<(Encoded, Result<FittedLayout, PipelineError>), PipelineError> {
        let encoded = self.encode(&self.fit_image(image)?)?;
        let fitted = self.fit_room(&encoded, height);
        Ok((encoded, fitted))
    }

    /// [`Models::encode_and_fit`], then G_D over the fitted room: the [`Estimate`] of `image`.
    ///
    /// # Errors
    /// As [`Models::encode_and_fit`] and [`Models::estimate_depth`].
    pub fn estimate(
        &self,
        image: &FeatureMap,
        height: CameraHeight,
    ) -> Result<Estimate, PipelineError> {
        let (encoded, fitted) = self.encode_and_fit(image, height)?;
        let room = fitted.as_ref().ok().map(|f| &f.room);
        let depth = self.estimate_depth(&encoded, room, RoomTrust::Estimated)?;
        Ok(Estimate {
            encoded,
            fitted,
            depth,
        })
    }
}

/// [`Models::prepare`]'s result: what the splat of one source needs whatever the camera.
#[derive(Clone, Debug)]
pub struct Prepared {
    /// `F_s`, 2× upsampled when the model has `upsample.onnx`.
    pub features: FeatureMap,
    /// `D_s` on the grid of `features`, metres.
    pub depth: Vec<f32>,
}

/// The source room of a [`LayoutInput`], before any move.
struct SourceLayout {
    room: Option<Room>,
    fitted: Option<FittedLayout>,
    error: Option<PipelineError>,
    /// A move out of the room is an error (otherwise the layout is dropped).
    strict: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_learned_view_keeps_the_push_pull_base_in_the_holes() {
        let (h, w) = (8, 16);
        let plane = h * w;
        // A grey-blue splat with a hole over columns 6..10; G_S's view is red everywhere.
        let mut warped = FeatureMap::zeros(4, h, w).unwrap();
        for k in 0..plane {
            let covered = !(6..10).contains(&(k % w));
            let c = if covered { 0.8 } else { 0.0 };
            warped.as_mut_slice()[k] = 0.2 * c;
            warped.as_mut_slice()[plane + k] = 0.4 * c;
            warped.as_mut_slice()[2 * plane + k] = 0.6 * c;
            warped.as_mut_slice()[3 * plane + k] = c;
        }
        let mut image = FeatureMap::zeros(3, h, w).unwrap();
        image.as_mut_slice()[..plane].fill(1.0);
        keep_base_in_holes(&mut image, &warped).unwrap();
        for k in 0..plane {
            let px: Vec<f32> = (0..3).map(|c| image.as_slice()[c * plane + k]).collect();
            if (6..10).contains(&(k % w)) {
                // The fill of a uniform colour is that colour.
                for (x, want) in px.iter().zip([0.2, 0.4, 0.6]) {
                    assert!((x - want).abs() < 1e-5, "{k}: {px:?}");
                }
            } else {
                assert_eq!(px, [1.0, 0.0, 0.0], "{k}");
            }
        }
    }
}
