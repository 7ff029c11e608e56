//! Image files for the command line: panoramas (PNG, JPEG, WebP with 8 or 16 bits a channel;
//! Radiance HDR and OpenEXR of linear radiance), 16-bit depth PNGs, masks, with limits.
//!
//! An HDR panorama is read as its tone-mapped copy ([`pnvs_pipeline::scene::tone_mapped`]), what
//! every command works on, with its radiance beside it ([`Hdr`]) for the commands whose outputs
//! stay HDR.

use std::path::Path;

use anyhow::{Context, Result, bail, ensure};
use image::{ImageDecoder, ImageReader};
use pnvs_core::tonemap::ToneMap;
use pnvs_core::{Equirect, FeatureMap, FeatureMapRef, Limits};
use pnvs_formats::metadata::{self, Metadata};
use pnvs_formats::radiance::{self, HdrFormat};

/// The radiance of an HDR panorama beside the display copy the networks see.
#[derive(Clone, Debug)]
pub struct Hdr {
    /// Linear radiance, `3 × H × W`.
    pub linear: FeatureMap,
    /// The tone map that made the display copy.
    pub tone: ToneMap,
    /// The file's format.
    pub format: HdrFormat,
}

/// A panorama as read: its display values, what its file says about itself, where it covers
/// only part of the sphere which pixels are known, and for an HDR file its radiance.
#[derive(Clone, Debug)]
pub struct Panorama {
    /// `3 × H × W` in `[0, 1]`.
    pub image: FeatureMap,
    /// GPano XMP and EXIF orientation (already applied); empty for HDR files.
    pub metadata: Metadata,
    /// Which pixels the camera saw, for a panorama placed in the sphere.
    pub known: Option<Vec<bool>>,
    /// The radiance of an HDR file.
    pub hdr: Option<Hdr>,
}

/// Reads an HDR file's bytes as a panorama: its radiance and the tone-mapped display copy.
fn read_hdr(path: &Path, bytes: &[u8]) -> Result<Panorama> {
    let decoded = radiance::decode(bytes, &Limits::DEFAULT)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let (w, h) = (decoded.image.width(), decoded.image.height());
    grid_of(path, w as u32, h as u32)?;
    if decoded.clamped > 0 {
        println!(
            "{}: {} negative values (out of gamut) read as zero",
            path.display(),
            decoded.clamped
        );
    }
    let (image, tone) = pnvs_pipeline::scene::tone_mapped(&decoded.image)
        .with_context(|| format!("{}", path.display()))?;
    Ok(Panorama {
        image,
        metadata: Metadata::default(),
        known: None,
        hdr: Some(Hdr {
            linear: decoded.image,
            tone,
            format: decoded.format,
        }),
    })
}

/// Opens and decodes an image with [`Limits::DEFAULT`]: the file size and the pixel count from
/// the header are checked before anything is decoded, and the decoder may allocate at most
/// 16 bytes per allowed pixel.
fn open(path: &Path) -> Result<image::DynamicImage> {
    Ok(open_with_metadata(path)?.0)
}

/// [`open`], and the file's metadata ([`pnvs_formats::metadata`]), with its EXIF orientation
/// applied to the image (so a phone's portrait-stored panorama comes out as it is shown).
fn open_with_metadata(path: &Path) -> Result<(image::DynamicImage, Metadata)> {
    let bytes = read_bytes(path)?;
    decode_with_metadata(path, &bytes)
}

/// A file's bytes, its size checked against [`Limits::DEFAULT`] first.
fn read_bytes(path: &Path) -> Result<Vec<u8>> {
    let limits = Limits::DEFAULT;
    crate::files::check_size(path, |bytes| limits.check_image_file(bytes))?;
    std::fs::read(path).with_context(|| format!("cannot open {}", path.display()))
}

/// [`open_with_metadata`] of a file's bytes.
fn decode_with_metadata(path: &Path, bytes: &[u8]) -> Result<(image::DynamicImage, Metadata)> {
    let limits = Limits::DEFAULT;
    if radiance::sniff(bytes).is_some() {
        bail!(
            "{} is an HDR file: this command takes PNG, JPEG or WebP",
            path.display()
        );
    }
    let metadata = metadata::read(bytes).with_context(|| {
        format!(
            "cannot decode {} (corrupt or truncated, or its metadata is)",
            path.display()
        )
    })?;
    let mut decoder = ImageReader::new(std::io::Cursor::new(bytes))
        .with_guessed_format()
        .with_context(|| format!("cannot read {}", path.display()))?
        .into_decoder()
        .with_context(|| format!("cannot decode {} (corrupt or unsupported)", path.display()))?;
    let (w, h) = decoder.dimensions();
    limits
        .check_image(w, h)
        .with_context(|| format!("{} is {w}×{h}", path.display()))?;
    let mut decoder_limits = image::Limits::default();
    decoder_limits.max_alloc = Some(16 * limits.image_pixels);
    decoder
        .set_limits(decoder_limits)
        .with_context(|| format!("{}", path.display()))?;
    let mut image = image::DynamicImage::from_decoder(decoder)
        .with_context(|| format!("cannot decode {} (corrupt or truncated)", path.display()))?;
    if let Some(o) = metadata
        .orientation
        .and_then(|o| image::metadata::Orientation::from_exif(o as u8))
    {
        image.apply_orientation(o);
    }
    Ok((image, metadata))
}

fn grid_of(path: &Path, width: u32, height: u32) -> Result<Equirect> {
    Equirect::new(width, height).with_context(|| {
        if u64::from(width) > 2 * u64::from(height) {
            format!(
                "{} is {width}×{height}, wider than 2:1: it covers less than 180° from top to \
                 bottom, and placing it in the full sphere needs Google's photo-sphere XMP \
                 (GPano:FullPanoWidthPixels, FullPanoHeightPixels, CroppedAreaTopPixels, \
                 CroppedAreaImageHeightPixels), which it does not have",
                path.display()
            )
        } else {
            format!(
                "{} is {width}×{height}: an equirectangular panorama must be 2:1",
                path.display()
            )
        }
    })
}

/// Reads an RGB panorama (PNG, JPEG or WebP; a 16-bit PNG at its full precision; an HDR file
/// tone-mapped) as a `3 × H × W` map with values in `[0, 1]`.
///
/// # Errors
/// When the file cannot be read or decoded, exceeds the limits, or is not 2:1.
pub fn read_panorama(path: &Path) -> Result<FeatureMap> {
    Ok(read_panorama_with_metadata(path)?.0)
}

/// [`read_panorama`], and what the file says about itself: its GPano XMP (the camera's pose),
/// its EXIF orientation (already applied to the map).
///
/// # Errors
/// As [`read_panorama`], and for metadata that is malformed or contradicts the image (a
/// cropped area the image does not fit, angles out of range).
pub fn read_panorama_with_metadata(path: &Path) -> Result<(FeatureMap, Metadata)> {
    let Panorama {
        image,
        metadata,
        known,
        ..
    } = read_placed(path)?;
    if known.is_some() {
        let area = metadata
            .gpano
            .and_then(|g| g.full)
            .map_or("the sphere".to_owned(), |(w, h)| {
                format!("a {w}×{h} sphere")
            });
        bail!(
            "{} covers only part of {area} (its GPano XMP): this command takes whole panoramas; \
             pnvs synthesize, render-path and stereo place it in the sphere",
            path.display()
        );
    }
    Ok((image, metadata))
}

/// [`read_panorama_with_metadata`], and a panorama that covers only part of the sphere (its
/// GPano XMP says where) placed in the whole one ([`pnvs_pipeline::placement::place`]): the
/// map of the full sphere with the unknown pixels filled, and which pixels are known; and an
/// HDR file's radiance.
///
/// # Errors
/// As [`read_panorama_with_metadata`]; a full sphere over the limits.
pub fn read_placed(path: &Path) -> Result<Panorama> {
    let bytes = read_bytes(path)?;
    if radiance::sniff(&bytes).is_some() {
        return read_hdr(path, &bytes);
    }
    let (image, metadata) = decode_with_metadata(path, &bytes)?;
    let (w, h) = (image.width(), image.height());
    let area = match &metadata.gpano {
        Some(gpano) => gpano
            .cropped_area(w, h)
            .with_context(|| format!("{}", path.display()))?
            .filter(|a| !a.is_whole()),
        None => None,
    };
    if area.is_none() {
        grid_of(path, w, h)?;
    }
    let map = panorama_map(image)?;
    let Some(area) = area else {
        return Ok(Panorama {
            image: map,
            metadata,
            known: None,
            hdr: None,
        });
    };
    let placed = pnvs_pipeline::placement::place(&map, &area)
        .with_context(|| format!("{}: cannot place it in the sphere", path.display()))?;
    Ok(Panorama {
        image: placed.image,
        metadata,
        known: Some(placed.known),
        hdr: None,
    })
}

/// Writes a view or a panorama: for a `.hdr` or `.exr` path its radiance — `radiance`, or the
/// display values through `tone`'s inverse (a learned view, which has no radiance of its own) —
/// and otherwise the display values as an 8-bit image.
///
/// # Errors
/// An HDR path without radiance or a tone map (the input was not HDR), a file that cannot be
/// written.
pub fn save_view(
    display: &FeatureMap,
    radiance: Option<&FeatureMap>,
    tone: Option<ToneMap>,
    path: &Path,
) -> Result<()> {
    let Some(format) = HdrFormat::from_extension(&path.to_string_lossy()) else {
        return save(
            &image::DynamicImage::ImageRgb8(to_rgb8(display.view())?),
            path,
        );
    };
    let inverted;
    let linear = match (radiance, tone) {
        (Some(r), _) => r,
        (None, Some(tone)) => {
            let mut map = FeatureMap::zeros(3, display.height(), display.width())?;
            tone.to_linear(display.view(), map.view_mut())?;
            inverted = map;
            &inverted
        }
        (None, None) => return Err(not_hdr(path, format)),
    };
    save_radiance(linear, format, path)
}

fn not_hdr(path: &Path, format: HdrFormat) -> anyhow::Error {
    anyhow::anyhow!(
        "{}: an HDR output ({format}) needs an HDR panorama (.hdr or .exr) as input; write PNG, \
         JPEG or WebP",
        path.display()
    )
}

/// Writes linear radiance as an HDR file of `format`.
///
/// # Errors
/// A map that is not RGB, a file that cannot be written.
pub fn save_radiance(linear: &FeatureMap, format: HdrFormat, path: &Path) -> Result<()> {
    let bytes = radiance::encode(linear.view(), format)?;
    std::fs::write(path, bytes).with_context(|| format!("cannot write {}", path.display()))
}

/// The HDR format an output path asks for (`.hdr`, `.exr`), refused for a panorama that is not
/// HDR (so that a command can refuse before it writes anything).
///
/// # Errors
/// An HDR path for an input that is not HDR.
pub fn hdr_output(path: &Path, input_is_hdr: bool) -> Result<Option<HdrFormat>> {
    let format = HdrFormat::from_extension(&path.to_string_lossy());
    match format {
        Some(format) if !input_is_hdr => Err(not_hdr(path, format)),
        _ => Ok(format),
    }
}

/// An RGB map in `[0, 1]` of a decoded image: eight bits a channel as the page reads them, more
/// (a 16-bit PNG) kept in full.
fn panorama_map(image: image::DynamicImage) -> Result<FeatureMap> {
    let (w, h) = (image.width(), image.height());
    let eight_bit = image.color().bytes_per_pixel() / image.color().channel_count() == 1;
    if eight_bit {
        let rgb = image.into_rgb8();
        return Ok(pnvs_pipeline::scene::panorama_from_bytes(
            rgb.as_raw(),
            3,
            w as usize,
            h as usize,
        )?);
    }
    rgb_map(image)
}

/// The RGB planes of a decoded image at its own precision, in `[0, 1]`.
fn rgb_map(image: image::DynamicImage) -> Result<FeatureMap> {
    let (w, h) = (image.width() as usize, image.height() as usize);
    let mut map = FeatureMap::zeros(3, h, w)?;
    let data = map.as_mut_slice();
    for (k, px) in image.into_rgb32f().pixels().enumerate() {
        for c in 0..3 {
            data[c * w * h + k] = px[c];
        }
    }
    Ok(map)
}

/// Reads an image (8- or 16-bit) as a `channels × H × W` map in `[0, 1]`: 3 channels as RGB, 1 as
/// luminance.
///
/// # Errors
/// When the file cannot be read or decoded, exceeds the limits, or is not 2:1.
pub fn read_map(path: &Path, channels: usize) -> Result<FeatureMap> {
    let image = open(path)?;
    let (w, h) = (image.width(), image.height());
    grid_of(path, w, h)?;
    if channels == 3 {
        return rgb_map(image);
    }
    ensure!(channels == 1, "maps have 1 or 3 channels");
    let mut map = FeatureMap::zeros(1, h as usize, w as usize)?;
    let data = map.as_mut_slice();
    for (k, px) in image.to_luma32f().pixels().enumerate() {
        data[k] = px[0];
    }
    Ok(map)
}

/// Reads a 16-bit depth PNG in millimetres (0 = no reading) as metres; it must be `width × height`.
///
/// # Errors
/// When the file cannot be read, is not single-channel 16-bit, or has another size.
pub fn read_depth_mm(path: &Path, width: usize, height: usize) -> Result<Vec<f32>> {
    let image = open(path)?;
    let image::DynamicImage::ImageLuma16(depth) = image else {
        bail!(
            "{} is not a single-channel 16-bit PNG (depth in millimetres)",
            path.display()
        );
    };
    ensure!(
        depth.width() as usize == width && depth.height() as usize == height,
        "{} is {}×{}, the panorama is {width}×{height}",
        path.display(),
        depth.width(),
        depth.height()
    );
    let mut metres = vec![0.0; width * height];
    pnvs_formats::depth::decode_mm(depth.as_raw(), &mut metres)?;
    Ok(metres)
}

/// Writes a distance map in metres as a 16-bit millimetre PNG ([`pnvs_formats::depth`]).
///
/// # Errors
/// When `depth` is not `grid`-sized or the file cannot be written.
pub fn save_depth_mm(depth: &[f32], grid: Equirect, path: &Path) -> Result<()> {
    let mut mm = vec![0u16; depth.len()];
    pnvs_formats::depth::encode_mm(depth, &mut mm)?;
    let image =
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_raw(grid.width(), grid.height(), mm)
            .with_context(|| format!("{}: the depth map is not {grid:?}", path.display()))?;
    save(&image.into(), path)
}

/// Converts a 3-channel map in `[0, 1]` to an 8-bit RGB image (values clamped, rounded).
///
/// # Errors
/// When the map does not have 3 channels.
pub fn to_rgb8(map: FeatureMapRef<'_>) -> Result<image::RgbImage> {
    ensure!(
        map.channels() == 3,
        "an RGB image needs 3 channels, the map has {}",
        map.channels()
    );
    let (w, h, plane) = (map.width(), map.height(), map.plane_len());
    let data = map.as_slice();
    let quantize = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Ok(image::RgbImage::from_fn(w as u32, h as u32, |i, j| {
        let k = j as usize * w + i as usize;
        image::Rgb([
            quantize(data[k]),
            quantize(data[plane + k]),
            quantize(data[2 * plane + k]),
        ])
    }))
}

/// The image after a JPEG round trip at `quality` (1–100): the blocking and ringing a camera's
/// or a website's compression leaves.
///
/// # Errors
/// When the encoder or decoder fails.
pub fn jpeg_round_trip(image: &image::RgbImage, quality: u8) -> Result<image::RgbImage> {
    let mut bytes = Vec::new();
    image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, quality.clamp(1, 100))
        .encode_image(image)
        .context("cannot encode JPEG")?;
    Ok(
        image::load_from_memory_with_format(&bytes, image::ImageFormat::Jpeg)
            .context("cannot decode JPEG")?
            .to_rgb8(),
    )
}

/// Writes an image, naming the path on failure.
///
/// # Errors
/// When the file cannot be written.
pub fn save(image: &image::DynamicImage, path: &Path) -> Result<()> {
    image
        .save(path)
        .with_context(|| format!("cannot write {}", path.display()))
}
