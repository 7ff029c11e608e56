//! The depth encoding of Structured3D and PNVS: 16-bit samples in millimetres, 0 = no reading.
//!
//! Depth in pnvs is the Euclidean distance from the camera centre in metres (`f32`). Encoding
//! rounds to the nearest millimetre and saturates at 65.535 m; non-finite and non-positive
//! distances become 0. Decoding is `mm / 1000` in `f32` (0 stays 0, "no reading").

use crate::FormatError;

/// Largest encodable distance, metres.
pub const MAX_METRES: f32 = 65.535;

/// Decodes millimetre samples into metres.
///
/// # Errors
/// [`FormatError::Length`] unless `out` has the samples' length.
///
/// # Examples
/// ```
/// let mut m = [0.0f32; 3];
/// pnvs_formats::depth::decode_mm(&[0, 1500, 65535], &mut m).unwrap();
/// assert_eq!(m, [0.0, 1.5, 65.535]);
/// ```
pub fn decode_mm(mm: &[u16], out: &mut [f32]) -> Result<(), FormatError> {
    check(mm.len(), out.len())?;
    for (d, &v) in out.iter_mut().zip(mm) {
        *d = f32::from(v) / 1000.0;
    }
    Ok(())
}

/// Encodes distances in metres as millimetre samples (module docs).
///
/// # Errors
/// [`FormatError::Length`] unless `out` has the distances' length.
///
/// # Examples
/// ```
/// let mut mm = [0u16; 4];
/// pnvs_formats::depth::encode_mm(&[1.2344, f32::NAN, -1.0, 100.0], &mut mm).unwrap();
/// assert_eq!(mm, [1234, 0, 0, 65535]);
/// ```
pub fn encode_mm(metres: &[f32], out: &mut [u16]) -> Result<(), FormatError> {
    check(metres.len(), out.len())?;
    for (v, &d) in out.iter_mut().zip(metres) {
        *v = if d.is_finite() && d > 0.0 {
            (d * 1000.0).round().min(65535.0) as u16
        } else {
            0
        };
    }
    Ok(())
}

fn check(expected: usize, actual: usize) -> Result<(), FormatError> {
    if expected == actual {
        Ok(())
    } else {
        Err(FormatError::Length { expected, actual })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_within_half_a_millimetre() {
        let metres: Vec<f32> = (0..2000).map(|k| 0.0137 * k as f32).collect();
        let mut mm = vec![0u16; metres.len()];
        encode_mm(&metres, &mut mm).unwrap();
        let mut back = vec![0.0f32; metres.len()];
        decode_mm(&mm, &mut back).unwrap();
        for (a, b) in metres.iter().zip(&back).skip(1) {
            assert!((a - b).abs() <= 0.0005 + 1e-6 * a, "{a} {b}");
        }
        assert!(matches!(
            decode_mm(&mm, &mut back[1..]),
            Err(FormatError::Length { .. })
        ));
    }
}
