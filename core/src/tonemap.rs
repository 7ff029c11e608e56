//! Linear radiance and the display values the networks see.
//!
//! An HDR panorama (Radiance `.hdr`, OpenEXR) holds linear radiance, unbounded above; the
//! networks were trained on sRGB photographs with values in `[0, 1]`. [`ToneMap`] maps one to
//! the other and back: an exposure that brings the panorama's log-average luminance to
//! [`KEY`] (Reinhard's "key" of a normally exposed scene), Reinhard's curve
//! `r = e·x / (1 + e·x)`, then the sRGB encoding. The curve is strictly increasing, so it has an
//! exact inverse; the inverse stops at the panorama's own brightest value ([`ToneMap::peak`]),
//! so a display value a network makes near white never becomes a radiance brighter than
//! anything the camera saw.
//!
//! ```
//! use pnvs_core::FeatureMapRef;
//! use pnvs_core::tonemap::ToneMap;
//! // A dim wall and a window 40 times brighter.
//! let radiance = [0.05, 2.0, 0.05, 2.0, 0.05, 2.0];
//! let tone = ToneMap::for_image(FeatureMapRef::from_slice(&radiance, 3, 1, 2).unwrap()).unwrap();
//! let (wall, window) = (tone.display(0.05), tone.display(2.0));
//! assert!(0.1 < wall && wall < window && window < 1.0);
//! assert!((tone.linear(window) - 2.0).abs() < 1e-4);
//! assert_eq!(tone.linear(1.0), tone.peak()); // never brighter than the panorama
//! ```

use crate::math::{logf, powf};
use crate::{Buffer, Error, FeatureMapMut, FeatureMapRef, Param};

/// The luminance the log-average of a panorama is exposed to (Reinhard's middle grey).
pub const KEY: f32 = 0.18;

/// The Rec. 709 luminance of linear RGB.
#[must_use]
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

/// The sRGB encoding of a linear value in `[0, 1]` (clamped; NaN gives 0).
#[must_use]
pub fn srgb_encode(x: f32) -> f32 {
    let x = x.clamp(0.0, 1.0);
    if x.is_nan() {
        0.0
    } else if x <= 0.003_130_8 {
        12.92 * x
    } else if x >= 1.0 {
        // Exactly, where the formula rounds to 1 − 2⁻²⁴.
        1.0
    } else {
        1.055 * powf(x, 1.0 / 2.4) - 0.055
    }
}

/// The linear value of an sRGB-encoded one in `[0, 1]` (clamped; NaN gives 0): the inverse of
/// [`srgb_encode`].
#[must_use]
pub fn srgb_decode(y: f32) -> f32 {
    let y = y.clamp(0.0, 1.0);
    if y.is_nan() {
        0.0
    } else if y <= 0.040_45 {
        y / 12.92
    } else {
        powf((y + 0.055) / 1.055, 2.4)
    }
}

/// The tone map of one panorama (module docs): its exposure and its brightest value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ToneMap {
    exposure: f32,
    peak: f32,
    /// Reinhard's curve at `peak`: the inverse stops there.
    peak_curve: f32,
}

impl ToneMap {
    /// The tone map with this exposure (a factor on the radiance) whose inverse stops at `peak`.
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::OutOfRange`] with [`Param::Exposure`] for an exposure that
    /// is not a positive number, with [`Param::Radiance`] for a negative or non-finite peak.
    pub fn new(exposure: f32, peak: f32) -> Result<Self, Error> {
        if !exposure.is_finite() {
            return Err(Error::NonFinite(Param::Exposure));
        }
        if exposure <= 0.0 {
            return Err(Error::OutOfRange(Param::Exposure));
        }
        if !peak.is_finite() {
            return Err(Error::NonFinite(Param::Radiance));
        }
        if peak < 0.0 {
            return Err(Error::OutOfRange(Param::Radiance));
        }
        Ok(Self {
            exposure,
            peak,
            peak_curve: curve(exposure * peak),
        })
    }

    /// The tone map of a linear RGB panorama (`3 × H × W`): its log-average luminance exposed
    /// to [`KEY`], its largest value the peak. A black panorama gets the exposure of a
    /// log-average of `1e-6` (it stays black either way).
    ///
    /// # Errors
    /// [`Error::Channels`] for a map that is not RGB; [`Error::NonFinite`] /
    /// [`Error::OutOfRange`] with [`Param::Radiance`] for a value that is NaN, infinite or
    /// negative.
    pub fn for_image(linear: FeatureMapRef<'_>) -> Result<Self, Error> {
        if linear.channels() != 3 {
            return Err(Error::Channels {
                buffer: Buffer::FeatureMap,
                expected: 3,
                actual: linear.channels(),
            });
        }
        let plane = linear.plane_len();
        let data = linear.as_slice();
        let (r, g, b) = (&data[..plane], &data[plane..2 * plane], &data[2 * plane..]);
        let (mut log_sum, mut peak) = (0.0f64, 0.0f32);
        for ((&r, &g), &b) in r.iter().zip(g).zip(b) {
            for x in [r, g, b] {
                if !x.is_finite() {
                    return Err(Error::NonFinite(Param::Radiance));
                }
                if x < 0.0 {
                    return Err(Error::OutOfRange(Param::Radiance));
                }
                peak = peak.max(x);
            }
            // Reinhard's δ keeps black pixels from sending the average to zero.
            log_sum += f64::from(logf(1e-6 + luminance([r, g, b])));
        }
        let log_average = crate::math::exp(log_sum / plane as f64) as f32;
        Self::new(KEY / log_average.max(1e-6), peak)
    }

    /// The factor on the radiance before the curve.
    #[must_use]
    pub fn exposure(self) -> f32 {
        self.exposure
    }

    /// The largest radiance [`ToneMap::linear`] gives.
    #[must_use]
    pub fn peak(self) -> f32 {
        self.peak
    }

    /// The display value of a linear radiance (negative and NaN give 0, `+∞` gives 1).
    #[must_use]
    pub fn display(self, x: f32) -> f32 {
        srgb_encode(curve(self.exposure * x.max(0.0)))
    }

    /// The linear radiance of a display value (clamped to `[0, 1]`), at most [`ToneMap::peak`].
    #[must_use]
    pub fn linear(self, y: f32) -> f32 {
        let r = srgb_decode(y);
        if r >= self.peak_curve {
            return self.peak;
        }
        (r / (1.0 - r) / self.exposure).min(self.peak)
    }

    /// [`ToneMap::display`] of every value of `linear` into `out` (the same shape).
    ///
    /// # Errors
    /// [`Error::Channels`] / [`Error::Size`] when `out`'s shape is not `linear`'s.
    pub fn to_display(
        self,
        linear: FeatureMapRef<'_>,
        out: FeatureMapMut<'_>,
    ) -> Result<(), Error> {
        map_values(linear, out, |x| self.display(x))
    }

    /// [`ToneMap::linear`] of every value of `display` into `out` (the same shape).
    ///
    /// # Errors
    /// [`Error::Channels`] / [`Error::Size`] when `out`'s shape is not `display`'s.
    pub fn to_linear(
        self,
        display: FeatureMapRef<'_>,
        out: FeatureMapMut<'_>,
    ) -> Result<(), Error> {
        map_values(display, out, |y| self.linear(y))
    }
}

/// Reinhard's curve `r = x / (1 + x)` for `x ≥ 0`, `1` at infinity.
fn curve(x: f32) -> f32 {
    if x.is_finite() { x / (1.0 + x) } else { 1.0 }
}

fn map_values(
    from: FeatureMapRef<'_>,
    mut out: FeatureMapMut<'_>,
    f: impl Fn(f32) -> f32,
) -> Result<(), Error> {
    if out.channels() != from.channels() {
        return Err(Error::Channels {
            buffer: Buffer::ToneMapped,
            expected: from.channels(),
            actual: out.channels(),
        });
    }
    if (out.height(), out.width()) != (from.height(), from.width()) {
        return Err(Error::Size {
            buffer: Buffer::ToneMapped,
            expected: [from.height(), from.width()],
            actual: [out.height(), out.width()],
        });
    }
    for (o, &x) in out.as_mut_slice().iter_mut().zip(from.as_slice()) {
        *o = f(x);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trips() {
        for k in 0..=1000 {
            let y = k as f32 / 1000.0;
            assert!((srgb_encode(srgb_decode(y)) - y).abs() < 2e-6, "{y}");
        }
        assert_eq!(srgb_encode(f32::NAN), 0.0);
        assert_eq!(srgb_decode(2.0), 1.0);
    }

    #[test]
    fn the_curve_is_increasing_and_inverts_up_to_the_peak() {
        let tone = ToneMap::new(0.7, 5000.0).unwrap();
        let mut last = -1.0;
        for k in 0..2000 {
            let x = 1e-4 * 1.01f32.powi(k);
            let y = tone.display(x);
            assert!(y >= last, "{x}");
            last = y;
            if x <= 100.0 {
                // Relative error: f32 through the sRGB curve.
                assert!(
                    (tone.linear(y) - x).abs() <= 1e-3 * x + 1e-6,
                    "{x}: {}",
                    tone.linear(y)
                );
            }
        }
        assert_eq!(tone.display(f32::INFINITY), 1.0);
        assert_eq!(tone.display(-3.0), 0.0);
        assert_eq!(tone.linear(1.0), 5000.0);
        assert_eq!(tone.linear(f32::NAN), 0.0);
    }

    #[test]
    fn exposure_brings_the_log_average_to_the_key() {
        let radiance = [4.0f32; 3 * 8];
        let tone =
            ToneMap::for_image(FeatureMapRef::from_slice(&radiance, 3, 2, 4).unwrap()).unwrap();
        assert!((tone.exposure() * 4.0 - KEY).abs() < 1e-5);
        assert_eq!(tone.peak(), 4.0);
        let black = [0.0f32; 3 * 8];
        let tone = ToneMap::for_image(FeatureMapRef::from_slice(&black, 3, 2, 4).unwrap()).unwrap();
        assert_eq!((tone.display(0.0), tone.linear(0.7)), (0.0, 0.0));
    }

    #[test]
    fn bad_values_and_shapes_are_refused() {
        let mut radiance = [1.0f32; 3 * 8];
        let map = |r: &[f32]| ToneMap::for_image(FeatureMapRef::from_slice(r, 3, 2, 4).unwrap());
        radiance[5] = f32::NAN;
        assert_eq!(map(&radiance), Err(Error::NonFinite(Param::Radiance)));
        radiance[5] = -0.5;
        assert_eq!(map(&radiance), Err(Error::OutOfRange(Param::Radiance)));
        assert_eq!(
            ToneMap::new(0.0, 1.0),
            Err(Error::OutOfRange(Param::Exposure))
        );
        assert_eq!(
            ToneMap::new(f32::NAN, 1.0),
            Err(Error::NonFinite(Param::Exposure))
        );
        assert_eq!(
            ToneMap::new(1.0, f32::INFINITY),
            Err(Error::NonFinite(Param::Radiance))
        );
        let gray = [1.0f32; 8];
        assert!(matches!(
            ToneMap::for_image(FeatureMapRef::from_slice(&gray, 1, 2, 4).unwrap()),
            Err(Error::Channels {
                expected: 3,
                actual: 1,
                ..
            })
        ));
        let tone = ToneMap::new(1.0, 1.0).unwrap();
        let src = [0.5f32; 3 * 8];
        let mut out = [0.0f32; 3 * 2];
        assert!(matches!(
            tone.to_display(
                FeatureMapRef::from_slice(&src, 3, 2, 4).unwrap(),
                FeatureMapMut::from_slice(&mut out, 3, 1, 2).unwrap()
            ),
            Err(Error::Size {
                buffer: Buffer::ToneMapped,
                ..
            })
        ));
    }
}
