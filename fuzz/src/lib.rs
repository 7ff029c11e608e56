//! Shared input generators for the fuzz targets: floats that hit the hard places (the seam, the
//! poles, subnormals, NaN, ±∞, huge values, a few ULPs off), grids, rooms and translations.

use arbitrary::{Arbitrary, Result, Unstructured};

use pnvs_core::{DVec2, DVec3, Equirect, Room};

/// Values where geometry code breaks: ±π, the poles, zero signs, subnormals, non-finite, huge.
const SPECIAL: [f64; 20] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    std::f64::consts::PI,
    -std::f64::consts::PI,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    std::f64::consts::TAU,
    f64::EPSILON,
    f64::MIN_POSITIVE,
    f64::MIN_POSITIVE / 8.0,
    1e-300,
    1e300,
    f64::MAX,
    -f64::MAX,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
];

/// A float: a special value, a special value a few ULPs off, a value in a scale range, or raw bits.
pub fn float(u: &mut Unstructured<'_>, scale: f64) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=7)? {
        0 => SPECIAL[u.choose_index(SPECIAL.len())?],
        1 => {
            let base = SPECIAL[u.choose_index(SPECIAL.len())?];
            let ulps = i64::from(u.int_in_range(-4i8..=4)?);
            f64::from_bits(base.to_bits().wrapping_add_signed(ulps))
        }
        2 => f64::from_bits(u64::arbitrary(u)?),
        _ => (f64::from(u.int_in_range(-1_000_000i32..=1_000_000)?) / 1_000_000.0) * scale,
    })
}

/// A finite float in `[−scale, scale]`, dense near the ends and zero.
pub fn finite(u: &mut Unstructured<'_>, scale: f64) -> Result<f64> {
    Ok(match u.int_in_range(0u8..=5)? {
        0 => scale,
        1 => -scale,
        2 => 0.0,
        _ => (f64::from(u.int_in_range(-1_000_000i32..=1_000_000)?) / 1_000_000.0) * scale,
    })
}

/// A grid of height 1..=`max_height` (width 2H).
pub fn grid(u: &mut Unstructured<'_>, max_height: u32) -> Result<Equirect> {
    let h = u.int_in_range(1..=max_height)?;
    Ok(Equirect::with_height(h).expect("height within limits"))
}

/// Image coordinates on `grid`: on the seam, at the poles, at pixel centres, or anywhere.
pub fn uv(u: &mut Unstructured<'_>, grid: Equirect) -> Result<DVec2> {
    let (w, h) = (f64::from(grid.width()), f64::from(grid.height()));
    let col = match u.int_in_range(0u8..=4)? {
        0 => 0.0,
        1 => w * (1.0 - f64::EPSILON),
        2 => f64::from(u.int_in_range(0..=grid.width() - 1)?) + 0.5,
        3 => float(u, w)?,
        _ => finite(u, 1.0)?.abs() * w,
    };
    let row = match u.int_in_range(0u8..=4)? {
        0 => 0.0,
        1 => h,
        2 => f64::from(u.int_in_range(0..=grid.height() - 1)?) + 0.5,
        3 => float(u, h)?,
        _ => finite(u, 1.0)?.abs() * h,
    };
    Ok(DVec2::new(col, row))
}

/// A vector with components from [`float`].
pub fn vec3(u: &mut Unstructured<'_>, scale: f64) -> Result<DVec3> {
    Ok(DVec3::new(
        float(u, scale)?,
        float(u, scale)?,
        float(u, scale)?,
    ))
}

/// A valid room: a star-shaped polygon around the origin (3–16 corners at increasing angles and
/// random distances), or an axis-aligned L whose inside contains the origin.
pub fn room(u: &mut Unstructured<'_>) -> Result<Room> {
    let floor = -0.1 - finite(u, 2.0)?.abs();
    let ceiling = 0.1 + finite(u, 2.0)?.abs();
    if bool::arbitrary(u)? {
        let n = u.int_in_range(3usize..=16)?;
        let mut corners = Vec::with_capacity(n);
        for k in 0..n {
            let jitter = finite(u, 0.45)?;
            let angle = (k as f64 + 0.5 + jitter) / n as f64 * std::f64::consts::TAU;
            let r = 0.2 + finite(u, 6.0)?.abs();
            corners.push(DVec2::from_angle(angle) * r);
        }
        Room::new(&corners, floor, ceiling).or_else(|_| square(floor, ceiling))
    } else {
        let (w, h) = (1.0 + finite(u, 5.0)?.abs(), 1.0 + finite(u, 5.0)?.abs());
        let (a, b) = (
            0.2 + 0.6 * finite(u, 1.0)?.abs(),
            0.2 + 0.6 * finite(u, 1.0)?.abs(),
        );
        let cam = DVec2::new(
            0.1 + (w - 0.2) * finite(u, 1.0)?.abs(),
            0.1 + (a * h - 0.2).max(0.0) * finite(u, 1.0)?.abs(),
        );
        let p = |x: f64, y: f64| DVec2::new(x, y) - cam;
        let l = [
            p(0.0, 0.0),
            p(w, 0.0),
            p(w, a * h),
            p(b * w, a * h),
            p(b * w, h),
            p(0.0, h),
        ];
        Room::new(&l, floor, ceiling).or_else(|_| square(floor, ceiling))
    }
}

fn square(floor: f64, ceiling: f64) -> Result<Room> {
    let s = [
        DVec2::new(-1.0, -1.0),
        DVec2::new(1.0, -1.0),
        DVec2::new(1.0, 1.0),
        DVec2::new(-1.0, 1.0),
    ];
    Room::new(&s, floor, ceiling).map_err(|_| arbitrary::Error::IncorrectFormat)
}

/// Circular distance between two columns on a grid of width `w`.
#[must_use]
pub fn column_distance(a: f64, b: f64, w: f64) -> f64 {
    let d = (a - b).rem_euclid(w);
    d.min(w - d)
}
