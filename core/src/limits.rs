//! Limits on sizes taken from untrusted input, checked before anything is allocated from them.
//!
//! One [`Limits`] value travels from the caller (the command line, the pipeline, the web page) to
//! every reader of outside data: the panorama's pixel count (checked on the header, before
//! decoding), the bytes of a text file (layout, camera, split) or a network file, the number of
//! layout corners, and the networks' input height. The defaults suit a real tool: the panoramas
//! of common 360° cameras (6080 × 3040) and large stitches up to 16384 × 8192 (134 M pixels) fit;
//! a forged header claiming 20000 × 10000 pixels does not get gigabytes allocated for it.

use crate::error::LimitExceeded;
use crate::room::MAX_CORNERS;

/// Size limits for untrusted input (module docs).
///
/// # Examples
/// ```
/// use pnvs_core::Limits;
/// let limits = Limits::default();
/// assert!(limits.check_image(6080, 3040).is_ok()); // a common 360° camera
/// assert!(limits.check_image(20_000, 10_000).is_err());
/// let strict = Limits { image_pixels: 1 << 20, ..Limits::default() };
/// assert!(strict.check_image(2048, 1024).is_err());
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// Most pixels of a decoded image (width × height).
    pub image_pixels: u64,
    /// Most bytes of a text file (layout, camera, split, `model.json`).
    pub text_bytes: u64,
    /// Most bytes of an encoded image file.
    pub image_file_bytes: u64,
    /// Most bytes of one network (ONNX) file.
    pub model_bytes: u64,
    /// Most wall corners of a layout; at most [`MAX_CORNERS`].
    pub corners: usize,
    /// Tallest network input, pixels (the width is twice it).
    pub network_height: u64,
}

impl Limits {
    /// The defaults (module docs): 16384 × 8192 pixels, 1 MiB text files, 256 MiB image files,
    /// 256 MiB network files, [`MAX_CORNERS`] corners, networks up to 1024 pixels tall.
    pub const DEFAULT: Self = Self {
        image_pixels: 16384 * 8192,
        text_bytes: 1 << 20,
        image_file_bytes: 256 << 20,
        model_bytes: 256 << 20,
        corners: MAX_CORNERS,
        network_height: 1024,
    };

    /// Checks an image size (from its header) against [`Limits::image_pixels`].
    ///
    /// # Errors
    /// [`LimitExceeded::ImagePixels`].
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Limits::DEFAULT.check_image(16384, 8192).is_ok());
    /// assert!(pnvs_core::Limits::DEFAULT.check_image(16386, 8193).is_err());
    /// ```
    pub const fn check_image(&self, width: u32, height: u32) -> Result<(), LimitExceeded> {
        let pixels = width as u64 * height as u64;
        if pixels > self.image_pixels {
            return Err(LimitExceeded::ImagePixels {
                pixels,
                max: self.image_pixels,
            });
        }
        Ok(())
    }

    /// Checks a text file's size against [`Limits::text_bytes`].
    ///
    /// # Errors
    /// [`LimitExceeded::FileBytes`].
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Limits::DEFAULT.check_text(2 << 20).is_err());
    /// ```
    pub const fn check_text(&self, bytes: u64) -> Result<(), LimitExceeded> {
        check_bytes(bytes, self.text_bytes)
    }

    /// Checks an encoded image file's size against [`Limits::image_file_bytes`].
    ///
    /// # Errors
    /// [`LimitExceeded::FileBytes`].
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Limits::DEFAULT.check_image_file(1 << 20).is_ok());
    /// ```
    pub const fn check_image_file(&self, bytes: u64) -> Result<(), LimitExceeded> {
        check_bytes(bytes, self.image_file_bytes)
    }

    /// Checks a network file's size against [`Limits::model_bytes`].
    ///
    /// # Errors
    /// [`LimitExceeded::FileBytes`].
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Limits::DEFAULT.check_model(1 << 40).is_err());
    /// ```
    pub const fn check_model(&self, bytes: u64) -> Result<(), LimitExceeded> {
        check_bytes(bytes, self.model_bytes)
    }

    /// Checks a corner count against [`Limits::corners`] (and [`MAX_CORNERS`]).
    ///
    /// # Errors
    /// [`LimitExceeded::Corners`].
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Limits::DEFAULT.check_corners(65).is_err());
    /// ```
    pub const fn check_corners(&self, corners: usize) -> Result<(), LimitExceeded> {
        let max = if self.corners < MAX_CORNERS {
            self.corners
        } else {
            MAX_CORNERS
        };
        if corners > max {
            return Err(LimitExceeded::Corners { corners, max });
        }
        Ok(())
    }

    /// Checks a network input height against [`Limits::network_height`].
    ///
    /// # Errors
    /// [`LimitExceeded::NetworkHeight`].
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::Limits::DEFAULT.check_network_height(128).is_ok());
    /// assert!(pnvs_core::Limits::DEFAULT.check_network_height(4096).is_err());
    /// ```
    pub const fn check_network_height(&self, height: u64) -> Result<(), LimitExceeded> {
        if height > self.network_height {
            return Err(LimitExceeded::NetworkHeight {
                height,
                max: self.network_height,
            });
        }
        Ok(())
    }
}

impl Default for Limits {
    fn default() -> Self {
        Self::DEFAULT
    }
}

const fn check_bytes(bytes: u64, max: u64) -> Result<(), LimitExceeded> {
    if bytes > max {
        return Err(LimitExceeded::FileBytes { bytes, max });
    }
    Ok(())
}
