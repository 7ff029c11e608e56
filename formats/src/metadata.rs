//! Panorama metadata inside image files: Google's photo-sphere XMP (GPano: where a cropped
//! panorama sits in the full sphere, and the camera's pose) and the EXIF orientation, read from
//! JPEG, PNG and WebP files.
//!
//! Phone panoramas and some stitchers cover 360° × 100–140° only; their GPano fields say which
//! rows of the full sphere the file holds. Cameras that know their attitude write its pitch and
//! roll there too. The readers walk the container's segments or chunks with every length checked
//! against what is left of the file, take an XMP packet of at most [`MAX_XMP_BYTES`], and check
//! every field they return: a value that is not a number, an angle out of its range, a cropped
//! area outside the full panorama or a size that disagrees with the image is an error naming
//! the field, never a guess.

use core::fmt;

use pnvs_core::LimitExceeded;

use crate::{FormatError, LineFault};

/// The largest XMP packet read (1 MiB; a JPEG's main packet is at most 64 KiB, and GPano fields
/// take a few hundred bytes).
pub const MAX_XMP_BYTES: usize = 1 << 20;

/// The GPano namespace.
const GPANO_NS: &str = "http://ns.google.com/photos/1.0/panorama/";

/// What is wrong with an image file's metadata.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum MetadataFault {
    /// A segment or chunk runs past the end of the file.
    Truncated {
        /// The container: `"JPEG"`, `"PNG"` or `"WebP"`, or `"EXIF"` for its TIFF block.
        container: &'static str,
    },
    /// A GPano field is not a number, or out of its range.
    Field {
        /// The field's name, as in the XMP (`PosePitchDegrees`).
        field: &'static str,
        /// What is wrong.
        fault: LineFault,
    },
    /// The XMP is not UTF-8.
    NotText,
    /// The full panorama is not 2:1 (`FullPanoWidthPixels` = 2 × `FullPanoHeightPixels`).
    NotEquirectangular {
        /// Its width.
        width: u32,
        /// Its height.
        height: u32,
    },
    /// The cropped area does not lie inside the full panorama.
    CroppedOutside,
    /// A size field disagrees with the image it describes.
    SizeMismatch {
        /// The field.
        field: &'static str,
        /// What it says.
        says: u32,
        /// What the image has.
        image: u32,
    },
    /// The EXIF block is not a TIFF structure, or its orientation is not 1–8.
    Exif,
}

impl std::error::Error for MetadataFault {}

impl fmt::Display for MetadataFault {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Truncated { container } => {
                write!(f, "{container}: a block runs past the end of the file")
            }
            Self::Field { field, fault } => write!(f, "GPano:{field}: {fault}"),
            Self::NotText => write!(f, "the XMP packet is not UTF-8"),
            Self::NotEquirectangular { width, height } => write!(
                f,
                "GPano: the full panorama is {width}×{height}, not 2:1 (FullPanoWidthPixels must \
                 be twice FullPanoHeightPixels)"
            ),
            Self::CroppedOutside => write!(
                f,
                "GPano: the cropped area (CroppedAreaLeftPixels, CroppedAreaTopPixels and its \
                 size) does not lie inside the full panorama"
            ),
            Self::SizeMismatch { field, says, image } => {
                write!(f, "GPano:{field} says {says}, the image has {image}")
            }
            Self::Exif => write!(f, "EXIF: not a valid TIFF block, or an orientation not 1–8"),
        }
    }
}

/// Where a panorama's pixels sit in the full sphere, in pixels of the full panorama.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CroppedArea {
    /// Width of the full panorama (`FullPanoWidthPixels`).
    pub full_width: u32,
    /// Its height (`FullPanoHeightPixels`).
    pub full_height: u32,
    /// Column of the image's left edge (`CroppedAreaLeftPixels`).
    pub left: u32,
    /// Row of its top edge (`CroppedAreaTopPixels`).
    pub top: u32,
    /// Its width (`CroppedAreaImageWidthPixels`).
    pub width: u32,
    /// Its height (`CroppedAreaImageHeightPixels`).
    pub height: u32,
}

impl CroppedArea {
    /// Whether the image is the whole sphere.
    #[must_use]
    pub fn is_whole(&self) -> bool {
        (self.width, self.height) == (self.full_width, self.full_height)
    }
}

/// The GPano fields pnvs uses, each as the XMP gives it (checked for form and range, not yet
/// against the image: [`GPano::cropped_area`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GPano {
    /// `FullPanoWidthPixels`, `FullPanoHeightPixels`.
    pub full: Option<(u32, u32)>,
    /// `CroppedAreaLeftPixels`, `CroppedAreaTopPixels`.
    pub origin: Option<(u32, u32)>,
    /// `CroppedAreaImageWidthPixels`, `CroppedAreaImageHeightPixels`.
    pub size: Option<(u32, u32)>,
    /// `PosePitchDegrees`: the image centre's angle above the horizon, `[−90, 90]`.
    pub pitch: Option<f64>,
    /// `PoseRollDegrees`, `[−180, 180]`: positive turns the horizon counter-clockwise.
    pub roll: Option<f64>,
    /// `PoseHeadingDegrees`, `[0, 360]`: the image centre's compass heading.
    pub heading: Option<f64>,
}

impl GPano {
    /// Where an image of `width × height` pixels sits in the full sphere, when the fields say
    /// (`None` when the full panorama's size is not given).
    ///
    /// # Errors
    /// [`MetadataFault::NotEquirectangular`] for a full panorama that is not 2:1,
    /// [`MetadataFault::SizeMismatch`] when the cropped size disagrees with the image (a tag
    /// that lies about the size), [`MetadataFault::CroppedOutside`] when the area does not fit.
    ///
    /// # Examples
    /// ```
    /// use pnvs_formats::metadata::{CroppedArea, GPano};
    /// // A phone panorama: 360° around, the middle 120° of 180° high.
    /// let g = GPano { full: Some((4000, 2000)), origin: Some((0, 333)), size: Some((4000, 1334)),
    ///                 ..GPano::default() };
    /// let area = g.cropped_area(4000, 1334).unwrap().unwrap();
    /// assert_eq!((area.top, area.height, area.full_height), (333, 1334, 2000));
    /// assert!(g.cropped_area(4000, 1500).is_err());
    /// ```
    pub fn cropped_area(
        &self,
        width: u32,
        height: u32,
    ) -> Result<Option<CroppedArea>, FormatError> {
        let Some((full_width, full_height)) = self.full else {
            return Ok(None);
        };
        if u64::from(full_width) != 2 * u64::from(full_height) {
            return Err(FormatError::Metadata(MetadataFault::NotEquirectangular {
                width: full_width,
                height: full_height,
            }));
        }
        let (w, h) = self.size.unwrap_or((width, height));
        let mismatch = |field, says, image| {
            FormatError::Metadata(MetadataFault::SizeMismatch { field, says, image })
        };
        if w != width {
            return Err(mismatch("CroppedAreaImageWidthPixels", w, width));
        }
        if h != height {
            return Err(mismatch("CroppedAreaImageHeightPixels", h, height));
        }
        // A full panorama without an origin is centred, as Google's viewers place it.
        let (left, top) = self.origin.unwrap_or((
            full_width.saturating_sub(w) / 2,
            full_height.saturating_sub(h) / 2,
        ));
        let fits = u64::from(left) + u64::from(w) <= u64::from(full_width)
            && u64::from(top) + u64::from(h) <= u64::from(full_height);
        if !fits || w == 0 || h == 0 {
            return Err(FormatError::Metadata(MetadataFault::CroppedOutside));
        }
        Ok(Some(CroppedArea {
            full_width,
            full_height,
            left,
            top,
            width: w,
            height: h,
        }))
    }
}

/// What an image file says about itself.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Metadata {
    /// The GPano fields, where its XMP has any.
    pub gpano: Option<GPano>,
    /// The EXIF orientation (1–8: 1 as stored, 6 turned 90° clockwise to show it, …), where the
    /// file has one.
    pub orientation: Option<u16>,
}

/// Reads the GPano XMP and the EXIF orientation of a JPEG, PNG or WebP file (other files have
/// none: an empty [`Metadata`]).
///
/// # Errors
/// [`FormatError::Metadata`] for a truncated container, a malformed EXIF block or a bad GPano
/// field; [`FormatError::Limit`] for an XMP packet over [`MAX_XMP_BYTES`].
///
/// # Examples
/// ```
/// use pnvs_formats::metadata;
/// let xmp = br#"<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF><rdf:Description
///   xmlns:GPano="http://ns.google.com/photos/1.0/panorama/" GPano:PosePitchDegrees="7.9"
///   GPano:PoseRollDegrees="-2.1"/></rdf:RDF></x:xmpmeta>"#;
/// // A JPEG: SOI, one APP1 segment with the XMP, EOI.
/// let head = b"http://ns.adobe.com/xap/1.0/\0";
/// let len = (2 + head.len() + xmp.len()) as u16;
/// let mut file = vec![0xFF, 0xD8, 0xFF, 0xE1];
/// file.extend(len.to_be_bytes());
/// file.extend(head);
/// file.extend(xmp);
/// file.extend([0xFF, 0xD9]);
/// let found = metadata::read(&file).unwrap().gpano.unwrap();
/// assert_eq!((found.pitch, found.roll), (Some(7.9), Some(-2.1)));
/// file.truncate(20);
/// assert!(metadata::read(&file).is_err());
/// ```
pub fn read(file: &[u8]) -> Result<Metadata, FormatError> {
    let blocks = if file.starts_with(&[0xFF, 0xD8]) {
        jpeg_blocks(file)?
    } else if file.starts_with(b"\x89PNG\r\n\x1a\n") {
        png_blocks(file)?
    } else if file.len() >= 12 && &file[..4] == b"RIFF" && &file[8..12] == b"WEBP" {
        webp_blocks(file)?
    } else {
        Blocks::default()
    };
    let gpano = blocks.xmp.map(parse_gpano).transpose()?.flatten();
    let orientation = blocks.exif.map(exif_orientation).transpose()?.flatten();
    Ok(Metadata { gpano, orientation })
}

/// The XMP packet and the EXIF (TIFF) block of a file.
#[derive(Default)]
struct Blocks<'a> {
    xmp: Option<&'a [u8]>,
    exif: Option<&'a [u8]>,
}

fn truncated(container: &'static str) -> FormatError {
    FormatError::Metadata(MetadataFault::Truncated { container })
}

fn xmp_limit(bytes: usize) -> Result<(), FormatError> {
    if bytes > MAX_XMP_BYTES {
        return Err(FormatError::Limit(LimitExceeded::FileBytes {
            bytes: bytes as u64,
            max: MAX_XMP_BYTES as u64,
        }));
    }
    Ok(())
}

/// JPEG: the marker segments up to the image data; XMP and EXIF are APP1 segments named by
/// their first bytes.
fn jpeg_blocks(file: &[u8]) -> Result<Blocks<'_>, FormatError> {
    const XMP: &[u8] = b"http://ns.adobe.com/xap/1.0/\0";
    let mut blocks = Blocks::default();
    let mut at = 2;
    loop {
        let Some(&[0xFF, marker]) = file.get(at..at + 2) else {
            return Err(truncated("JPEG"));
        };
        at += 2;
        match marker {
            // Fill bytes before a marker.
            0xFF => at -= 1,
            // Markers without a length; the scan (SOS) and the end (EOI) end the headers.
            0x01 | 0xD0..=0xD7 => {}
            0xD9 | 0xDA => return Ok(blocks),
            _ => {
                let Some(&[hi, lo]) = file.get(at..at + 2) else {
                    return Err(truncated("JPEG"));
                };
                let len = usize::from(u16::from_be_bytes([hi, lo]));
                if len < 2 {
                    return Err(truncated("JPEG"));
                }
                let body = file
                    .get(at + 2..at + len)
                    .ok_or_else(|| truncated("JPEG"))?;
                if marker == 0xE1 {
                    if let Some(xmp) = body.strip_prefix(XMP) {
                        blocks.xmp.get_or_insert(xmp);
                    } else if let Some(tiff) = body.strip_prefix(b"Exif\0\0") {
                        blocks.exif.get_or_insert(tiff);
                    }
                }
                at += len;
            }
        }
    }
}

/// PNG: chunks up to IEND; XMP is the `iTXt` chunk with keyword `XML:com.adobe.xmp`, EXIF the
/// `eXIf` chunk.
fn png_blocks(file: &[u8]) -> Result<Blocks<'_>, FormatError> {
    let mut blocks = Blocks::default();
    let mut at = 8;
    while at < file.len() {
        let head = file.get(at..at + 8).ok_or_else(|| truncated("PNG"))?;
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as usize;
        let kind = &head[4..8];
        let body = at
            .checked_add(8 + len)
            .and_then(|end| file.get(at + 8..end))
            .ok_or_else(|| truncated("PNG"))?;
        match kind {
            b"IEND" => break,
            b"iTXt" => {
                // The keyword, the compression flag and method, then a language tag and a
                // translated keyword, each ended by a zero byte. A compressed packet is not
                // read.
                if let Some([0, _, rest @ ..]) = body.strip_prefix(b"XML:com.adobe.xmp\0") {
                    let mut parts = rest.splitn(3, |&b| b == 0);
                    let (_, _, text) = (parts.next(), parts.next(), parts.next());
                    if let Some(text) = text {
                        xmp_limit(text.len())?;
                        blocks.xmp.get_or_insert(text);
                    }
                }
            }
            b"eXIf" => {
                blocks.exif.get_or_insert(body);
            }
            _ => {}
        }
        // The chunk, then its CRC.
        at += 12 + len;
    }
    Ok(blocks)
}

/// WebP: RIFF chunks; `XMP ` and `EXIF`.
fn webp_blocks(file: &[u8]) -> Result<Blocks<'_>, FormatError> {
    let mut blocks = Blocks::default();
    let mut at = 12;
    while at < file.len() {
        let head = file.get(at..at + 8).ok_or_else(|| truncated("WebP"))?;
        let len = u32::from_le_bytes([head[4], head[5], head[6], head[7]]) as usize;
        let body = at
            .checked_add(8 + len)
            .and_then(|end| file.get(at + 8..end))
            .ok_or_else(|| truncated("WebP"))?;
        match &head[..4] {
            b"XMP " => {
                xmp_limit(body.len())?;
                blocks.xmp.get_or_insert(body);
            }
            b"EXIF" => {
                // Some writers keep JPEG's "Exif\0\0" in front of the TIFF block.
                blocks
                    .exif
                    .get_or_insert(body.strip_prefix(b"Exif\0\0").unwrap_or(body));
            }
            _ => {}
        }
        // Chunks are padded to an even length.
        at += 8 + len + (len & 1);
    }
    Ok(blocks)
}

/// The GPano fields of an XMP packet (`None` when it does not use the GPano namespace).
///
/// # Errors
/// [`FormatError::Limit`] for a packet over [`MAX_XMP_BYTES`]; [`FormatError::Metadata`] for a
/// packet that is not UTF-8 or a field that is not a number in its range.
///
/// # Examples
/// ```
/// use pnvs_formats::metadata::parse_gpano;
/// let xmp = br#"<rdf:Description xmlns:G="http://ns.google.com/photos/1.0/panorama/">
///   <G:FullPanoWidthPixels>8000</G:FullPanoWidthPixels><G:FullPanoHeightPixels>4000</G:FullPanoHeightPixels>
///   </rdf:Description>"#;
/// assert_eq!(parse_gpano(xmp).unwrap().unwrap().full, Some((8000, 4000)));
/// assert!(parse_gpano(b"<x:xmpmeta/>").unwrap().is_none());
/// let bad = br#"<d xmlns:GPano="http://ns.google.com/photos/1.0/panorama/" GPano:PosePitchDegrees="1e308"/>"#;
/// assert!(parse_gpano(bad).unwrap_err().to_string().contains("PosePitchDegrees"));
/// ```
pub fn parse_gpano(xmp: &[u8]) -> Result<Option<GPano>, FormatError> {
    xmp_limit(xmp.len())?;
    let text =
        core::str::from_utf8(xmp).map_err(|_| FormatError::Metadata(MetadataFault::NotText))?;
    let Some(prefix) = namespace_prefix(text, GPANO_NS) else {
        return Ok(None);
    };
    let field = |name: &'static str| field_value(text, prefix, name);
    let bad = |field: &'static str, fault: LineFault| {
        FormatError::Metadata(MetadataFault::Field { field, fault })
    };
    let pixels = |name: &'static str| -> Result<Option<u32>, FormatError> {
        field(name)
            .map(|v| {
                v.trim()
                    .parse::<u32>()
                    .map_err(|_| bad(name, LineFault::NotAnInteger))
            })
            .transpose()
    };
    let degrees = |name: &'static str, lo: f64, hi: f64| -> Result<Option<f64>, FormatError> {
        let Some(v) = field(name) else {
            return Ok(None);
        };
        let x: f64 = v
            .trim()
            .parse()
            .map_err(|_| bad(name, LineFault::NotFinite))?;
        if !x.is_finite() {
            return Err(bad(name, LineFault::NotFinite));
        }
        if !(lo..=hi).contains(&x) {
            return Err(bad(name, LineFault::OutOfRange));
        }
        Ok(Some(x))
    };
    let pair = |a: &'static str, b: &'static str| -> Result<Option<(u32, u32)>, FormatError> {
        Ok(match (pixels(a)?, pixels(b)?) {
            (Some(x), Some(y)) => Some((x, y)),
            _ => None,
        })
    };
    Ok(Some(GPano {
        full: pair("FullPanoWidthPixels", "FullPanoHeightPixels")?,
        origin: pair("CroppedAreaLeftPixels", "CroppedAreaTopPixels")?,
        size: pair(
            "CroppedAreaImageWidthPixels",
            "CroppedAreaImageHeightPixels",
        )?,
        pitch: degrees("PosePitchDegrees", -90.0, 90.0)?,
        roll: degrees("PoseRollDegrees", -180.0, 180.0)?,
        heading: degrees("PoseHeadingDegrees", 0.0, 360.0)?,
    }))
}

/// The prefix an XML text binds to `namespace` (`xmlns:PREFIX="namespace"`).
fn namespace_prefix<'a>(text: &'a str, namespace: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(k) = text[from..].find("xmlns:") {
        let start = from + k + "xmlns:".len();
        let rest = &text[start..];
        let end = rest.find('=')?;
        let prefix = rest[..end].trim();
        let value = rest[end + 1..].trim_start();
        let quote = value.chars().next()?;
        if (quote == '"' || quote == '\'')
            && value[1..].starts_with(namespace)
            && value[1 + namespace.len()..].starts_with(quote)
            && !prefix.is_empty()
            && prefix
                .chars()
                .all(|c| c.is_alphanumeric() || c == '_' || c == '-' || c == '.')
        {
            return Some(prefix);
        }
        from = start;
    }
    None
}

/// A property's value, as an attribute (`P:Name="v"`) or an element (`<P:Name>v</P:Name>`).
fn field_value<'a>(text: &'a str, prefix: &str, name: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(k) = text[from..].find(prefix) {
        let at = from + k;
        from = at + prefix.len();
        // The prefix must start a name: not the tail of a longer one.
        let before = text[..at].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == '-' || c == '.') {
            continue;
        }
        let Some(rest) = text[from..]
            .strip_prefix(':')
            .and_then(|r| r.strip_prefix(name))
        else {
            continue;
        };
        let attribute = rest.trim_start();
        if let Some(value) = attribute.strip_prefix('=') {
            let value = value.trim_start();
            let quote = value.chars().next()?;
            if quote == '"' || quote == '\'' {
                let body = &value[1..];
                return body.find(quote).map(|end| &body[..end]);
            }
        } else if let Some(body) = rest.strip_prefix('>') {
            return body.find('<').map(|end| &body[..end]);
        }
    }
    None
}

/// The orientation tag (0x0112) of a TIFF block's first directory.
///
/// # Errors
/// [`MetadataFault::Exif`] for a block that is not TIFF, a directory past its end, or an
/// orientation outside 1–8.
///
/// # Examples
/// ```
/// use pnvs_formats::metadata::exif_orientation;
/// // Little-endian TIFF, one entry: orientation (SHORT, 1) = 6.
/// let tiff = [b'I', b'I', 42, 0, 8, 0, 0, 0, 1, 0, 0x12, 0x01, 3, 0, 1, 0, 0, 0, 6, 0, 0, 0, 0, 0, 0, 0];
/// assert_eq!(exif_orientation(&tiff).unwrap(), Some(6));
/// assert!(exif_orientation(&tiff[..12]).is_err());
/// ```
pub fn exif_orientation(tiff: &[u8]) -> Result<Option<u16>, FormatError> {
    let bad = || FormatError::Metadata(MetadataFault::Exif);
    let little = match tiff.get(..4) {
        Some(b"II*\0") => true,
        Some(b"MM\0*") => false,
        _ => return Err(bad()),
    };
    let u16_at = |at: usize| -> Result<u16, FormatError> {
        let b = tiff.get(at..at + 2).ok_or_else(bad)?;
        Ok(if little {
            u16::from_le_bytes([b[0], b[1]])
        } else {
            u16::from_be_bytes([b[0], b[1]])
        })
    };
    let u32_at = |at: usize| -> Result<u32, FormatError> {
        let b = tiff.get(at..at + 4).ok_or_else(bad)?;
        Ok(if little {
            u32::from_le_bytes([b[0], b[1], b[2], b[3]])
        } else {
            u32::from_be_bytes([b[0], b[1], b[2], b[3]])
        })
    };
    let ifd = u32_at(4)? as usize;
    let count = usize::from(u16_at(ifd)?);
    // Every entry must lie in the block before any is read.
    if ifd + 2 + 12 * count > tiff.len() {
        return Err(bad());
    }
    for k in 0..count {
        let entry = ifd + 2 + 12 * k;
        if u16_at(entry)? == 0x0112 {
            // SHORT, one value, kept in the entry itself.
            if u16_at(entry + 2)? != 3 || u32_at(entry + 4)? != 1 {
                return Err(bad());
            }
            let value = u16_at(entry + 8)?;
            return if (1..=8).contains(&value) {
                Ok(Some(value))
            } else {
                Err(bad())
            };
        }
    }
    Ok(None)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn xmp_with(fields: &str) -> String {
        format!(
            r#"<x:xmpmeta xmlns:x="adobe:ns:meta/"><rdf:RDF xmlns:rdf="http://www.w3.org/1999/02/22-rdf-syntax-ns#"><rdf:Description rdf:about="" xmlns:GPano="http://ns.google.com/photos/1.0/panorama/" {fields}/></rdf:RDF></x:xmpmeta>"#
        )
    }

    fn png_with(chunks: &[(&[u8; 4], Vec<u8>)]) -> Vec<u8> {
        let mut file = b"\x89PNG\r\n\x1a\n".to_vec();
        for (kind, body) in chunks {
            file.extend((body.len() as u32).to_be_bytes());
            file.extend(*kind);
            file.extend(body);
            file.extend([0, 0, 0, 0]);
        }
        file
    }

    #[test]
    fn a_png_itxt_packet_and_an_exif_chunk_are_read() {
        let xmp = xmp_with(
            r#"GPano:FullPanoWidthPixels="4096" GPano:FullPanoHeightPixels="2048" GPano:CroppedAreaLeftPixels="0" GPano:CroppedAreaTopPixels="400" GPano:CroppedAreaImageWidthPixels="4096" GPano:CroppedAreaImageHeightPixels="1248" GPano:PoseHeadingDegrees="350.5""#,
        );
        let mut itxt = b"XML:com.adobe.xmp\0\0\0\0\0".to_vec();
        itxt.extend(xmp.as_bytes());
        let tiff = vec![
            b'M', b'M', 0, 42, 0, 0, 0, 8, 0, 1, 0x01, 0x12, 0, 3, 0, 0, 0, 1, 0, 3, 0, 0,
        ];
        let file = png_with(&[
            (b"IHDR", vec![0; 13]),
            (b"iTXt", itxt),
            (b"eXIf", tiff),
            (b"IEND", vec![]),
        ]);
        let m = read(&file).unwrap();
        assert_eq!(m.orientation, Some(3));
        let g = m.gpano.unwrap();
        assert_eq!(g.heading, Some(350.5));
        let area = g.cropped_area(4096, 1248).unwrap().unwrap();
        assert_eq!((area.left, area.top, area.full_height), (0, 400, 2048));
    }

    #[test]
    fn hostile_metadata_gets_a_clear_error() {
        // An area below the bottom of the sphere.
        let g = GPano {
            full: Some((4096, 2048)),
            origin: Some((0, 1900)),
            size: Some((4096, 1248)),
            ..GPano::default()
        };
        assert!(matches!(
            g.cropped_area(4096, 1248),
            Err(FormatError::Metadata(MetadataFault::CroppedOutside))
        ));
        // A size that lies.
        let e = g.cropped_area(4096, 1000).unwrap_err();
        assert!(
            e.to_string()
                .contains("CroppedAreaImageHeightPixels says 1248"),
            "{e}"
        );
        // A full panorama that is not 2:1.
        let g = GPano {
            full: Some((4096, 4096)),
            ..GPano::default()
        };
        assert!(
            g.cropped_area(4096, 4096)
                .unwrap_err()
                .to_string()
                .contains("not 2:1")
        );
        // Angles of 1e308, NaN, out of range; sizes that are not whole numbers.
        for fields in [
            r#"GPano:PoseRollDegrees="1e308""#,
            r#"GPano:PoseRollDegrees="NaN""#,
            r#"GPano:PosePitchDegrees="91""#,
            r#"GPano:FullPanoWidthPixels="-5" GPano:FullPanoHeightPixels="2""#,
            r#"GPano:FullPanoWidthPixels="99999999999" GPano:FullPanoHeightPixels="2""#,
        ] {
            assert!(
                matches!(
                    parse_gpano(xmp_with(fields).as_bytes()),
                    Err(FormatError::Metadata(MetadataFault::Field { .. }))
                ),
                "{fields}"
            );
        }
        // A packet of 100 MB is refused before it is read as text.
        let big = vec![b' '; 100 << 20];
        assert!(matches!(parse_gpano(&big), Err(FormatError::Limit(_))));
        // A chunk whose length runs past the end of the file.
        let mut file = png_with(&[(b"IHDR", vec![0; 13])]);
        file[8..12].copy_from_slice(&u32::MAX.to_be_bytes());
        assert!(matches!(
            read(&file),
            Err(FormatError::Metadata(MetadataFault::Truncated {
                container: "PNG"
            }))
        ));
        // An EXIF directory that claims more entries than the block holds.
        let tiff = [b'I', b'I', 42, 0, 8, 0, 0, 0, 0xFF, 0xFF];
        assert!(exif_orientation(&tiff).is_err());
        // Files without metadata, and other formats, have none.
        assert_eq!(read(b"GIF89a").unwrap(), Metadata::default());
    }

    #[test]
    fn elements_single_quotes_and_other_prefixes_are_read_and_lookalikes_are_not() {
        let xmp = r#"<r xmlns:p='http://ns.google.com/photos/1.0/panorama/'><p:PosePitchDegrees>-3.5</p:PosePitchDegrees><xp:PoseRollDegrees>9</xp:PoseRollDegrees><r p:PoseRollDegrees = '4'/></r>"#;
        let g = parse_gpano(xmp.as_bytes()).unwrap().unwrap();
        assert_eq!((g.pitch, g.roll), (Some(-3.5), Some(4.0)));
        // A WebP with an XMP chunk (odd length, padded).
        let body = xmp_with(r#"GPano:PoseRollDegrees="1""#);
        let mut file = b"RIFF\0\0\0\0WEBP".to_vec();
        file.extend(b"XMP ");
        file.extend((body.len() as u32).to_le_bytes());
        file.extend(body.as_bytes());
        if body.len() % 2 == 1 {
            file.push(0);
        }
        assert_eq!(read(&file).unwrap().gpano.unwrap().roll, Some(1.0));
    }
}
