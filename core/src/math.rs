//! The one place the core calls floating-point functions.
//!
//! Everything routes to `libm` so native, bare-metal and wasm builds agree bit for bit and nothing
//! depends on `std`'s platform math.

pub(crate) use core::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI, TAU};

#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

#[inline]
#[cfg_attr(not(feature = "alloc"), allow(dead_code))] // only the ODS splat needs it
pub(crate) fn asin(x: f64) -> f64 {
    libm::asin(x)
}

#[inline]
pub(crate) fn tan(x: f64) -> f64 {
    libm::tan(x)
}

#[inline]
pub(crate) fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// `atan2(y, x)` without branches, so loops over many points vectorize; for finite `x`, `y`
/// within 2 ulp of [`atan2`] (tested), the same signed-zero results, and in `[−π, π]`.
///
/// The octant reduction `a = min(|x|, |y|) / max(|x|, |y|) ∈ [0, 1]`, then Cephes' rational
/// `atan` (`x + x³·P(x²)/Q(x²)` on `[0, 0.66]`, and `π/4 + atan((a − 1)/(a + 1))` above).
/// Plain IEEE operations only (no fused multiply-add), so every target computes the same bits.
#[inline(always)]
pub(crate) fn atan2_branchless(y: f64, x: f64) -> f64 {
    const SIGN: u64 = 1 << 63;
    const P: [f64; 5] = [
        -8.750_608_600_031_904e-1,
        -1.615_753_718_733_365e1,
        -7.500_855_792_314_705e1,
        -1.228_866_684_490_136_2e2,
        -6.485_021_904_942_025e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306e1,
        1.650_270_098_316_988e2,
        4.328_810_604_912_903e2,
        4.853_903_996_359_137e2,
        1.945_506_571_482_614e2,
    ];
    // The bits of π/4 below its f64 value.
    const PI_4_LOW: f64 = 3.061_616_997_868_383e-17;
    let (ax, ay) = (
        f64::from_bits(x.to_bits() & !SIGN),
        f64::from_bits(y.to_bits() & !SIGN),
    );
    let (lo, hi) = if ay > ax { (ax, ay) } else { (ay, ax) };
    let a = if hi > 0.0 { lo / hi } else { 0.0 };
    let big = a > 0.66;
    let r = if big { (a - 1.0) / (a + 1.0) } else { a };
    let z = r * r;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let small = r + r * (z * p / q);
    let t = if big {
        FRAC_PI_4 + (small + PI_4_LOW)
    } else {
        small
    };
    let t = if ay > ax { FRAC_PI_2 - t } else { t };
    let t = if x.to_bits() & SIGN != 0 { PI - t } else { t };
    f64::from_bits(t.to_bits() | (y.to_bits() & SIGN))
}

/// Correctly rounded (IEEE 754) either way: with `std` the compiler's intrinsic, which loops over
/// points can vectorize, without it `libm`'s — the same bits.
#[inline]
pub(crate) fn sqrt(x: f64) -> f64 {
    #[cfg(feature = "std")]
    {
        x.sqrt()
    }
    #[cfg(not(feature = "std"))]
    {
        libm::sqrt(x)
    }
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

/// The platform's `powf` where `std` is linked (glibc's is several times faster than the
/// portable one, and the tone map calls it for every value of a view), else `libm`'s.
#[inline]
pub(crate) fn powf(x: f32, y: f32) -> f32 {
    #[cfg(feature = "std")]
    {
        x.powf(y)
    }
    #[cfg(not(feature = "std"))]
    {
        libm::powf(x, y)
    }
}

#[inline]
pub(crate) fn logf(x: f32) -> f32 {
    libm::logf(x)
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

/// The next value of a xorshift64 stream (tests' deterministic inputs).
#[cfg(test)]
pub(crate) fn xorshift(state: &mut u64) -> u64 {
    *state ^= *state << 13;
    *state ^= *state >> 7;
    *state ^= *state << 17;
    *state
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_rem_euclid_agrees_with_fmod_in_range() {
        for x in [0.0, 1e-300, 512.5, 1_023.999_999_999] {
            assert_eq!(rem_euclid(x, 1024.0), libm::fmod(x, 1024.0));
        }
    }

    /// Distance in units in the last place between two finite values of the same sign.
    fn ulps(a: f64, b: f64) -> u64 {
        let key = |x: f64| {
            let bits = x.to_bits() as i64;
            if bits < 0 { i64::MIN - bits } else { bits }
        };
        key(a).abs_diff(key(b))
    }

    #[test]
    fn the_branchless_atan2_is_within_2_ulp_of_libm() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || xorshift(&mut state);
        let mut worst = 0;
        for n in 0..400_000 {
            // Uniform angles and lengths over many octaves, and raw bit patterns.
            let (y, x) = if n % 2 == 0 {
                let angle = (next() >> 11) as f64 / (1u64 << 53) as f64 * TAU - PI;
                let length = libm::exp2((next() % 80) as f64 - 40.0);
                (length * libm::sin(angle), length * libm::cos(angle))
            } else {
                let y = f64::from_bits(next() >> 2) * if next() % 2 == 0 { 1.0 } else { -1.0 };
                let x = f64::from_bits(next() >> 2) * if next() % 2 == 0 { 1.0 } else { -1.0 };
                (y, x)
            };
            if !(x.is_finite() && y.is_finite()) {
                continue;
            }
            let (got, want) = (atan2_branchless(y, x), atan2(y, x));
            assert_eq!(got.is_sign_negative(), want.is_sign_negative(), "{y} {x}");
            let e = ulps(got, want);
            assert!(e <= 2, "atan2({y}, {x}) = {got}, libm {want}: {e} ulp");
            worst = worst.max(e);
        }
        assert!(worst >= 1, "the test must reach the approximation's error");
        for (y, x) in [
            (0.0, 0.0),
            (-0.0, 0.0),
            (0.0, -0.0),
            (-0.0, -0.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 1.0),
            (-1.0, -1.0),
            (1e-300, 1.0),
            (1.0, 1e-300),
            (f64::MAX, f64::MAX),
        ] {
            let (got, want) = (atan2_branchless(y, x), atan2(y, x));
            assert!(
                got.to_bits() == want.to_bits() || ulps(got, want) <= 1,
                "atan2({y}, {x}) = {got}, libm {want}"
            );
            assert!((-PI..=PI).contains(&got));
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
