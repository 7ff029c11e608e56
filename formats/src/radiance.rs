//! HDR panoramas: Radiance RGBE (`.hdr`) and OpenEXR (`.exr`) files of linear radiance, read and
//! written through the `image` crate's codecs, with pnvs's limits checked first.
//!
//! A file is read into a linear `3 × H × W` map: one channel (luminance) is spread to three, an
//! alpha channel is dropped, and negative values (out-of-gamut colours an EXR may hold) become
//! zero and are counted. A NaN or infinite value is refused with its pixel: nothing downstream
//! can give it a meaning. [`encode`] writes a map back, so a moved HDR panorama stays HDR.
//!
//! ```
//! use pnvs_core::{FeatureMap, Limits};
//! use pnvs_formats::radiance::{self, HdrFormat};
//! let mut sky = FeatureMap::zeros(3, 4, 8).unwrap();
//! sky.as_mut_slice()[0] = 120.0; // the sun, far above what a display shows
//! for format in [HdrFormat::Radiance, HdrFormat::OpenExr] {
//!     let bytes = radiance::encode(sky.view(), format).unwrap();
//!     assert_eq!(radiance::sniff(&bytes), Some(format));
//!     let back = radiance::decode(&bytes, &Limits::DEFAULT).unwrap();
//!     assert!((back.image.as_slice()[0] - 120.0).abs() < 1.0); // RGBE keeps 8 bits of mantissa
//! }
//! ```

use std::fmt;
use std::io::Cursor;

use image::{ImageDecoder, ImageEncoder};
use pnvs_core::{FeatureMap, FeatureMapRef, Limits};

use crate::FormatError;

/// An HDR file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HdrFormat {
    /// Radiance RGBE, `.hdr` (8-bit mantissas sharing an exponent).
    Radiance,
    /// OpenEXR, `.exr` (read: any channels and compression the codec knows; written: 32-bit float
    /// RGB).
    OpenExr,
}

impl HdrFormat {
    /// The format a file name's extension names (`.hdr`, `.exr`, any case).
    ///
    /// # Examples
    /// ```
    /// use pnvs_formats::radiance::HdrFormat;
    /// assert_eq!(HdrFormat::from_extension("hall.EXR"), Some(HdrFormat::OpenExr));
    /// assert_eq!(HdrFormat::from_extension("hall.png"), None);
    /// ```
    #[must_use]
    pub fn from_extension(name: &str) -> Option<Self> {
        let (_, ext) = name.rsplit_once('.')?;
        match ext.to_ascii_lowercase().as_str() {
            "hdr" => Some(Self::Radiance),
            "exr" => Some(Self::OpenExr),
            _ => None,
        }
    }

    /// The usual file extension, without the dot.
    #[must_use]
    pub const fn extension(self) -> &'static str {
        match self {
            Self::Radiance => "hdr",
            Self::OpenExr => "exr",
        }
    }

    /// The MIME type a download of this format carries.
    #[must_use]
    pub const fn mime(self) -> &'static str {
        match self {
            Self::Radiance => "image/vnd.radiance",
            Self::OpenExr => "image/x-exr",
        }
    }

    fn codec(self) -> image::ImageFormat {
        match self {
            Self::Radiance => image::ImageFormat::Hdr,
            Self::OpenExr => image::ImageFormat::OpenExr,
        }
    }
}

impl fmt::Display for HdrFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Self::Radiance => "Radiance HDR",
            Self::OpenExr => "OpenEXR",
        })
    }
}

/// Why an HDR file cannot be read or written.
#[derive(Clone, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum RadianceFault {
    /// The codec refused the file (corrupt, truncated, or a variant it does not know).
    Decode {
        /// The format.
        format: HdrFormat,
        /// The codec's words.
        message: String,
    },
    /// A pixel holds NaN or infinity.
    NotFinite {
        /// Its column.
        x: usize,
        /// Its row.
        y: usize,
    },
    /// A map to write is not RGB.
    Channels(usize),
    /// The codec failed to write.
    Encode {
        /// The format.
        format: HdrFormat,
        /// The codec's words.
        message: String,
    },
}

impl fmt::Display for RadianceFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Decode { format, message } => {
                write!(f, "cannot decode this {format} file: {message}")
            }
            Self::NotFinite { x, y } => {
                write!(
                    f,
                    "pixel ({x}, {y}) is not a finite radiance (NaN or infinite)"
                )
            }
            Self::Channels(c) => write!(f, "an HDR panorama has 3 channels, not {c}"),
            Self::Encode { format, message } => write!(f, "cannot write {format}: {message}"),
        }
    }
}

impl std::error::Error for RadianceFault {}

impl From<RadianceFault> for FormatError {
    fn from(fault: RadianceFault) -> Self {
        Self::Radiance(fault)
    }
}

/// A decoded HDR panorama.
#[derive(Clone, Debug)]
pub struct Radiance {
    /// Linear radiance, `3 × H × W`, every value finite and non-negative.
    pub image: FeatureMap,
    /// The file's format.
    pub format: HdrFormat,
    /// How many negative values were set to zero.
    pub clamped: usize,
}

/// The HDR format of a file by its first bytes, or `None` for anything else.
///
/// # Examples
/// ```
/// use pnvs_formats::radiance::{sniff, HdrFormat};
/// assert_eq!(sniff(b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n"), Some(HdrFormat::Radiance));
/// assert_eq!(sniff(b"\x89PNG\r\n"), None);
/// ```
#[must_use]
pub fn sniff(bytes: &[u8]) -> Option<HdrFormat> {
    if bytes.starts_with(b"#?RADIANCE") || bytes.starts_with(b"#?RGBE") {
        Some(HdrFormat::Radiance)
    } else if bytes.starts_with(&[0x76, 0x2f, 0x31, 0x01]) {
        Some(HdrFormat::OpenExr)
    } else {
        None
    }
}

fn decode_fault(format: HdrFormat) -> impl Fn(image::ImageError) -> FormatError {
    move |e| {
        FormatError::Radiance(RadianceFault::Decode {
            format,
            message: e.to_string(),
        })
    }
}

/// Reads a Radiance or OpenEXR file (by its first bytes, [`sniff`]). The file's size and the
/// pixel count in its header are checked against `limits` before anything is decoded, and the
/// codec may allocate at most 32 bytes per allowed pixel.
///
/// # Errors
/// [`FormatError::Limit`] over the limits; [`FormatError::Radiance`] for a file that is neither
/// format, cannot be decoded ([`RadianceFault::Decode`]) or holds a NaN or infinity
/// ([`RadianceFault::NotFinite`]).
pub fn decode(bytes: &[u8], limits: &Limits) -> Result<Radiance, FormatError> {
    limits.check_image_file(bytes.len() as u64)?;
    let format = sniff(bytes).ok_or_else(|| {
        FormatError::Radiance(RadianceFault::Decode {
            format: HdrFormat::Radiance,
            message: "neither a Radiance (#?RADIANCE) nor an OpenEXR file".to_owned(),
        })
    })?;
    let fault = decode_fault(format);
    let mut decoder = image::ImageReader::with_format(Cursor::new(bytes), format.codec())
        .into_decoder()
        .map_err(&fault)?;
    let (w, h) = decoder.dimensions();
    limits.check_image(w, h)?;
    let mut codec_limits = image::Limits::default();
    codec_limits.max_alloc = Some(32 * limits.image_pixels);
    decoder.set_limits(codec_limits).map_err(&fault)?;
    let decoded = image::DynamicImage::from_decoder(decoder).map_err(&fault)?;
    let (w, h) = (decoded.width() as usize, decoded.height() as usize);
    let rgb = decoded.into_rgb32f();
    let mut image = FeatureMap::zeros(3, h, w).map_err(|e| RadianceFault::Decode {
        format,
        message: e.to_string(),
    })?;
    let plane = w * h;
    let data = image.as_mut_slice();
    let mut clamped = 0;
    for (k, px) in rgb.pixels().enumerate() {
        for c in 0..3 {
            let x = px[c];
            if !x.is_finite() {
                return Err(RadianceFault::NotFinite { x: k % w, y: k / w }.into());
            }
            if x < 0.0 {
                clamped += 1;
            }
            data[c * plane + k] = x.max(0.0);
        }
    }
    Ok(Radiance {
        image,
        format,
        clamped,
    })
}

/// Writes a linear RGB map (`3 × H × W`) as a file of `format`.
///
/// # Errors
/// [`RadianceFault::Channels`] for a map that is not RGB, [`RadianceFault::Encode`] when the
/// codec fails (a size it cannot write).
pub fn encode(map: FeatureMapRef<'_>, format: HdrFormat) -> Result<Vec<u8>, FormatError> {
    if map.channels() != 3 {
        return Err(RadianceFault::Channels(map.channels()).into());
    }
    let (w, h, plane) = (map.width(), map.height(), map.plane_len());
    let data = map.as_slice();
    let pixel = |k: usize| [data[k], data[plane + k], data[2 * plane + k]].map(|x| x.max(0.0));
    let fault = |e: image::ImageError| {
        FormatError::Radiance(RadianceFault::Encode {
            format,
            message: e.to_string(),
        })
    };
    let mut out = Cursor::new(Vec::new());
    match format {
        HdrFormat::Radiance => {
            let rgb: Vec<image::Rgb<f32>> = (0..plane).map(|k| image::Rgb(pixel(k))).collect();
            image::codecs::hdr::HdrEncoder::new(&mut out)
                .encode(&rgb, w, h)
                .map_err(fault)?;
        }
        HdrFormat::OpenExr => {
            let bytes: Vec<u8> = (0..plane)
                .flat_map(pixel)
                .flat_map(f32::to_le_bytes)
                .collect();
            let (w32, h32) = (
                u32::try_from(w).unwrap_or(u32::MAX),
                u32::try_from(h).unwrap_or(u32::MAX),
            );
            image::codecs::openexr::OpenExrEncoder::new(&mut out)
                .write_image(&bytes, w32, h32, image::ExtendedColorType::Rgb32F)
                .map_err(fault)?;
        }
    }
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ramp() -> FeatureMap {
        let mut map = FeatureMap::zeros(3, 8, 16).unwrap();
        for (k, x) in map.as_mut_slice().iter_mut().enumerate() {
            *x = 1e-3 * 1.05f32.powi(k as i32);
        }
        map
    }

    #[test]
    fn both_formats_round_trip() {
        let map = ramp();
        for (format, tolerance) in [
            (HdrFormat::Radiance, 1.0 / 128.0),
            (HdrFormat::OpenExr, 0.0),
        ] {
            let back = decode(&encode(map.view(), format).unwrap(), &Limits::DEFAULT).unwrap();
            assert_eq!((back.format, back.clamped), (format, 0));
            assert_eq!((back.image.height(), back.image.width()), (8, 16));
            let (a, b) = (map.as_slice(), back.image.as_slice());
            for k in 0..a.len() {
                // RGBE's channels share one exponent: the error is relative to the pixel's
                // brightest channel.
                let brightest = (0..3).map(|c| a[c * 128 + k % 128]).fold(0.0, f32::max);
                assert!(
                    (a[k] - b[k]).abs() <= tolerance * brightest,
                    "{format}: {} read back as {}",
                    a[k],
                    b[k]
                );
            }
        }
    }

    #[test]
    fn hostile_files_get_errors() {
        let limits = Limits::DEFAULT;
        let mut bytes = encode(ramp().view(), HdrFormat::Radiance).unwrap();
        // A header that claims a size over the limits is refused before decoding.
        let text = String::from_utf8_lossy(&bytes).into_owned();
        let at = text.find("-Y 8 +X 16").unwrap();
        let mut lying = bytes[..at].to_vec();
        lying.extend_from_slice(b"-Y 90000 +X 90000\n");
        assert!(matches!(
            decode(&lying, &limits),
            Err(FormatError::Limit(_))
        ));
        bytes.truncate(bytes.len() / 2);
        assert!(matches!(
            decode(&bytes, &limits),
            Err(FormatError::Radiance(RadianceFault::Decode { .. }))
        ));
        assert!(matches!(
            decode(b"\x89PNG\r\n\x1a\n", &limits),
            Err(FormatError::Radiance(RadianceFault::Decode { .. }))
        ));
        let exr = encode(ramp().view(), HdrFormat::OpenExr).unwrap();
        assert!(decode(&exr[..exr.len() - 40], &limits).is_err());
    }

    #[test]
    fn nan_and_negative_values() {
        let mut map = ramp();
        map.as_mut_slice()[3] = -2.0;
        let back = decode(
            &encode(map.view(), HdrFormat::OpenExr).unwrap(),
            &Limits::DEFAULT,
        );
        // Negative values are written as zero already.
        assert_eq!(back.unwrap().clamped, 0);
        let mut bytes = Vec::new();
        let values: Vec<f32> = (0..8 * 16 * 3)
            .map(|k| if k == 3 * 17 + 1 { f32::NAN } else { -0.5 })
            .collect();
        let raw: Vec<u8> = values.iter().flat_map(|x| x.to_le_bytes()).collect();
        image::codecs::openexr::OpenExrEncoder::new(Cursor::new(&mut bytes))
            .write_image(&raw, 16, 8, image::ExtendedColorType::Rgb32F)
            .unwrap();
        assert!(matches!(
            decode(&bytes, &Limits::DEFAULT),
            Err(FormatError::Radiance(RadianceFault::NotFinite {
                x: 1,
                y: 1
            }))
        ));
        let negative: Vec<u8> = (0..8 * 16 * 3)
            .flat_map(|_| (-0.5f32).to_le_bytes())
            .collect();
        bytes.clear();
        image::codecs::openexr::OpenExrEncoder::new(Cursor::new(&mut bytes))
            .write_image(&negative, 16, 8, image::ExtendedColorType::Rgb32F)
            .unwrap();
        assert_eq!(
            decode(&bytes, &Limits::DEFAULT).unwrap().clamped,
            8 * 16 * 3
        );
        let gray = FeatureMap::zeros(1, 4, 8).unwrap();
        assert_eq!(
            encode(gray.view(), HdrFormat::Radiance)
                .unwrap_err()
                .to_string(),
            "an HDR panorama has 3 channels, not 1"
        );
    }
}
