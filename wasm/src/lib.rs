//! pnvs in the browser: the bindings the web page calls (they run in wasm32; natively they only
//! compile). The pipeline of [`pnvs_pipeline::scene`] behind a typed wasm-bindgen API. Every error becomes a JS `Error`
//! carrying the pipeline's message.
//!
//! The page fetches the networks from its own origin and hands their bytes to [`Pipeline::new`];
//! [`Pipeline::open`] takes a decoded panorama (RGBA bytes, any 2:1 size) and an optional layout
//! file and returns a [`Panorama`], whose [`Panorama::preview`] and [`Panorama::view`] render
//! the moved camera.

use std::rc::Rc;

use pnvs_core::{
    CameraHeight, Clearance, DVec2, DVec3, Equirect, FeatureMap, Limits, Room, ZBuffer,
};
use wasm_bindgen::prelude::*;

use pnvs_core::mesh::Cut;
use pnvs_formats::metadata::CroppedArea;
use pnvs_formats::path::{self, CameraPath, Keyframe};
use pnvs_formats::radiance::{self, HdrFormat};
use pnvs_pipeline::scene::panorama_from_bytes;
use pnvs_pipeline::{ModelInfo, Models, PipelineError, Scene, SceneLayout};

/// `initThreadPool(n)`, in the build with the `threads` feature: starts `n` Web Workers that share
/// the module's memory and makes them the rayon pool the splat, the fill and the networks run on.
/// It returns a promise; the page awaits it once, in its worker, before loading the networks.
#[cfg(all(feature = "threads", target_arch = "wasm32"))]
pub use wasm_bindgen_rayon::init_thread_pool;

/// Widest panorama [`Pipeline::open`] takes: the output is at most 2048 wide and its splat source
/// twice that, so anything wider only costs memory (a 16384 × 8192 panorama would need 1.6 GB as
/// floats); the page downscales wider ones to this when it decodes them ([`max_open_width`]).
pub const MAX_OPEN_WIDTH: u32 = 4096;

/// [`MAX_OPEN_WIDTH`], for the page's decoder.
#[wasm_bindgen(js_name = maxOpenWidth)]
pub fn max_open_width() -> u32 {
    MAX_OPEN_WIDTH
}

/// The most pixels a panorama file may claim ([`Limits::DEFAULT`]): the page refuses larger
/// files from their header, before decoding them.
#[wasm_bindgen(js_name = maxPixels)]
pub fn max_pixels() -> f64 {
    Limits::DEFAULT.image_pixels as f64
}

fn js(e: impl std::fmt::Display) -> JsError {
    JsError::new(&e.to_string())
}

/// The margins the page's camera keeps from the room ([`Clearance::VIEWER`]): `[wall, floor,
/// ceiling]`, metres.
#[wasm_bindgen(js_name = cameraClearance)]
pub fn camera_clearance() -> Vec<f64> {
    let c = Clearance::VIEWER;
    vec![c.wall(), c.floor(), c.ceiling()]
}

/// Whether the camera may stand at `(x, y, z)` metres (source camera frame) in the room whose
/// floor plan is `plan` (`x, y` pairs, metres) between `floor_z` and `ceiling_z`: the core's
/// [`Room::is_clear`] with [`Clearance::VIEWER`], the one rule the page's floor plan and walk
/// use. A plan that makes no room around the source camera allows nothing.
#[wasm_bindgen(js_name = cameraClear)]
pub fn camera_clear(plan: &[f64], floor_z: f64, ceiling_z: f64, x: f64, y: f64, z: f64) -> bool {
    if plan.len() % 2 != 0 {
        return false;
    }
    let corners: Vec<DVec2> = plan
        .chunks_exact(2)
        .map(|p| DVec2::new(p[0], p[1]))
        .collect();
    Room::new(&corners, floor_z, ceiling_z)
        .is_ok_and(|room| room.is_clear(DVec3::new(x, y, z), Clearance::VIEWER))
}

/// A fly-through's keyframes from the page: `x, y, z, yaw, pitch` each (metres, radians).
fn camera_path(keys: &[f64], closed: bool) -> Result<CameraPath, JsError> {
    if keys.len() % 5 != 0 || keys.iter().any(|v| !v.is_finite()) {
        return Err(JsError::new(
            "a camera path is x, y, z, yaw, pitch per keyframe, all finite numbers",
        ));
    }
    let keyframes: Vec<Keyframe> = keys
        .chunks_exact(5)
        .map(|k| Keyframe {
            position: DVec3::new(k[0], k[1], k[2]),
            yaw: k[3].to_degrees(),
            pitch: k[4].to_degrees(),
        })
        .collect();
    if keyframes.iter().any(|k| !(-90.0..=90.0).contains(&k.pitch)) {
        return Err(JsError::new("a keyframe's pitch is beyond ±90°"));
    }
    if keyframes.len() < 2 {
        return Err(js(pnvs_formats::FormatError::PathKeyframes {
            found: keyframes.len(),
        }));
    }
    Ok(CameraPath { keyframes, closed })
}

/// The poses of a fly-through's frames at `fps` frames a second, walking at `speed` metres a
/// second: `keys` holds `x, y, z, yaw, pitch` per keyframe (metres, radians), `closed` joins the
/// last back to the first; the result the same five numbers per frame. The sampling
/// `pnvs render-path` does ([`path::sample`]).
#[wasm_bindgen(js_name = samplePath)]
pub fn sample_path(keys: &[f64], closed: bool, fps: f64, speed: f64) -> Result<Vec<f64>, JsError> {
    let poses = path::sample(&camera_path(keys, closed)?, fps, speed).map_err(js)?;
    Ok(poses
        .iter()
        .flat_map(|p| [p.position.x, p.position.y, p.position.z, p.yaw, p.pitch])
        .collect())
}

/// The camera path file of keyframes given as [`sample_path`] takes them, for `pnvs render-path
/// --path`: to 0.1 mm and 0.001° ([`path::rounded`], [`path::format`]).
#[wasm_bindgen(js_name = formatPath)]
pub fn format_path(keys: &[f64], closed: bool) -> Result<String, JsError> {
    Ok(path::format(&path::rounded(&camera_path(keys, closed)?)))
}

/// A panorama made upright ([`straighten`]).
#[wasm_bindgen]
pub struct Upright {
    rgba: Vec<u8>,
    rotation: pnvs_core::upright::Rotation,
    tilt: pnvs_core::upright::Tilt,
    source: pnvs_pipeline::upright::Source,
    applied: bool,
    note: String,
}

#[wasm_bindgen]
impl Upright {
    /// The pitch decided on, degrees (0 when taken as upright).
    #[wasm_bindgen(getter)]
    pub fn pitch(&self) -> f64 {
        self.tilt.pitch_degrees()
    }

    /// The roll decided on, degrees.
    #[wasm_bindgen(getter)]
    pub fn roll(&self) -> f64 {
        self.tilt.roll_degrees()
    }

    /// Whether the panorama was turned (a tilt above 0.25°); when not, [`Upright::rgba`] is the
    /// input.
    #[wasm_bindgen(getter)]
    pub fn applied(&self) -> bool {
        self.applied
    }

    /// Where the tilt came from: `"given"`, `"pose"` (the file's GPano XMP), `"estimated"`,
    /// `"off"` or `"none"` (too few straight edges).
    #[wasm_bindgen(getter)]
    pub fn source(&self) -> String {
        use pnvs_pipeline::upright::Source;
        match self.source {
            Source::Given => "given",
            Source::Pose => "pose",
            Source::Estimated => "estimated",
            Source::Off => "off",
            Source::NoLines(_) => "none",
        }
        .to_owned()
    }

    /// What was done, in words ([`pnvs_pipeline::upright::Straightened::note`]).
    #[wasm_bindgen(getter)]
    pub fn note(&self) -> String {
        self.note.clone()
    }

    /// The upright panorama's RGBA bytes (taken: a second call returns nothing).
    pub fn rgba(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.rgba)
    }

    /// A per-pixel mask (`1` set) of the panorama turned as the panorama was (a copy when it
    /// was not): which pixels the camera saw, for a placed panorama ([`Placed::known`]).
    ///
    /// # Errors
    /// A mask of another size than `width × height`.
    #[wasm_bindgen(js_name = turnedMask)]
    pub fn turned_mask(
        &self,
        mask: &[u8],
        width: usize,
        height: usize,
    ) -> Result<Vec<u8>, JsError> {
        if !self.applied {
            return Ok(mask.to_vec());
        }
        let bools: Vec<bool> = mask.iter().map(|&k| k != 0).collect();
        let turned = pnvs_pipeline::upright::turned_mask(&bools, width, height, &self.rotation)
            .map_err(js)?;
        Ok(turned.into_iter().map(u8::from).collect())
    }

    /// An HDR panorama's radiance turned as the panorama was (a copy when it was not).
    ///
    /// # Errors
    /// A radiance map of another size than the panorama that was straightened.
    pub fn turned(&self, radiance: &Radiance) -> Result<Radiance, JsError> {
        let linear = if self.applied {
            pnvs_pipeline::upright::rotated(&radiance.linear, &self.rotation).map_err(js)?
        } else {
            radiance.linear.clone()
        };
        Ok(Radiance {
            linear,
            ..*radiance
        })
    }
}

/// The rotation that turns a view of a panorama straightened by `pitch`, `roll` (degrees) back
/// into the orientation of the file it came from (the inverse of the leveling), or `None` when
/// both are absent.
fn turn_back_rotation(
    pitch: Option<f64>,
    roll: Option<f64>,
) -> Result<Option<pnvs_core::upright::Rotation>, JsError> {
    match (pitch, roll) {
        (Some(p), Some(r)) => {
            let tilt = pnvs_core::upright::Tilt::from_degrees(p, r)
                .map_err(|e| js(format!("tilt: {e}")))?;
            Ok(Some(tilt.leveling().inverse()))
        }
        (None, None) => Ok(None),
        _ => Err(js("a turn back needs both the pitch and the roll")),
    }
}

/// A panorama (RGBA, 2:1) made from a panorama straightened by `pitch`, `roll` (degrees), turned
/// back into the orientation of the file it came from, as `pnvs synthesize` writes its views
/// unless told to keep them upright.
///
/// # Errors
/// A buffer of the wrong length, an image that is not 2:1, angles out of range.
#[wasm_bindgen(js_name = turnBack)]
pub fn turn_back(
    rgba: &[u8],
    width: u32,
    height: u32,
    pitch: f64,
    roll: f64,
) -> Result<Vec<u8>, JsError> {
    Limits::DEFAULT.check_image(width, height).map_err(js)?;
    let image = panorama_from_bytes(rgba, 4, width as usize, height as usize).map_err(js)?;
    image.grid().map_err(js)?;
    let rotation = turn_back_rotation(Some(pitch), Some(roll))?
        .unwrap_or(pnvs_core::upright::Rotation::IDENTITY);
    let turned = pnvs_pipeline::upright::rotated(&image, &rotation).map_err(js)?;
    Ok(self::rgba(&turned))
}

/// Whether a file is HDR (Radiance `.hdr` or OpenEXR, by its first bytes): the browser decodes
/// neither, [`decode_radiance`] does.
#[wasm_bindgen(js_name = isHdr)]
pub fn is_hdr(file: &[u8]) -> bool {
    radiance::sniff(file).is_some()
}

/// An HDR panorama decoded by the bindings: its linear radiance (at most
/// [`pnvs_pipeline::scene::MAX_OUTPUT_HEIGHT`] rows, area-averaged down: the views are no
/// larger) and the tone-mapped copy the page shows and the networks see.
#[wasm_bindgen]
pub struct Radiance {
    linear: FeatureMap,
    tone: pnvs_core::tonemap::ToneMap,
    format: HdrFormat,
    original: (usize, usize),
    clamped: usize,
}

/// Decodes a Radiance HDR or OpenEXR file ([`pnvs_formats::radiance`]) with the page's limits.
///
/// # Errors
/// A file over the limits, one the codec cannot decode, a NaN or infinite pixel, a panorama that
/// is not 2:1.
#[wasm_bindgen(js_name = decodeRadiance)]
pub fn decode_radiance(file: &[u8]) -> Result<Radiance, JsError> {
    let decoded = radiance::decode(file, &Limits::DEFAULT).map_err(js)?;
    let image = decoded.image;
    let original = (image.width(), image.height());
    if let Err(e) = image.grid() {
        return Err(js(format!(
            "a {}×{} {} file: an equirectangular panorama must be 2:1 ({e})",
            original.0, original.1, decoded.format
        )));
    }
    let height = image.height().min(pnvs_pipeline::scene::MAX_OUTPUT_HEIGHT);
    let linear = pnvs_core::resample::fit(&image, height).map_err(js)?;
    let (_, tone) = pnvs_pipeline::scene::tone_mapped(&linear).map_err(js)?;
    Ok(Radiance {
        linear,
        tone,
        format: decoded.format,
        original,
        clamped: decoded.clamped,
    })
}

#[wasm_bindgen]
impl Radiance {
    /// Width of the decoded radiance (the file's, or less when it had over 1024 rows).
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> usize {
        self.linear.width()
    }

    /// Height of the decoded radiance.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> usize {
        self.linear.height()
    }

    /// The file's width.
    #[wasm_bindgen(getter, js_name = originalWidth)]
    pub fn original_width(&self) -> usize {
        self.original.0
    }

    /// The file's height.
    #[wasm_bindgen(getter, js_name = originalHeight)]
    pub fn original_height(&self) -> usize {
        self.original.1
    }

    /// `"Radiance HDR"` or `"OpenEXR"`.
    #[wasm_bindgen(getter)]
    pub fn format(&self) -> String {
        self.format.to_string()
    }

    /// The factor the tone map puts on the radiance ([`pnvs_core::tonemap::ToneMap::exposure`]).
    #[wasm_bindgen(getter)]
    pub fn exposure(&self) -> f32 {
        self.tone.exposure()
    }

    /// The brightest value of the panorama.
    #[wasm_bindgen(getter)]
    pub fn peak(&self) -> f32 {
        self.tone.peak()
    }

    /// How many negative (out-of-gamut) values were read as zero.
    #[wasm_bindgen(getter)]
    pub fn clamped(&self) -> usize {
        self.clamped
    }

    /// The tone-mapped copy, RGBA bytes.
    pub fn rgba(&self) -> Result<Vec<u8>, JsError> {
        let mut shown = FeatureMap::zeros(3, self.height(), self.width()).map_err(js)?;
        self.tone
            .to_display(self.linear.view(), shown.view_mut())
            .map_err(js)?;
        Ok(rgba(&shown))
    }
}

/// The tilt that also lifts the straightened panorama's horizon by `lift` degrees at longitude
/// `lon` degrees ([`pnvs_core::upright::Tilt::corrected`]), from the tilt `pitch`, `roll`
/// (degrees) it was straightened by: `[pitch, roll]` in degrees, for a person dragging the
/// horizon.
///
/// # Errors
/// Angles out of range or not finite.
#[wasm_bindgen(js_name = correctTilt)]
pub fn correct_tilt(pitch: f64, roll: f64, lon: f64, lift: f64) -> Result<Vec<f64>, JsError> {
    let t = pnvs_core::upright::Tilt::from_degrees(pitch, roll)
        .and_then(|t| t.corrected(lon.to_radians(), lift.to_radians()))
        .map_err(|e| js(format!("tilt: {e}")))?;
    Ok(vec![t.pitch_degrees(), t.roll_degrees()])
}

/// Checks a panorama file's metadata before it is decoded ([`pnvs_formats::metadata`]):
/// malformed or contradictory metadata is refused with the reason; `width × height` is its size
/// from the header. For a panorama whose GPano XMP places it in only part of the sphere, the
/// part: `[left, top, width, height, full width, full height]` in the file's pixels (empty for a
/// whole one).
///
/// # Errors
/// As said.
#[wasm_bindgen(js_name = checkPlacement)]
pub fn check_placement(file: &[u8], width: u32, height: u32) -> Result<Vec<u32>, JsError> {
    Ok(placement(file, width, height)?.1.map_or(Vec::new(), |a| {
        vec![
            a.left,
            a.top,
            a.width,
            a.height,
            a.full_width,
            a.full_height,
        ]
    }))
}

/// A file's metadata and, for a panorama that covers part of the sphere, where it sits.
fn placement(
    file: &[u8],
    width: u32,
    height: u32,
) -> Result<(pnvs_formats::metadata::Metadata, Option<CroppedArea>), JsError> {
    let metadata = pnvs_formats::metadata::read(file).map_err(js)?;
    let area = match &metadata.gpano {
        Some(g) => g
            .cropped_area(width, height)
            .map_err(js)?
            .filter(|a| !a.is_whole()),
        None => None,
    };
    Ok((metadata, area))
}

/// `area` (of a `file_width`-wide file) for the file decoded at `width × height`, downscaled
/// by the same factor: the full sphere 2:1 and large enough to hold the image, the image
/// inside it.
fn scaled_area(area: CroppedArea, file_width: u32, width: u32, height: u32) -> CroppedArea {
    if width == file_width {
        return area;
    }
    let s = f64::from(width) / f64::from(file_width);
    let scale = |v: u32| (f64::from(v) * s).round() as u32;
    let full_height = scale(area.full_height).max(height).max(width.div_ceil(2));
    CroppedArea {
        full_width: 2 * full_height,
        full_height,
        left: scale(area.left).min(2 * full_height - width),
        top: scale(area.top).min(full_height - height),
        width,
        height,
    }
}

/// A panorama that covers part of the sphere ([`place`]).
#[wasm_bindgen]
pub struct Placed {
    rgba: Vec<u8>,
    known: Vec<u8>,
    area: CroppedArea,
}

#[wasm_bindgen]
impl Placed {
    /// Width of the full sphere.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> u32 {
        self.area.full_width
    }

    /// Height of the full sphere.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> u32 {
        self.area.full_height
    }

    /// The first row the image covers.
    #[wasm_bindgen(getter)]
    pub fn top(&self) -> u32 {
        self.area.top
    }

    /// The rows the image covers.
    #[wasm_bindgen(getter)]
    pub fn rows(&self) -> u32 {
        self.area.height
    }

    /// The full sphere's RGBA bytes, the unknown pixels filled by push–pull (taken: a second
    /// call returns nothing).
    pub fn rgba(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.rgba)
    }

    /// `1` where the camera saw the pixel, per pixel of the full sphere.
    pub fn known(&self) -> Vec<u8> {
        self.known.clone()
    }
}

/// Places a decoded panorama (RGBA, `width × height`) that covers only part of the sphere in the
/// whole one, where the GPano XMP of `file` (`file_width × file_height` before any downscaling)
/// says ([`pnvs_pipeline::placement::place`]); `None` for a panorama that covers all of it.
///
/// # Errors
/// A buffer of the wrong length, metadata that is malformed or contradicts the file, a full
/// sphere over the limits.
#[wasm_bindgen]
pub fn place(
    rgba: &[u8],
    width: u32,
    height: u32,
    file: &[u8],
    file_width: u32,
    file_height: u32,
) -> Result<Option<Placed>, JsError> {
    let Some(area) = placement(file, file_width, file_height)?.1 else {
        return Ok(None);
    };
    Limits::DEFAULT.check_image(width, height).map_err(js)?;
    let area = scaled_area(area, file_width, width, height);
    let image = panorama_from_bytes(rgba, 4, width as usize, height as usize).map_err(js)?;
    let placed = pnvs_pipeline::placement::place(&image, &area).map_err(js)?;
    Ok(Some(Placed {
        rgba: self::rgba(&placed.image),
        known: placed.known.iter().map(|&k| u8::from(k)).collect(),
        area,
    }))
}

/// Makes a decoded panorama (RGBA, 2:1, `width × height`) upright before it is opened, by the
/// rule `pnvs synthesize` follows ([`pnvs_pipeline::upright::straighten`]): the given `pitch`
/// and `roll` (degrees) when both are numbers, else the pose in the GPano XMP of `file` (the
/// bytes the person dropped, `file_width × file_height` before any downscaling; may be empty),
/// else the tilt found from the straight edges. `off` takes it as upright.
///
/// # Errors
/// A buffer of the wrong length, an image that is not 2:1, angles out of range, metadata that is
/// malformed or contradicts the file.
#[wasm_bindgen]
#[allow(clippy::too_many_arguments)] // the page's one call, each argument a plain value
pub fn straighten(
    rgba: &[u8],
    width: u32,
    height: u32,
    file: &[u8],
    file_width: u32,
    file_height: u32,
    off: bool,
    pitch: Option<f64>,
    roll: Option<f64>,
) -> Result<Upright, JsError> {
    use pnvs_pipeline::upright::{self, Mode};
    Limits::DEFAULT.check_image(width, height).map_err(js)?;
    let (metadata, _) = placement(file, file_width, file_height)?;
    let image = panorama_from_bytes(rgba, 4, width as usize, height as usize).map_err(js)?;
    image.grid().map_err(js)?;
    let mode = match (off, pitch, roll) {
        (true, _, _) => Mode::Off,
        (false, Some(p), Some(r)) => Mode::Given(
            pnvs_core::upright::Tilt::from_degrees(p, r).map_err(|e| js(format!("tilt: {e}")))?,
        ),
        _ => Mode::Auto,
    };
    let s = upright::straighten(image, metadata.gpano.as_ref(), mode).map_err(js)?;
    let applied = !s.rotation.is_identity();
    Ok(Upright {
        rgba: if applied {
            self::rgba(&s.image)
        } else {
            rgba.to_vec()
        },
        rotation: s.rotation,
        tilt: s.tilt,
        source: s.source,
        applied,
        note: s.note(),
    })
}

/// A triangle mesh over a panorama's depth ([`Panorama::mesh`]), for the walk viewer.
#[wasm_bindgen]
pub struct Mesh {
    inner: pnvs_core::mesh::Mesh,
}

#[wasm_bindgen]
impl Mesh {
    /// `x, y, z` per vertex, metres, the panorama's camera frame (X right, Y forward, Z up).
    pub fn positions(&self) -> Vec<f32> {
        self.inner.positions.clone()
    }

    /// `u, v` per vertex in the panorama, `[0, 1]`, `v` down.
    pub fn uvs(&self) -> Vec<f32> {
        self.inner.uvs.clone()
    }

    /// Three vertex indices per triangle kept.
    pub fn indices(&self) -> Vec<u32> {
        self.inner.indices.clone()
    }

    /// Triangles cut at depth discontinuities.
    #[wasm_bindgen(getter)]
    pub fn cut(&self) -> usize {
        self.inner.cut
    }
}

/// The networks, loaded.
#[wasm_bindgen]
pub struct Pipeline {
    models: Rc<Models>,
}

#[wasm_bindgen]
impl Pipeline {
    /// Loads the networks from the bytes of `model.json`, `encoder.onnx`, `depth.onnx`,
    /// `upsample.onnx` (when the model has one) and `synth.onnx`.
    ///
    /// # Errors
    /// The pipeline's message when a file is not what the model description says.
    #[wasm_bindgen(constructor)]
    pub fn new(
        model_json: &str,
        encoder: &[u8],
        depth: &[u8],
        upsample: Option<Vec<u8>>,
        synth: &[u8],
    ) -> Result<Pipeline, JsError> {
        let info = ModelInfo::parse(model_json.as_bytes(), &Limits::DEFAULT).map_err(js)?;
        let models =
            Models::from_bytes(info, encoder, depth, upsample.as_deref(), synth).map_err(js)?;
        Ok(Self {
            models: Rc::new(models),
        })
    }

    /// The networks' input height (the width is twice it).
    #[wasm_bindgen(getter, js_name = networkHeight)]
    pub fn network_height(&self) -> usize {
        self.models.info().height
    }

    /// Encodes a panorama: `rgba` holds `width × height` pixels, 4 bytes each (alpha ignored);
    /// `layout` is a layout file (layout.txt or HorizonNet JSON) for this image, or none to
    /// estimate it; `camera_height` is in metres. `known` (`1` per pixel the camera saw) marks a
    /// panorama placed in the sphere ([`place`]): its room is estimated from what is known
    /// ([`pnvs_pipeline::placement::scene`]) and its views mark what nobody saw
    /// ([`Frame::unseen`]).
    ///
    /// # Errors
    /// An image that is not 2:1 or wider than [`MAX_OPEN_WIDTH`], a buffer of the wrong length, a
    /// layout file that cannot be read or is not a room around the camera, a layout file with
    /// `known`, no room fitting the estimate.
    pub fn open(
        &self,
        rgba: &[u8],
        width: u32,
        height: u32,
        layout: Option<Vec<u8>>,
        camera_height: f64,
        known: Option<Vec<u8>>,
    ) -> Result<Panorama, JsError> {
        Limits::DEFAULT.check_image(width, height).map_err(js)?;
        if width > MAX_OPEN_WIDTH {
            return Err(js(format!(
                "a {width}×{height} panorama: downscale it to at most {MAX_OPEN_WIDTH} wide first"
            )));
        }
        let image = panorama_from_bytes(rgba, 4, width as usize, height as usize).map_err(js)?;
        let height =
            CameraHeight::new(camera_height).map_err(|e| js(format!("camera height: {e}")))?;
        if let Some(known) = known {
            if layout.is_some() {
                return Err(js(
                    "a layout file for a panorama that covers part of the sphere is not taken: \
                     its room is estimated from what it covers",
                ));
            }
            if known.len() != image.plane_len() {
                return Err(js(format!(
                    "a known-pixel mask of {} for a {}×{} panorama",
                    known.len(),
                    image.width(),
                    image.height()
                )));
            }
            let known: Vec<bool> = known.iter().map(|&k| k != 0).collect();
            let scene = pnvs_pipeline::placement::scene(&self.models, &image, &known, height)
                .map_err(js)?;
            // The mask at the scene's output size (the panorama's, at most 2048 × 1024).
            let (w, h) = (scene.source().width(), scene.source().height());
            let known = if w == width as usize {
                known
            } else {
                pnvs_pipeline::placement::fit_mask(&known, image.width(), image.height(), h)
                    .map_err(js)?
            };
            return Ok(Panorama {
                models: Rc::clone(&self.models),
                scene,
                hdr: None,
                known: Some(known),
            });
        }
        let points = match &layout {
            Some(bytes) => {
                let grid = image.grid().map_err(js)?;
                let file = pnvs_formats::layout::parse(bytes, grid, &Limits::DEFAULT)
                    .map_err(|e| js(format!("layout file: {e}")))?;
                Some(file.points)
            }
            None => None,
        };
        let layout = points
            .as_deref()
            .map_or(SceneLayout::Estimated, SceneLayout::Points);
        let scene = Scene::new(&self.models, &image, layout, height).map_err(|e| match e {
            PipelineError::Geometry(e) => {
                js(format!("the layout is not a room around the camera: {e}"))
            }
            e => js(e),
        })?;
        Ok(Panorama {
            models: Rc::clone(&self.models),
            scene,
            hdr: None,
            known: None,
        })
    }
}

/// One encoded panorama with its room, ready to be seen from moved cameras.
#[wasm_bindgen]
pub struct Panorama {
    models: Rc<Models>,
    scene: Scene,
    /// The format of an HDR panorama's file, which its HDR views are written in.
    hdr: Option<HdrFormat>,
    /// Which pixels of the output grid the camera saw, for a panorama placed in the sphere.
    known: Option<Vec<bool>>,
}

fn points_flat(points: &[DVec2]) -> Vec<f64> {
    points.iter().flat_map(|p| [p.x, p.y]).collect()
}

fn rgba(map: &FeatureMap) -> Vec<u8> {
    let plane = map.plane_len();
    let (r, rest) = map.as_slice().split_at(plane);
    let (g, b) = rest.split_at(plane);
    let mut out = vec![255; 4 * plane];
    for (((px, &r), &g), &b) in out.chunks_exact_mut(4).zip(r).zip(g).zip(&b[..plane]) {
        px[..3].copy_from_slice(&[quantize(r), quantize(g), quantize(b)]);
    }
    out
}

/// `round(255·x)` of `x` clamped to `[0, 1]`, halves away from zero as `f32::round` (what the
/// command line writes), without the call to a software `round` that wasm has no instruction
/// for: a 1024×512 view's two images took 15–20 ms with it.
fn quantize(x: f32) -> u8 {
    let y = x.clamp(0.0, 1.0) * 255.0;
    // Truncation, exact below 256 (NaN gives 0, as `round` does).
    let whole = y as u8;
    whole + u8::from(y - f32::from(whole) >= 0.5)
}

#[wasm_bindgen]
impl Panorama {
    /// Width of the output grid (the source's, at most 2048).
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> usize {
        self.scene.source().width()
    }

    /// Height of the output grid (at most 1024).
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> usize {
        self.scene.source().height()
    }

    /// Gives the scene an HDR panorama's radiance (turned as the panorama was,
    /// [`Upright::turned`]): the views then carry radiance, [`Panorama::view_hdr`].
    ///
    /// # Errors
    /// Radiance of another shape than the panorama.
    #[wasm_bindgen(js_name = setRadiance)]
    pub fn set_radiance(&mut self, radiance: &Radiance) -> Result<(), JsError> {
        if (radiance.width(), radiance.height()) != (self.width(), self.height()) {
            return Err(js(format!(
                "radiance of {}×{} for a {}×{} panorama",
                radiance.width(),
                radiance.height(),
                self.width(),
                self.height()
            )));
        }
        self.scene
            .set_radiance(&radiance.linear, radiance.tone)
            .map_err(js)?;
        self.hdr = Some(radiance.format);
        Ok(())
    }

    /// Whether the panorama is HDR ([`Panorama::set_radiance`]).
    #[wasm_bindgen(getter)]
    pub fn hdr(&self) -> bool {
        self.hdr.is_some()
    }

    /// The file extension of the HDR views (`"hdr"` or `"exr"`, the panorama's own), empty for
    /// a panorama that is not HDR.
    #[wasm_bindgen(getter, js_name = hdrExtension)]
    pub fn hdr_extension(&self) -> String {
        self.hdr.map_or("", HdrFormat::extension).to_owned()
    }

    /// The full-resolution view from the camera moved by `(x, y, z)` metres as an HDR file in
    /// the panorama's own format: the composite's radiance (the splat of the source's radiance,
    /// the learned fill through the inverse tone map); with `pitch` and `roll` (degrees, the
    /// straightening of the panorama) turned back into the file's orientation ([`turn_back`]).
    ///
    /// # Errors
    /// A panorama that is not HDR, a move that leaves the room, a network failure, angles out of
    /// range or only one of them.
    #[wasm_bindgen(js_name = viewHdr)]
    pub fn view_hdr(
        &self,
        x: f64,
        y: f64,
        z: f64,
        pitch: Option<f64>,
        roll: Option<f64>,
    ) -> Result<Vec<u8>, JsError> {
        let turn = turn_back_rotation(pitch, roll)?;
        let Some(format) = self.hdr else {
            return Err(js("this panorama is not HDR: download the view as PNG"));
        };
        let view = self
            .scene
            .view(&self.models, DVec3::new(x, y, z))
            .map_err(js)?;
        let mut radiance = view
            .composite
            .radiance
            .ok_or_else(|| js("the view has no radiance"))?;
        if let Some(turn) = turn {
            radiance = pnvs_pipeline::upright::rotated(&radiance, &turn).map_err(js)?;
        }
        radiance::encode(radiance.view(), format).map_err(js)
    }

    /// Whether the room is the networks' estimate (not a given or edited layout).
    #[wasm_bindgen(getter)]
    pub fn estimated(&self) -> bool {
        self.scene.fitted().is_some()
    }

    /// For an estimated room, how much the layout network's readings of the panorama agree on
    /// it (the mean 3D IoU of the room kept with the others', in `[0, 1]`); `undefined` for a
    /// given or edited layout.
    #[wasm_bindgen(getter)]
    pub fn agreement(&self) -> Option<f64> {
        self.scene.fitted().and_then(|f| f.agreement)
    }

    /// The layout's corner points on the output grid: `u, v` pairs, ceiling then floor per
    /// corner, in polygon order.
    pub fn points(&self) -> Vec<f64> {
        points_flat(self.scene.points())
    }

    /// The room's ceiling and floor boundary rows per column of the output grid, seen from the
    /// source camera: `ceiling_v, floor_v` pairs.
    pub fn boundary(&self) -> Result<Vec<f32>, JsError> {
        columns(self.scene.room(), self.scene.grid().map_err(js)?)
    }

    /// The floor plan, source camera frame: `x, y` metres per corner.
    #[wasm_bindgen(js_name = floorPlan)]
    pub fn floor_plan(&self) -> Vec<f64> {
        points_flat(self.scene.room().corners())
    }

    /// The floor's height relative to the camera, metres (negative).
    #[wasm_bindgen(getter, js_name = floorZ)]
    pub fn floor_z(&self) -> f64 {
        self.scene.room().floor_z()
    }

    /// The ceiling's height relative to the camera, metres.
    #[wasm_bindgen(getter, js_name = ceilingZ)]
    pub fn ceiling_z(&self) -> f64 {
        self.scene.room().ceiling_z()
    }

    /// Replaces the room by the one the corner points (as [`Panorama::points`]) describe and
    /// re-estimates the depth over it (G_D only).
    ///
    /// # Errors
    /// Why the points are not a room around the camera; the room is then unchanged.
    #[wasm_bindgen(js_name = setPoints)]
    pub fn set_points(&mut self, points: &[f64]) -> Result<(), JsError> {
        if points.len() % 2 != 0 {
            return Err(js("corner points come as u, v pairs"));
        }
        let points: Vec<DVec2> = points
            .chunks_exact(2)
            .map(|p| DVec2::new(p[0], p[1]))
            .collect();
        self.scene
            .set_points(&self.models, &points)
            .map_err(|e| match e {
                PipelineError::Geometry(e) => js(format!("not a room around the camera: {e}")),
                e => js(e),
            })
    }

    /// The current layout as HorizonNet JSON for the output grid.
    #[wasm_bindgen(js_name = layoutJson)]
    pub fn layout_json(&self) -> Result<String, JsError> {
        let grid = self.scene.grid().map_err(js)?;
        let room = self.scene.room();
        Ok(pnvs_formats::layout::format_json(
            self.scene.points(),
            grid,
            room.ceiling_z() / -room.floor_z(),
        ))
    }

    /// The walk viewer's mesh at `rows × 2·rows` vertices (`Scene::mesh`):
    /// over the depth the composite splats, cut where its ratio to the room's layout depth jumps
    /// within a triangle by more than `strong`, and by more than `edge` where that continues such
    /// a jump ([`pnvs_core::mesh::Cut`]).
    ///
    /// # Errors
    /// `rows` of 0 or over twice the output height; an `edge` that is not positive, a `strong`
    /// below it.
    pub fn mesh(&self, rows: usize, edge: f32, strong: f32) -> Result<Mesh, JsError> {
        let inner = self.scene.mesh(rows, Cut { edge, strong }).map_err(js)?;
        Ok(Mesh { inner })
    }

    /// The source's splat alone into the camera moved by `(x, y, z)` metres at the output size,
    /// its occlusions resolved by a softmax z-buffer of `temperature` metres (a depth test, as a
    /// mesh renderer does): RGBA bytes, alpha 0 in the holes.
    ///
    /// # Errors
    /// A temperature that is not positive.
    pub fn geometry(&self, x: f64, y: f64, z: f64, temperature: f32) -> Result<Vec<u8>, JsError> {
        let (image, holes) = self
            .scene
            .geometry(DVec3::new(x, y, z), ZBuffer::Softmax { temperature })
            .map_err(js)?;
        let mut bytes = rgba(&image);
        for (pixel, &hole) in bytes.chunks_exact_mut(4).zip(&holes) {
            if hole {
                pixel[3] = 0;
            }
        }
        Ok(bytes)
    }

    /// The omnidirectional stereo pair at the source's position for an interpupillary
    /// distance of `ipd` metres: RGBA bytes of a `width × 2·height` top-bottom panorama, left
    /// eye on top (the format VR players take).
    ///
    /// # Errors
    /// An `ipd` outside `(0, 1]` metres.
    pub fn stereo(&self, ipd: f64) -> Result<Vec<u8>, JsError> {
        Ok(rgba(&self.scene.stereo(ipd).map_err(js)?))
    }

    /// The geometric preview (512 × 256, push–pull filled) from the camera moved by
    /// `(x, y, z)` metres (X right, Y forward, Z up).
    ///
    /// # Errors
    /// A move that leaves the room.
    pub fn preview(&self, x: f64, y: f64, z: f64) -> Result<Frame, JsError> {
        let t = DVec3::new(x, y, z);
        let preview = self.scene.preview(t).map_err(js)?;
        let moved = self.scene.moved(t).map_err(js)?;
        Frame::new(&preview.image, None, &preview.holes, None, &moved, None)
    }

    /// The learned full-resolution view from the camera moved by `(x, y, z)` metres.
    ///
    /// # Errors
    /// A move that leaves the room, a network failure.
    pub fn view(&self, x: f64, y: f64, z: f64) -> Result<Frame, JsError> {
        let t = DVec3::new(x, y, z);
        let view = self.scene.view(&self.models, t).map_err(js)?;
        let moved = self.scene.moved(t).map_err(js)?;
        let unseen = match &self.known {
            Some(known) => {
                Some(pnvs_pipeline::placement::unseen(&self.scene, known, t).map_err(js)?)
            }
            None => None,
        };
        let c = &view.composite;
        Frame::new(
            &c.image,
            Some(&c.geometry),
            &c.holes,
            Some(&c.depth),
            &moved,
            unseen.as_deref(),
        )
    }
}

/// A room's ceiling and floor boundary rows per column of `grid`: `ceiling_v, floor_v` pairs.
fn columns(room: &Room, grid: Equirect) -> Result<Vec<f32>, JsError> {
    let mut layout = Vec::with_capacity(2 * grid.width() as usize);
    for i in 0..grid.width() {
        let column = room.column(grid, i).map_err(js)?;
        layout.extend([column.ceiling_v as f32, column.floor_v as f32]);
    }
    Ok(layout)
}

/// One rendered view with what the page's toggles show.
#[wasm_bindgen]
pub struct Frame {
    width: usize,
    height: usize,
    rgba: Vec<u8>,
    geometry: Vec<u8>,
    holes: Vec<u8>,
    depth: Vec<f32>,
    layout: Vec<f32>,
    corners: Vec<f64>,
    unseen: Vec<u8>,
}

impl Frame {
    fn new(
        image: &FeatureMap,
        geometry: Option<&FeatureMap>,
        holes: &[bool],
        depth: Option<&[f32]>,
        moved: &Room,
        unseen: Option<&[bool]>,
    ) -> Result<Self, JsError> {
        let grid = image.grid().map_err(js)?;
        let layout = columns(moved, grid)?;
        let mut corners = vec![DVec2::ZERO; 2 * moved.corners().len()];
        moved.layout_points(grid, &mut corners).map_err(js)?;
        // The view's two images side by side on the threaded build.
        let (rgba, geometry) =
            pnvs_pipeline::join(|| rgba(image), || geometry.map(rgba).unwrap_or_default());
        Ok(Self {
            width: image.width(),
            height: image.height(),
            rgba,
            geometry,
            holes: holes.iter().map(|&h| u8::from(h)).collect(),
            depth: depth.map(<[f32]>::to_vec).unwrap_or_default(),
            layout,
            corners: points_flat(&corners),
            unseen: unseen.map_or(Vec::new(), |u| u.iter().map(|&k| u8::from(k)).collect()),
        })
    }
}

#[wasm_bindgen]
impl Frame {
    /// Width in pixels.
    #[wasm_bindgen(getter)]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    #[wasm_bindgen(getter)]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The view, RGBA bytes.
    pub fn rgba(&self) -> Vec<u8> {
        self.rgba.clone()
    }

    /// The splat alone, holes black, RGBA bytes (empty for a preview, whose holes are filled).
    pub fn geometry(&self) -> Vec<u8> {
        self.geometry.clone()
    }

    /// `1` where the splat left a hole, per pixel.
    pub fn holes(&self) -> Vec<u8> {
        self.holes.clone()
    }

    /// The splat's z-buffer distance per pixel, metres, `0` in holes (empty for a preview).
    pub fn depth(&self) -> Vec<f32> {
        self.depth.clone()
    }

    /// The moved room's ceiling and floor boundary rows per column: `ceiling_v, floor_v` pairs.
    pub fn layout(&self) -> Vec<f32> {
        self.layout.clone()
    }

    /// The moved room's corner points: `u, v` pairs, ceiling then floor per corner.
    pub fn corners(&self) -> Vec<f64> {
        self.corners.clone()
    }

    /// `1` where the view shows nothing the camera saw, per pixel, for a panorama placed in the
    /// sphere ([`pnvs_pipeline::placement::unseen`]); empty otherwise.
    pub fn unseen(&self) -> Vec<u8> {
        self.unseen.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::quantize;

    #[test]
    fn quantizing_rounds_as_the_command_line_does() {
        let reference = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
        // Every 97th float in [0, 1], the halves between levels and their neighbours, and values
        // outside the range.
        let dense = (0..=1.0f32.to_bits()).step_by(97).map(f32::from_bits);
        let halves = (0..255).flat_map(|k| {
            let half = (k as f32 + 0.5) / 255.0;
            (-3..=3).map(move |ulps: i32| f32::from_bits(half.to_bits().wrapping_add_signed(ulps)))
        });
        let outside = [-1.0, -0.0, 1.5, f32::NAN, f32::INFINITY, f32::NEG_INFINITY];
        for x in dense.chain(halves).chain(outside) {
            assert_eq!(quantize(x), reference(x), "{x:e}");
        }
    }
}
