//! How the crates print quantities a person reads: [`Metres`] for vectors, [`Metre`] for one
//! coordinate.

use core::fmt;

use glam::DVec3;

/// A position or translation printed the way a person writes it: `(0, 1.25, -0.5) m`.
///
/// Each coordinate is rounded to the millimetre with trailing zeros dropped; magnitudes of a
/// kilometre and more (typos, forged input) use scientific notation so a `1e308` stays short.
///
/// # Examples
/// ```
/// use pnvs_core::{DVec3, Metres};
/// assert_eq!(Metres(DVec3::new(0.0, 1.0, -0.25)).to_string(), "(0, 1, -0.25) m");
/// assert_eq!(Metres(DVec3::new(1e308, 0.0004, 2.0 / 3.0)).to_string(), "(1e308, 0, 0.667) m");
/// assert_eq!(Metres(DVec3::new(f64::NAN, 0.0, 0.0)).to_string(), "(NaN, 0, 0) m");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metres(pub DVec3);

/// One coordinate as [`Metres`] prints it, without the unit: millimetres, trailing zeros dropped,
/// scientific notation from a kilometre on.
///
/// # Examples
/// ```
/// assert_eq!(pnvs_core::Metre(-1.7244).to_string(), "-1.724");
/// assert_eq!(pnvs_core::Metre(2.0).to_string(), "2");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metre(pub f64);

impl fmt::Display for Metre {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        if !x.is_finite() || x.abs() >= 1000.0 {
            return write!(f, "{x:e}");
        }
        // Round to the millimetre; `+ 0.0` turns a rounded -0 into 0.
        let mm = libm::round(x * 1000.0) / 1000.0 + 0.0;
        let mut digits = [0u8; 24];
        let mut buf = Buffer {
            bytes: &mut digits,
            len: 0,
        };
        fmt::write(&mut buf, format_args!("{mm:.3}"))?;
        let len = buf.len;
        let text = core::str::from_utf8(&digits[..len]).map_err(|_| fmt::Error)?;
        let text = text.trim_end_matches('0').trim_end_matches('.');
        f.write_str(if text == "-0" { "0" } else { text })
    }
}

/// A fixed stack buffer for one formatted number (no allocator in the core).
struct Buffer<'a> {
    bytes: &'a mut [u8],
    len: usize,
}

impl fmt::Write for Buffer<'_> {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        let slot = self.bytes.get_mut(self.len..end).ok_or(fmt::Error)?;
        slot.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

impl fmt::Display for Metres {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let DVec3 { x, y, z } = self.0;
        write!(f, "({}, {}, {}) m", Metre(x), Metre(y), Metre(z))
    }
}
