//! The one place the core calls floating-point functions.
//!
//! Everything routes to `libm` so native, bare-metal and wasm builds agree bit for bit and nothing
//! depends on `std`'s platform math.

pub(crate) use core::f64::consts::{FRAC_PI_2, PI, TAU};

#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[inline]
pub(crate) fn tan(x: f64) -> f64 {
    libm::tan(x)
}

#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    libm::sqrt(x)
}

#[inline]
pub(crate) fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

#[inline]
pub(crate) fn exp(x: f64) -> f64 {
    libm::exp(x)
}

#[inline]
pub(crate) fn expf(x: f32) -> f32 {
    libm::expf(x)
}

/// `floor(x)` as an integer, for `|x| < 2^52` (exact there; saturating beyond, 0 for NaN) —
/// without the software `floor` of `libm`.
#[inline]
pub(crate) fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    if (t as f64) > x { t - 1 } else { t }
}

/// `i mod w` into `[0, w)` for `w > 0`, by one add or subtract in the usual range `[−w, 2w)`.
#[inline]
pub(crate) fn wrap(i: i64, w: i64) -> i64 {
    if i < 0 {
        if i >= -w { i + w } else { i.rem_euclid(w) }
    } else if i >= w {
        if i < 2 * w { i - w } else { i.rem_euclid(w) }
    } else {
        i
    }
}

#[inline]
pub(crate) fn floor(x: f64) -> f64 {
    libm::floor(x)
}

#[inline]
pub(crate) fn ceil(x: f64) -> f64 {
    libm::ceil(x)
}

#[inline]
pub(crate) fn abs(x: f64) -> f64 {
    libm::fabs(x)
}

/// `x mod m` in `[0, m)` for finite `x` and `m > 0` (exact: `fmod` has no rounding error).
#[inline]
pub(crate) fn rem_euclid(x: f64, m: f64) -> f64 {
    // The common case, exactly what fmod returns for it, without its loop.
    if x >= 0.0 && x < m {
        return x;
    }
    let r = libm::fmod(x, m);
    let r = if r < 0.0 { r + m } else { r };
    // `r + m` rounds up to `m` for tiny negative `r`: that is 0 on the circle.
    if r >= m { 0.0 } else { r }
}

/// Wraps an angle into `[−π, π)`.
#[inline]
pub(crate) fn wrap_angle(a: f64) -> f64 {
    rem_euclid(a + PI, TAU) - PI
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_floor_and_wrap_agree_with_the_exact_ones() {
        for x in [
            -3.5,
            -1.0,
            -0.25,
            -1e-300,
            0.0,
            0.5,
            1.0,
            1_023.999_999,
            4.5e15,
            -4.5e15,
        ] {
            assert_eq!(floor_i64(x), floor(x) as i64, "{x}");
        }
        for i in -5000..5000 {
            for w in [1, 7, 1024] {
                assert_eq!(wrap(i, w), i.rem_euclid(w), "{i} {w}");
            }
        }
        for x in [0.0, 1e-300, 512.5, 1_023.999_999_999] {
            assert_eq!(rem_euclid(x, 1024.0), libm::fmod(x, 1024.0));
        }
    }

    #[test]
    fn rem_euclid_stays_in_range() {
        assert_eq!(rem_euclid(-1e-300, 1024.0), 0.0);
        assert_eq!(rem_euclid(1024.0, 1024.0), 0.0);
        assert_eq!(rem_euclid(-1.0, 1024.0), 1023.0);
        let r = rem_euclid(-1e-17, 1.0);
        assert!((0.0..1.0).contains(&r));
        for x in [1e300, -1e300, f64::MAX, -f64::MAX, 1e17 + 3.0] {
            let r = rem_euclid(x, 1024.0);
            assert!((0.0..1024.0).contains(&r), "{x} → {r}");
        }
    }

    #[test]
    fn wrap_angle_is_half_open() {
        assert_eq!(wrap_angle(PI), -PI);
        assert!((wrap_angle(3.0 * PI + 0.5) - (-PI + 0.5)).abs() < 1e-12);
    }
}
