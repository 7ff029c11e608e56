//! Upright alignment: which way is up in a panorama taken by a tilted camera, and the exact
//! rotation of an equirectangular image that straightens it.
//!
//! Everything downstream (the Manhattan layout fit, the networks, a move along the floor)
//! assumes the camera's Z is the room's vertical. A hand-held or pole-mounted camera is rarely
//! level, so [`estimate`] finds the room's three orthogonal directions from the straight edges
//! the panorama shows, and [`Tilt::leveling`] with [`rotate`] resamples the panorama so that
//! the vertical one becomes Z.
//!
//! **Lines on the sphere.** A straight 3-D edge seen from the camera centre lies in a plane
//! through the centre, so on the sphere of directions it is a great circle, known by the
//! plane's normal `n`. Every edge running along a direction `v` has `n · v = 0`: the room's
//! vertical is the direction most normals are orthogonal to, and the two horizontal directions
//! of a Manhattan room explain the rest. The edges are found the way the LSD line-segment
//! detector finds them (grow regions of pixels whose level lines agree, strongest gradient
//! first), except that pixels are compared by the great circle their level line lies on rather
//! than by its angle in the image, so a region follows a straight edge however the
//! equirectangular projection bends it. Each region's normal is then fitted to the pixels'
//! positions (the plane through the centre closest to them, weighted by gradient), which is
//! precise to a fraction of a pixel where the gradient's own angle is not.
//!
//! **The directions.** A coarse-to-fine search over directions within `max_tilt` of Z for the
//! vertical, a search over the heading of the horizontal pair, then a robust Gauss–Newton fit of
//! the rotation whose axes the edges' normals are orthogonal to (each edge assigned to the axis
//! it fits best, Tukey weights with a shrinking window).
//!
//! Orientation convention (the camera frame of docs/architecture.md, X right, Y forward, Z up):
//! a camera pitched up by `p` and rolled by `r` sees the world's up at
//! `(−cos p · sin r, sin p, cos p · cos r)`. A positive roll turns the camera's top to its
//! right, so the horizon turns counter-clockwise in the image, as in Google's GPano
//! `PoseRollDegrees`.

use alloc::vec;
use alloc::vec::Vec;

use glam::{DMat3, DVec3};

use crate::FeatureMap;
use crate::buffers::{FeatureMapMut, FeatureMapRef};
use crate::coords::Equirect;
use crate::error::{self, Buffer, Error, Param};
use crate::math;
use crate::resample::{Bilinear, downsample_area};

/// A tilt at or below this (radians, 0.25°) is level: straightening it would only blur the
/// image, so callers leave such panoramas as they are.
pub const LEVEL: f64 = 0.25 * math::PI / 180.0;

/// A rotation of directions, a 3 × 3 orthonormal matrix with determinant +1.
///
/// # Examples
/// ```
/// use pnvs_core::{DVec3, upright::Rotation};
/// let quarter = Rotation::about_axis(DVec3::Z, std::f64::consts::FRAC_PI_2).unwrap();
/// assert!((quarter.apply(DVec3::X) - DVec3::Y).length() < 1e-15);
/// assert!((quarter.inverse().apply(DVec3::Y) - DVec3::X).length() < 1e-15);
/// assert!(Rotation::IDENTITY.is_identity());
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotation {
    m: DMat3,
}

impl Rotation {
    /// The rotation that changes nothing.
    pub const IDENTITY: Self = Self { m: DMat3::IDENTITY };

    /// The rotation with matrix `rows` (`rows[i][j]` is row `i`, column `j`; it maps `v` to
    /// `M·v`), re-orthonormalized so that every rotation this type holds is exact to rounding.
    ///
    /// # Errors
    /// [`Error::NonFinite`] ([`Param::Rotation`]) for a non-finite entry,
    /// [`Error::OutOfRange`] ([`Param::Rotation`]) for a matrix that is not orthonormal with
    /// determinant +1 to within 1e-6 (a reflection, a scale, a shear).
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Error, Param, upright::Rotation};
    /// let r = Rotation::from_rows([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]).unwrap();
    /// assert_eq!(r.rows()[1][0], 1.0);
    /// let mirror = [[-1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    /// assert_eq!(Rotation::from_rows(mirror), Err(Error::OutOfRange(Param::Rotation)));
    /// ```
    pub fn from_rows(rows: [[f64; 3]; 3]) -> Result<Self, Error> {
        if rows.as_flattened().iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite(Param::Rotation));
        }
        let m = DMat3::from_cols_array_2d(&rows).transpose();
        let gram = m.transpose() * m;
        let off = (gram - DMat3::IDENTITY).to_cols_array();
        if off.iter().any(|x| math::abs(*x) > 1e-6) || m.determinant() <= 0.0 {
            return Err(Error::OutOfRange(Param::Rotation));
        }
        Ok(Self {
            m: orthonormalized(m),
        })
    }

    /// The rotation by `angle` radians about `axis` (right-handed: a positive angle about +Z
    /// turns +X towards +Y).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite angle ([`Param::Rotation`]) or axis
    /// ([`Param::Direction`]), [`Error::OutOfRange`] ([`Param::Direction`]) for a zero axis.
    pub fn about_axis(axis: DVec3, angle: f64) -> Result<Self, Error> {
        let angle = error::finite(angle, Param::Rotation)?;
        let k = unit(axis)?;
        let (s, c) = math::sin_cos(angle);
        let cross = skew(k);
        Ok(Self {
            m: DMat3::IDENTITY + cross * s + cross * cross * (1.0 - c),
        })
    }

    /// The matrix, by rows.
    #[must_use]
    pub fn rows(&self) -> [[f64; 3]; 3] {
        self.m.transpose().to_cols_array_2d()
    }

    /// `R·v`.
    #[must_use]
    pub fn apply(&self, v: DVec3) -> DVec3 {
        self.m * v
    }

    /// The inverse rotation (the transpose).
    #[must_use]
    pub fn inverse(&self) -> Self {
        Self {
            m: self.m.transpose(),
        }
    }

    /// This rotation followed by `next`: `next · self`.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{DVec3, upright::Rotation};
    /// let a = Rotation::about_axis(DVec3::X, 0.3).unwrap();
    /// let b = Rotation::about_axis(DVec3::Y, -0.7).unwrap();
    /// let v = DVec3::new(0.2, -0.5, 0.8);
    /// assert!((a.then(&b).apply(v) - b.apply(a.apply(v))).length() < 1e-15);
    /// ```
    #[must_use]
    pub fn then(&self, next: &Self) -> Self {
        Self {
            m: orthonormalized(next.m * self.m),
        }
    }

    /// The angle it turns by, radians in `[0, π]`.
    #[must_use]
    pub fn angle(&self) -> f64 {
        let c =
            ((self.m.x_axis.x + self.m.y_axis.y + self.m.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0);
        // acos through atan2, precise near 0 where acos is not.
        let s = math::sqrt((1.0 - c) * (1.0 + c));
        math::atan2(s, c)
    }

    /// Whether it is exactly the identity, so that [`rotate`] copies.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.m == DMat3::IDENTITY
    }
}

/// How a camera is tilted from level: its pitch and roll (heading plays no part in being
/// upright). See the [module docs](self) for the convention.
///
/// # Examples
/// ```
/// use pnvs_core::upright::Tilt;
/// let t = Tilt::from_degrees(7.9, -2.1).unwrap();
/// let back = Tilt::from_up(t.up()).unwrap();
/// assert!((back.pitch_degrees() - 7.9).abs() < 1e-12 && (back.roll_degrees() + 2.1).abs() < 1e-12);
/// // Straightening takes the world's up, as the camera sees it, to the camera's Z.
/// assert!((t.leveling().apply(t.up()) - pnvs_core::DVec3::Z).length() < 1e-15);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tilt {
    pitch: f64,
    roll: f64,
}

impl Tilt {
    /// A level camera.
    pub const LEVEL: Self = Self {
        pitch: 0.0,
        roll: 0.0,
    };

    /// A camera pitched up by `pitch` and rolled by `roll` (radians).
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::OutOfRange`] for a pitch outside `[−π/2, π/2]`
    /// ([`Param::Pitch`]) or a roll outside `[−π, π]` ([`Param::Roll`]).
    pub fn new(pitch: f64, roll: f64) -> Result<Self, Error> {
        let pitch = error::finite(pitch, Param::Pitch)?;
        let roll = error::finite(roll, Param::Roll)?;
        if !(-math::FRAC_PI_2..=math::FRAC_PI_2).contains(&pitch) {
            return Err(Error::OutOfRange(Param::Pitch));
        }
        if !(-math::PI..=math::PI).contains(&roll) {
            return Err(Error::OutOfRange(Param::Roll));
        }
        Ok(Self { pitch, roll })
    }

    /// [`Tilt::new`] in degrees.
    ///
    /// # Errors
    /// As [`Tilt::new`].
    pub fn from_degrees(pitch: f64, roll: f64) -> Result<Self, Error> {
        Self::new(pitch.to_radians(), roll.to_radians())
    }

    /// The tilt of a camera that sees the world's up along `up` (any length).
    ///
    /// # Errors
    /// [`Error::NonFinite`] / [`Error::OutOfRange`] ([`Param::Direction`]) for a non-finite
    /// or zero vector.
    pub fn from_up(up: DVec3) -> Result<Self, Error> {
        let u = unit(up)?;
        let pitch = math::asin(u.y.clamp(-1.0, 1.0));
        // A camera looking straight up or down has no roll: the rest is heading.
        let roll = if math::hypot(u.x, u.z) > 1e-12 {
            math::atan2(-u.x, u.z)
        } else {
            0.0
        };
        Self::new(pitch, roll)
    }

    /// Pitch, radians (the camera's forward direction above the horizon).
    #[must_use]
    pub const fn pitch(self) -> f64 {
        self.pitch
    }

    /// Roll, radians.
    #[must_use]
    pub const fn roll(self) -> f64 {
        self.roll
    }

    /// Pitch, degrees.
    #[must_use]
    pub fn pitch_degrees(self) -> f64 {
        self.pitch.to_degrees()
    }

    /// Roll, degrees.
    #[must_use]
    pub fn roll_degrees(self) -> f64 {
        self.roll.to_degrees()
    }

    /// The world's up as the camera sees it (a unit vector in its frame).
    #[must_use]
    pub fn up(self) -> DVec3 {
        let (sp, cp) = math::sin_cos(self.pitch);
        let (sr, cr) = math::sin_cos(self.roll);
        DVec3::new(-cp * sr, sp, cp * cr)
    }

    /// The angle between the camera's Z and the world's up, radians in `[0, π]`.
    ///
    /// # Examples
    /// ```
    /// let t = pnvs_core::upright::Tilt::from_degrees(3.0, 4.0).unwrap();
    /// assert!((t.angle().to_degrees() - 4.998).abs() < 1e-3);
    /// ```
    #[must_use]
    pub fn angle(self) -> f64 {
        let u = self.up();
        math::atan2(math::hypot(u.x, u.y), u.z)
    }

    /// Whether the tilt is at most [`LEVEL`], so that straightening is left out.
    #[must_use]
    pub fn is_level(self) -> bool {
        self.angle() <= LEVEL
    }

    /// The tilt that also lifts the straightened panorama's horizon by `lift` radians at
    /// longitude `lon` (a person dragging the horizon there up by `lift`, to correct a
    /// straightening): the straightened panorama turned about the horizontal axis across that
    /// direction, expressed as the input's tilt.
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a non-finite `lon` ([`Param::Longitude`]) or `lift`
    /// ([`Param::Latitude`]), [`Error::OutOfRange`] ([`Param::Latitude`]) for a lift beyond
    /// ±π/2.
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::upright::Tilt;
    /// // A camera pitched up sees the horizon ahead below the image centre: lifting it there
    /// // by 2° is straightening a pitch of 2°.
    /// let t = Tilt::LEVEL.corrected(0.0, 2f64.to_radians()).unwrap();
    /// assert!((t.pitch_degrees() - 2.0).abs() < 1e-9 && t.roll_degrees().abs() < 1e-9);
    /// ```
    pub fn corrected(self, lon: f64, lift: f64) -> Result<Self, Error> {
        let lon = error::finite(lon, Param::Longitude)?;
        let lift = error::finite(lift, Param::Latitude)?;
        if math::abs(lift) > math::FRAC_PI_2 {
            return Err(Error::OutOfRange(Param::Latitude));
        }
        let (s, c) = math::sin_cos(lon);
        // The axis across the direction (sin lon, cos lon, 0): turning about it by `lift` takes
        // that direction towards Z.
        let turn = Rotation::about_axis(DVec3::new(c, -s, 0.0), lift)?;
        let level = self.leveling().then(&turn);
        Self::from_up(level.inverse().apply(DVec3::Z))
    }

    /// The smallest rotation that takes the world's up, as the camera sees it, to Z: the
    /// rotation [`rotate`] applies to straighten the panorama. It turns about a horizontal axis
    /// only, so the heading of the image centre stays where it was.
    #[must_use]
    pub fn leveling(self) -> Rotation {
        if self.pitch == 0.0 && self.roll == 0.0 {
            return Rotation::IDENTITY;
        }
        let u = self.up();
        let c = u.z;
        if c < -1.0 + 1e-12 {
            // Upside down: half a turn about X.
            return Rotation {
                m: DMat3::from_diagonal(DVec3::new(1.0, -1.0, -1.0)),
            };
        }
        // R = I + [a]× + [a]×² / (1 + c), a = u × Z: Rodrigues' formula without the division by
        // sin, exact at small tilts.
        let a = u.cross(DVec3::Z);
        let k = skew(a);
        Rotation {
            m: orthonormalized(DMat3::IDENTITY + k + k * k * (1.0 / (1.0 + c))),
        }
    }
}

/// Resamples the panorama `src` (`C × H × W`) into `dst` (`C × h × w`, any 2:1 size) as seen
/// by a camera turned by `rotation`: a direction `d` of `dst` shows what `src` shows at
/// `rotation⁻¹·d`, bilinear across the seam and across the poles. The identity copies (when
/// the sizes agree), so an untouched panorama stays bit for bit what it was.
///
/// `rotate(src, dst, &tilt.leveling())` straightens a panorama; the inverse rotation turns a
/// straightened one back.
///
/// # Errors
/// [`Error::Grid`] when either map is not a panorama, [`Error::Channels`] when the channel
/// counts differ.
///
/// # Examples
/// ```
/// use pnvs_core::{DVec3, FeatureMap, upright::{Rotation, rotate}};
/// // Half a turn about Z moves every column by W/2.
/// let (h, w) = (4, 8);
/// let src = FeatureMap::from_vec((0..h * w).map(|k| (k % w) as f32).collect(), 1, h, w).unwrap();
/// let mut dst = FeatureMap::zeros(1, h, w).unwrap();
/// let half = Rotation::about_axis(DVec3::Z, std::f64::consts::PI).unwrap();
/// rotate(src.view(), dst.view_mut(), &half).unwrap();
/// assert!((dst.as_slice()[0] - 4.0).abs() < 1e-4 && (dst.as_slice()[5] - 1.0).abs() < 1e-4);
/// ```
pub fn rotate(
    src: FeatureMapRef<'_>,
    mut dst: FeatureMapMut<'_>,
    rotation: &Rotation,
) -> Result<(), Error> {
    let Some(resampler) = Resampler::new(src, dst.reborrow(), rotation)? else {
        return Ok(());
    };
    let (w, h) = (dst.width(), dst.height());
    let mut row = vec![resampler.blank(); w];
    let out = dst.as_mut_slice();
    for j in 0..h {
        resampler.row(j, &mut row);
        for (c, plane) in src.as_slice().chunks_exact(src.plane_len()).enumerate() {
            let line = &mut out[c * w * h + j * w..c * w * h + (j + 1) * w];
            for (o, sample) in line.iter_mut().zip(&row) {
                *o = sample.of(plane);
            }
        }
    }
    Ok(())
}

/// Where each pixel of a rotated panorama reads the source: [`rotate`]'s geometry, shared with
/// its threaded form ([`crate::parallel::rotate`]) so that both give the same values.
pub(crate) struct Resampler {
    from: Equirect,
    to: Equirect,
    back: DMat3,
    columns: Vec<(f64, f64)>,
    source: (usize, usize),
}

impl Resampler {
    /// The checks of [`rotate`]; `None` when it was the identity and `dst` already holds the
    /// copy.
    pub(crate) fn new(
        src: FeatureMapRef<'_>,
        mut dst: FeatureMapMut<'_>,
        rotation: &Rotation,
    ) -> Result<Option<Self>, Error> {
        let from: Equirect = src.grid()?;
        let to: Equirect = dst.as_ref().grid()?;
        error::channels(Buffer::FeatureMap, dst.channels(), src.channels())?;
        if rotation.is_identity() && from == to {
            dst.as_mut_slice().copy_from_slice(src.as_slice());
            return Ok(None);
        }
        let columns = (0..dst.width())
            .map(|i| math::sin_cos(to.lon_of_u(i as f64 + 0.5)))
            .collect();
        Ok(Some(Self {
            from,
            to,
            back: rotation.m.transpose(),
            columns,
            source: (src.width(), src.height()),
        }))
    }

    /// A placeholder sample, to size a row's buffer.
    pub(crate) fn blank(&self) -> Bilinear {
        Bilinear::new(self.source.0, self.source.1, 0.5, 0.5)
    }

    /// The samples of output row `j` (`row` is one per column).
    pub(crate) fn row(&self, j: usize, row: &mut [Bilinear]) {
        // Where each column reads, a block of columns at a time in a loop of plain arithmetic
        // that the compiler vectorizes (most of the time goes to the two arc tangents), then
        // the samples.
        const BLOCK: usize = 64;
        let (st, ct) = math::sin_cos(self.to.lat_of_v(j as f64 + 0.5));
        let (sw, sh) = self.source;
        let (mut u, mut v) = ([0.0f64; BLOCK], [0.0f64; BLOCK]);
        for (samples, columns) in row.chunks_mut(BLOCK).zip(self.columns.chunks(BLOCK)) {
            for ((u, v), &(sp, cp)) in u.iter_mut().zip(v.iter_mut()).zip(columns) {
                let d = self.back * DVec3::new(ct * sp, ct * cp, st);
                // `d` is a unit vector, so the plain square root cannot overflow; the
                // branchless atan2 is within 2 ulp of libm's and the same on every target.
                let lon = math::atan2_branchless(d.x, d.y);
                let lat = math::atan2_branchless(d.z, math::sqrt(d.x * d.x + d.y * d.y));
                // `Bilinear::new` wraps the column.
                *u = self.from.u_of_lon_unwrapped(lon);
                *v = self.from.v_of_lat(lat);
            }
            for ((sample, &u), &v) in samples.iter_mut().zip(&u).zip(&v) {
                *sample = Bilinear::new(sw, sh, u, v);
            }
        }
    }
}

/// Settings of [`estimate`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UprightOptions {
    /// The largest tilt looked for, radians in `(0, π/3]`; the vertical is the one of the
    /// room's directions within it of Z. Default 30°, enough for pitch and roll of 20° each.
    pub max_tilt: f64,
    /// Rows of the grid the edges are found on; larger panoramas are area-averaged down to it,
    /// smaller ones are used as they are. Default 512 (0.35° per pixel).
    pub height: usize,
}

impl Default for UprightOptions {
    fn default() -> Self {
        Self {
            max_tilt: 30f64.to_radians(),
            height: 512,
        }
    }
}

/// What [`estimate`] found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UprightEstimate {
    /// The camera's tilt: the world's up is [`Tilt::up`].
    pub tilt: Tilt,
    /// The room's three directions in the camera frame: the two horizontal ones, then up.
    pub directions: [DVec3; 3],
    /// Straight edges found (before any is matched to a direction).
    pub lines: usize,
    /// Their length that agrees with one of the directions to within 1°, degrees of arc.
    pub support: f64,
    /// That length as a share of all the edges found, in `[0, 1]`.
    pub share: f64,
}

/// The edges' length (pixels of the working grid) that must agree with the room's directions
/// for an estimate: a few walls' worth of corners and door frames.
pub const MIN_EDGE_PIXELS: f64 = error::MIN_EDGE_PIXELS;

/// The share of all straight edges found that must agree with them. Rooms score 45–95 % (the
/// real bedroom fixture 45–54 %, synthetic rooms 85–95 %); noise 9 % at 512 rows (40 % at 64
/// rows, where its few edges are too short to pass [`MIN_EDGE_PIXELS`]).
pub const MIN_SHARE: f64 = error::MIN_SHARE;

/// Finds which way is up in `pano` (`C × H × W`; its channels are averaged, values finite,
/// any scale), from the straight edges it shows: see the [module docs](self).
///
/// # Errors
/// [`Error::Grid`] when `pano` is not a panorama; [`Error::NonFinite`] / [`Error::OutOfRange`]
/// for a `max_tilt` outside `(0, π/3]` ([`Param::MaxTilt`]) or a working height outside
/// `[8, 4096]` ([`Param::Resolution`]); [`Error::TooFewLines`] when the edges that agree with
/// three orthogonal directions are shorter than [`MIN_EDGE_PIXELS`] or less than [`MIN_SHARE`]
/// of all the edges found (a blank, blurred or natural scene, noise).
///
/// # Examples
/// ```
/// use pnvs_core::{Error, FeatureMap, upright::{UprightOptions, estimate}};
/// let blank = FeatureMap::zeros(3, 64, 128).unwrap();
/// let e = estimate(blank.view(), &UprightOptions::default()).unwrap_err();
/// assert!(matches!(e, Error::TooFewLines { pixels: 0, .. }));
/// ```
pub fn estimate(
    pano: FeatureMapRef<'_>,
    options: &UprightOptions,
) -> Result<UprightEstimate, Error> {
    pano.grid()?;
    let max_tilt = error::finite(options.max_tilt, Param::MaxTilt)?;
    if !(max_tilt > 0.0 && max_tilt <= math::PI / 3.0) {
        return Err(Error::OutOfRange(Param::MaxTilt));
    }
    if !(8..=4096).contains(&options.height) {
        return Err(Error::OutOfRange(Param::Resolution));
    }
    let gray = mean_channels(pano, options.height)?;
    let full = || frame_from(&blurred(&gray)?, max_tilt);
    // The first look only decides how to turn the panorama for the second, so it looks at half
    // the rows (a quarter of the work) where that leaves enough of them; a panorama whose edges
    // are too few there is looked at in full.
    let half = gray.height() / 2;
    let coarse = if half >= 128 {
        let mut small = FeatureMap::zeros(1, half, 2 * half)?;
        downsample_area(gray.view(), small.view_mut())?;
        frame_from(&blurred(&small)?, max_tilt).ok()
    } else {
        None
    };
    let Some(coarse) = coarse else {
        return second_look(&gray, &full()?);
    };
    // Half the rows can leave a room with few vertical edges too little to go on: a synthetic
    // room tilted 23° read 45° off at 256 rows, where the edges it kept agreed with the frame
    // it found by a share of 0.32 (0.6–0.8 where it is right). Such a look, or one whose
    // straightened panorama then shows no frame, is made again in full.
    if coarse.share < CONFIDENT_SHARE {
        let first = match full() {
            Ok(look) if look.share > coarse.share => look,
            _ => coarse,
        };
        return second_look(&gray, &first);
    }
    second_look(&gray, &coarse).or_else(|_| second_look(&gray, &full()?))
}

/// A first look at half the rows whose edges agree with its frame by less than this share is
/// made again at all the rows.
const CONFIDENT_SHARE: f64 = 0.5;

/// The estimate from a first look: once more, on the sharp panorama turned upright by the first
/// estimate (when it is more than a degree off). Near level, the edges that count are the ones
/// an upright camera sees (none of them pushed towards a pole, where they are left out), so a
/// tilted copy of a panorama gets the answer the panorama gets. The first look's blur is
/// against aliasing (see [`blurred`]); resampling smooths a turned panorama the same way, and a
/// level one's staircases only pull towards the Z it already has.
fn second_look(gray: &FeatureMap, first: &Look) -> Result<UprightEstimate, Error> {
    let tilt = Tilt::from_up(vertical_of(&first.frame))?;
    let near = SECOND_LOOK + 1f64.to_radians();
    if tilt.angle() <= SECOND_LOOK {
        return frame_from(gray, near)?.estimate(&Rotation::IDENTITY);
    }
    let turn = tilt.leveling();
    let mut level = FeatureMap::zeros(1, gray.height(), gray.width())?;
    #[cfg(feature = "rayon")]
    crate::parallel::rotate(gray.view(), level.view_mut(), &turn)?;
    #[cfg(not(feature = "rayon"))]
    rotate(gray.view(), level.view_mut(), &turn)?;
    let second = frame_from(&level, near)?.estimate(&turn.inverse())?;
    // A first look at half the rows can be degrees off a level panorama (a synthetic room read
    // 2°, and 0.22° after the second look at the copy turned by that): where the second look
    // finds it level after all, the panorama as it is, unresampled, has the sharper edges.
    if second.tilt.angle() <= SECOND_LOOK {
        if let Ok(third) = frame_from(gray, near) {
            return third.estimate(&Rotation::IDENTITY);
        }
    }
    Ok(second)
}

/// A first estimate above this tilt (radians, 1°) is checked on the straightened panorama.
const SECOND_LOOK: f64 = 1.0 * math::PI / 180.0;

/// The room's frame as one look at a gray panorama finds it.
struct Look {
    frame: DMat3,
    lines: usize,
    support: f64,
    share: f64,
}

impl Look {
    /// The estimate, with the frame turned by `back` into the caller's camera.
    fn estimate(&self, back: &Rotation) -> Result<UprightEstimate, Error> {
        let axes = [self.frame.x_axis, self.frame.y_axis, self.frame.z_axis].map(|a| back.apply(a));
        let k = nearest_z(&axes);
        let up = if axes[k].z < 0.0 { -axes[k] } else { axes[k] };
        Ok(UprightEstimate {
            tilt: Tilt::from_up(up)?,
            directions: [axes[(k + 1) % 3], axes[(k + 2) % 3], up],
            lines: self.lines,
            support: self.support,
            share: self.share,
        })
    }
}

/// Which of three axes lies nearest Z: the vertical (the fits keep the axes apart, but cannot
/// know which is which).
fn nearest_z(axes: &[DVec3; 3]) -> usize {
    (0..3)
        .max_by(|&a, &b| math::abs(axes[a].z).total_cmp(&math::abs(axes[b].z)))
        .unwrap_or(2)
}

/// The vertical of a frame, pointing up.
fn vertical_of(frame: &DMat3) -> DVec3 {
    let axes = [frame.x_axis, frame.y_axis, frame.z_axis];
    let up = axes[nearest_z(&axes)];
    if up.z < 0.0 { -up } else { up }
}

/// Edges, the searches and the fits on one gray panorama.
fn frame_from(gray: &FeatureMap, max_tilt: f64) -> Result<Look, Error> {
    let segments = segments(gray)?;
    let none = |pixels: f64, share: f64| Error::TooFewLines {
        pixels: pixels as u32,
        percent: (100.0 * share) as u32,
    };
    let Some(vertical) = search_vertical(&segments, max_tilt) else {
        return Err(none(0.0, 0.0));
    };
    let horizontal = search_heading(&segments, vertical);
    let frame = refine(&segments, frame_of(vertical, horizontal));
    let frame = refine_vertical(&segments, frame);
    let support = support(&segments, &frame, 1f64.to_radians()).to_degrees();
    let total: f64 = segments.iter().map(|s| s.length).sum::<f64>().to_degrees();
    let pixels = support / (180.0 / gray.height() as f64);
    let share = if total > 0.0 { support / total } else { 0.0 };
    if pixels < MIN_EDGE_PIXELS || share < MIN_SHARE {
        return Err(none(pixels, share));
    }
    Ok(Look {
        frame,
        lines: segments.len(),
        support,
        share,
    })
}

/// `gray` blurred by a 3 × 3 binomial kernel (σ ≈ 0.7 px, as LSD blurs before its gradients):
/// the staircase of an aliased edge (a render without antialiasing, an image enlarged by
/// repeating pixels) is made of runs along the pixel grid's rows and columns, and its columns
/// are lines through the poles that would pull the vertical to Z.
fn blurred(gray: &FeatureMap) -> Result<FeatureMap, Error> {
    let mut gray = gray.clone();
    let (h, w) = (gray.height(), gray.width());
    let src = gray.as_slice().to_vec();
    let mut across = vec![0.0f32; h * w];
    for j in 0..h {
        let row = &src[j * w..(j + 1) * w];
        for i in 0..w {
            let (l, r) = (row[(i + w - 1) % w], row[(i + 1) % w]);
            across[j * w + i] = 0.25 * l + 0.5 * row[i] + 0.25 * r;
        }
    }
    let out = gray.as_mut_slice();
    for j in 0..h {
        let (up, down) = (j.saturating_sub(1), (j + 1).min(h - 1));
        for i in 0..w {
            out[j * w + i] =
                0.25 * across[up * w + i] + 0.5 * across[j * w + i] + 0.25 * across[down * w + i];
        }
    }
    Ok(gray)
}

/// The mean of the channels at no more than `height` rows, non-finite values as 0.
fn mean_channels(pano: FeatureMapRef<'_>, height: usize) -> Result<FeatureMap, Error> {
    let (c, h, w) = (pano.channels(), pano.height(), pano.width());
    let mut gray = FeatureMap::zeros(1, h, w)?;
    let out = gray.as_mut_slice();
    let src = pano.as_slice();
    for k in 0..c {
        for (o, &x) in out.iter_mut().zip(&src[k * h * w..(k + 1) * h * w]) {
            *o += if x.is_finite() { x } else { 0.0 };
        }
    }
    let scale = 1.0 / c as f32;
    out.iter_mut().for_each(|x| *x *= scale);
    if h <= height {
        return Ok(gray);
    }
    let mut small = FeatureMap::zeros(1, height, 2 * height)?;
    downsample_area(gray.view(), small.view_mut())?;
    Ok(small)
}

/// A straight edge: the normal of its great circle and its length (radians of arc).
#[derive(Clone, Copy, Debug)]
struct Segment {
    normal: DVec3,
    length: f64,
}

/// Regions whose level lines agree within this angle (LSD's 22.5°).
const REGION_TOLERANCE: f64 = 22.5 * math::PI / 180.0;
/// Rows nearer a pole than this are left out: the grid's columns meet there, and the level
/// line's direction on the sphere is ill-defined.
const MAX_LATITUDE: f64 = 75.0 * math::PI / 180.0;

/// The Sobel gradients of a gray panorama's rows, and the normals of the great circles their
/// level lines run along ([`segments`]).
struct Gradients<'a> {
    pixels: &'a [f32],
    w: usize,
    h: usize,
    grid: Equirect,
    /// `(sin, cos)` of each column's longitude.
    columns: &'a [(f64, f64)],
    threshold: f64,
    du: f64,
    dv: f64,
}

impl Gradients<'_> {
    /// Row `j`'s gradient magnitudes (0 where not an edge pixel) and normals, into `magnitude`
    /// and `normal` (one row each); the first and last rows, and rows beyond
    /// [`MAX_LATITUDE`], stay 0.
    fn row(&self, j: usize, magnitude: &mut [f32], normal: &mut [[f32; 3]]) {
        let (w, h, p) = (self.w, self.h, self.pixels);
        let (threshold, du, dv) = (self.threshold, self.du, self.dv);
        if j == 0 || j + 1 >= h {
            return;
        }
        let lat = self.grid.lat_of_v(j as f64 + 0.5);
        if math::abs(lat) > MAX_LATITUDE {
            return;
        }
        let (st, ct) = math::sin_cos(lat);
        let (up, mid, down) = (
            &p[(j - 1) * w..j * w],
            &p[j * w..(j + 1) * w],
            &p[(j + 1) * w..(j + 2) * w],
        );
        for (i, &(sp, cp)) in self.columns.iter().enumerate() {
            // Neighbours across the seam.
            let (l, r) = (
                if i == 0 { w - 1 } else { i - 1 },
                if i + 1 == w { 0 } else { i + 1 },
            );
            let at = |row: &[f32], c: usize| f64::from(row[c]);
            // Sobel, / 8 so that a unit step per pixel reads 1.
            let gu = (at(up, r) + 2.0 * at(mid, r) + at(down, r)
                - at(up, l)
                - 2.0 * at(mid, l)
                - at(down, l))
                / 8.0;
            let gv = (at(down, l) + 2.0 * at(down, i) + at(down, r)
                - at(up, l)
                - 2.0 * at(up, i)
                - at(up, r))
                / 8.0;
            let m = math::sqrt(gu * gu + gv * gv);
            let d = DVec3::new(ct * sp, ct * cp, st);
            if m <= threshold {
                continue;
            }
            // The level line runs along (−gv, gu) in image coordinates; on the sphere that is
            // the tangent below, and the great circle through d along it has normal d × t.
            let d_du = DVec3::new(ct * cp, -ct * sp, 0.0) * du;
            let d_dv = DVec3::new(st * sp, st * cp, -ct) * dv;
            let t = d_du * -gv + d_dv * gu;
            let n = d.cross(t);
            let len = n.length();
            if len > 0.0 {
                let n = n / len;
                normal[i] = [n.x as f32, n.y as f32, n.z as f32];
                magnitude[i] = m as f32;
            }
        }
    }
}

/// The straight edges of a gray panorama.
fn segments(gray: &FeatureMap) -> Result<Vec<Segment>, Error> {
    let (h, w) = (gray.height(), gray.width());
    let p = gray.as_slice();
    let grid = gray.view().grid()?;
    // The image's contrast sets the gradient threshold, so any scale of values works: LSD's
    // quantization bound (2 levels of 255 over sin 22.5°), relative to the range.
    let (lo, hi) = p
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let range = f64::from(hi - lo);
    if range.is_nan() || range <= 0.0 {
        return Ok(Vec::new());
    }
    let threshold = range * 2.0 / 255.0 / math::sin_cos(REGION_TOLERANCE).0;
    let du = math::TAU / w as f64;
    let dv = math::PI / h as f64;
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|i| math::sin_cos(grid.lon_of_u(i as f64 + 0.5)))
        .collect();
    // Per pixel: gradient magnitude (0 where not an edge pixel), direction, normal.
    let mut magnitude = vec![0.0f32; h * w];
    // Normals in single precision: they only decide which pixels grow together (the fit uses
    // the pixels' directions, in double).
    let mut normal = vec![[0.0f32; 3]; h * w];
    let rows: Vec<(f64, f64)> = (0..h)
        .map(|j| math::sin_cos(grid.lat_of_v(j as f64 + 0.5)))
        .collect();
    let direction = |k: usize| {
        let ((st, ct), (sp, cp)) = (rows[k / w], columns[k % w]);
        DVec3::new(ct * sp, ct * cp, st)
    };
    let normal_at = |n: &[[f32; 3]], k: usize| {
        DVec3::new(f64::from(n[k][0]), f64::from(n[k][1]), f64::from(n[k][2]))
    };
    let gradients = Gradients {
        pixels: p,
        w,
        h,
        grid,
        columns: &columns,
        threshold,
        du,
        dv,
    };
    // Rows are independent: on threads with `rayon`, the same values.
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        magnitude
            .par_chunks_mut(w)
            .zip(normal.par_chunks_mut(w))
            .enumerate()
            .for_each(|(j, (m, n))| gradients.row(j, m, n));
    }
    #[cfg(not(feature = "rayon"))]
    for (j, (m, n)) in magnitude
        .chunks_mut(w)
        .zip(normal.chunks_mut(w))
        .enumerate()
    {
        gradients.row(j, m, n);
    }
    // Strongest first, in 1024 bins (LSD's pseudo-ordering), a stable order so the result is
    // deterministic.
    let top = magnitude.iter().fold(0.0f32, |a, &b| a.max(b));
    if top.is_nan() || top <= 0.0 {
        return Ok(Vec::new());
    }
    const BINS: usize = 1024;
    let bin = |m: f32| ((m / top) * (BINS - 1) as f32) as usize;
    let mut counts = vec![0usize; BINS + 1];
    for &m in &magnitude {
        if m > 0.0 {
            counts[BINS - 1 - bin(m) + 1] += 1;
        }
    }
    for b in 1..=BINS {
        counts[b] += counts[b - 1];
    }
    let mut order = vec![0u32; counts[BINS]];
    for (k, &m) in magnitude.iter().enumerate() {
        if m > 0.0 {
            let slot = &mut counts[BINS - 1 - bin(m)];
            order[*slot] = k as u32;
            *slot += 1;
        }
    }
    let cos_tol = math::sin_cos(REGION_TOLERANCE).1;
    let pixel = math::PI / h as f64;
    let mut used = vec![false; h * w];
    let mut region: Vec<u32> = Vec::new();
    let mut out = Vec::new();
    for &seed in &order {
        let seed = seed as usize;
        if used[seed] {
            continue;
        }
        used[seed] = true;
        region.clear();
        region.push(seed as u32);
        let mut sum = normal_at(&normal, seed);
        let mut mean = sum;
        let mut next = 0;
        while next < region.len() {
            let k = region[next] as usize;
            next += 1;
            let (i, j) = ((k % w) as isize, k / w);
            for dj in [-1isize, 0, 1] {
                let jj = j as isize + dj;
                if jj < 0 || jj >= h as isize {
                    continue;
                }
                for di in [-1isize, 0, 1] {
                    let q = jj as usize * w + (i + di).rem_euclid(w as isize) as usize;
                    if used[q] || magnitude[q] <= 0.0 {
                        continue;
                    }
                    let n = normal_at(&normal, q);
                    let c = n.dot(mean);
                    if math::abs(c) < cos_tol {
                        continue;
                    }
                    used[q] = true;
                    region.push(q as u32);
                    sum += if c < 0.0 { -n } else { n };
                    mean = normalized_or_zero(sum);
                }
            }
        }
        if region.len() < 8 {
            continue;
        }
        // The plane through the centre nearest the pixels, weighted by gradient: the smallest
        // eigenvector of Σ m·d·dᵀ. Its eigenvalues over Σ m are the spread across the great
        // circle (the edge's thickness²) and along it (its length² / 12).
        let mut scatter = DMat3::ZERO;
        let mut total = 0.0;
        for &k in &region {
            let (d, m) = (direction(k as usize), f64::from(magnitude[k as usize]));
            scatter += DMat3::from_cols(d * (m * d.x), d * (m * d.y), d * (m * d.z));
            total += m;
        }
        let (values, vectors) = symmetric_eigen(scatter * (1.0 / total));
        let thickness = math::sqrt(values[0].max(0.0));
        let length = math::sqrt(12.0 * values[1].max(0.0));
        // A straight edge: at least 10 pixels long, its pixels within a pixel and a half of
        // one great circle on average (a curve or a corner spreads wider).
        if length >= 10.0 * pixel && thickness <= 1.5 * pixel {
            out.push(Segment {
                normal: vectors[0],
                length,
            });
        }
    }
    Ok(out)
}

/// The weight of an edge whose great circle misses a direction by `r` (its normal's dot
/// product with it) under a window of half-width `c`: Tukey's biweight.
#[inline]
fn tukey(r: f64, c: f64) -> f64 {
    let x = r / c;
    if x * x >= 1.0 {
        0.0
    } else {
        let y = 1.0 - x * x;
        y * y
    }
}

/// The vertical: the direction within `max_tilt` of Z most edges point along, on a grid of
/// directions refined once (steps of 1.15° and 0.23° in the tangent plane at Z).
fn search_vertical(segments: &[Segment], max_tilt: f64) -> Option<DVec3> {
    if segments.is_empty() {
        return None;
    }
    let score = |v: DVec3, c: f64| -> f64 {
        segments
            .iter()
            .map(|s| s.length * tukey(s.normal.dot(v), c))
            .sum()
    };
    let reach = math::tan(max_tilt);
    let (mut cx, mut cy, mut half) = (0.0, 0.0, reach);
    let mut best = None;
    // The window is twice the step, and no narrower than the edges' own precision (~0.5°).
    for step in [0.02, 0.004] {
        let n = math::ceil(half / step) as i64;
        let mut top = (f64::NEG_INFINITY, cx, cy);
        for a in -n..=n {
            for b in -n..=n {
                let (x, y) = (cx + a as f64 * step, cy + b as f64 * step);
                if x * x + y * y > reach * reach {
                    continue;
                }
                let v = DVec3::new(x, y, 1.0).normalize();
                let s = score(v, (2.0 * step).max(0.009));
                if s > top.0 {
                    top = (s, x, y);
                }
            }
        }
        if top.0.is_nan() || top.0 <= 0.0 {
            return None;
        }
        (cx, cy, half) = (top.1, top.2, 2.0 * step);
        best = Some(DVec3::new(cx, cy, 1.0).normalize());
    }
    best
}

/// The heading of the horizontal pair, given the vertical: every 0.25° of a quarter turn.
fn search_heading(segments: &[Segment], up: DVec3) -> DVec3 {
    let (a, b) = horizontal_basis(up);
    let c = 1f64.to_radians();
    let mut best = (f64::NEG_INFINITY, a);
    for k in 0..360 {
        let (s, co) = math::sin_cos((k as f64 * 0.25).to_radians());
        let h1 = a * co + b * s;
        let h2 = up.cross(h1);
        let score: f64 = segments
            .iter()
            .map(|seg| {
                let w = tukey(seg.normal.dot(h1), c).max(tukey(seg.normal.dot(h2), c));
                seg.length * w
            })
            .sum();
        if score > best.0 {
            best = (score, h1);
        }
    }
    best.1
}

/// Two unit vectors that with `up` make a right-handed frame.
fn horizontal_basis(up: DVec3) -> (DVec3, DVec3) {
    let a = (DVec3::X - up * up.x).normalize();
    (a, up.cross(a))
}

/// The frame with columns `h1`, `up × h1`, `up`.
fn frame_of(up: DVec3, h1: DVec3) -> DMat3 {
    DMat3::from_cols(h1, up.cross(h1), up)
}

/// Gauss–Newton on the rotation: each edge belongs to the axis its normal is most orthogonal
/// to, and the residual is that dot product; Tukey weights in a window that narrows from 2° to
/// 0.75°.
fn refine(segments: &[Segment], mut frame: DMat3) -> DMat3 {
    for window in [2.0f64, 1.5, 1.0, 0.75, 0.75, 0.75, 0.75, 0.75] {
        let c = window.to_radians();
        let mut normal = DMat3::ZERO;
        let mut gradient = DVec3::ZERO;
        for s in segments {
            let m = frame.transpose() * s.normal;
            let r = [m.x, m.y, m.z];
            let k = (0..3)
                .min_by(|&a, &b| math::abs(r[a]).total_cmp(&math::abs(r[b])))
                .unwrap_or(0);
            let w = s.length * tukey(r[k], c);
            if w <= 0.0 {
                continue;
            }
            // d/dω of n·(R(I + [ω]×)e_k) = (e_k × m)·ω.
            let e = [DVec3::X, DVec3::Y, DVec3::Z][k];
            let jac = e.cross(m);
            normal += DMat3::from_cols(jac * (w * jac.x), jac * (w * jac.y), jac * (w * jac.z));
            gradient += jac * (w * r[k]);
        }
        if normal.determinant().abs() < 1e-18 {
            break;
        }
        let omega = -(normal.inverse() * gradient);
        let angle = omega.length();
        if !(angle.is_finite()) || angle > 0.2 {
            break;
        }
        if angle > 0.0 {
            let k = skew(omega / angle);
            let (s, co) = math::sin_cos(angle);
            let step = DMat3::IDENTITY + k * s + k * k * (1.0 - co);
            frame = orthonormalized(frame * step);
        }
    }
    frame
}

/// The vertical again from the edges along it alone, in a window that narrows from 3° to
/// 1.5°.
///
/// The joint fit lets the horizontal edges tilt the vertical too, and in a real photo they are
/// the ones a stitcher bends: ceiling and floor lines span the rows where its seams run. On the
/// real bedroom fixture they put up 0.7° away from where its door frames, wardrobe and wall
/// corners stand, and from HorizonNet's own alignment of it; the vertical edges alone agree with
/// both to 0.1°.
fn refine_vertical(segments: &[Segment], frame: DMat3) -> DMat3 {
    let axes = [frame.x_axis, frame.y_axis, frame.z_axis];
    let k = nearest_z(&axes);
    // Which edges are vertical: those nearer this axis than the other two.
    let vertical: Vec<Segment> = segments
        .iter()
        .filter(|s| {
            let r = frame.transpose() * s.normal;
            let r = [r.x, r.y, r.z];
            (0..3).all(|j| j == k || math::abs(r[j]) >= math::abs(r[k]))
        })
        .copied()
        .collect();
    // The strongest vertical within 2.5° of the joint fit's, on a grid of 0.1°: the edges of a
    // real room can disagree by a degree, and a local fit would keep whichever cluster it
    // started nearest.
    let (a, b) = horizontal_basis(axes[k]);
    let step = 0.1f64.to_radians();
    let mut best = (f64::NEG_INFINITY, axes[k]);
    for i in -25i32..=25 {
        for j in -25i32..=25 {
            let v = (axes[k] + a * (f64::from(i) * step) + b * (f64::from(j) * step)).normalize();
            let score: f64 = vertical
                .iter()
                .map(|s| s.length * tukey(s.normal.dot(v), 1f64.to_radians()))
                .sum();
            if score > best.0 {
                best = (score, v);
            }
        }
    }
    let mut up = best.1;
    for window in [1.5f64, 1.5, 1.5, 1.5] {
        let c = window.to_radians();
        let mut m = DMat3::ZERO;
        let mut lines = 0;
        for s in &vertical {
            let w = s.length * tukey(s.normal.dot(up), c);
            if w > 0.0 {
                let n = s.normal;
                m += DMat3::from_cols(n * (w * n.x), n * (w * n.y), n * (w * n.z));
                lines += 1;
            }
        }
        // Two edges pin a direction; fewer leave the joint fit's.
        if lines < 2 {
            break;
        }
        let (_, v) = symmetric_eigen(m);
        let v = if v[0].dot(up) < 0.0 { -v[0] } else { v[0] };
        // Within the window it started from, or the fit has left the edges it was given.
        if v.dot(up).is_nan() || v.dot(up) < math::sin_cos(c).1 {
            break;
        }
        up = v;
    }
    let h1 = (axes[(k + 1) % 3] - up * up.dot(axes[(k + 1) % 3])).normalize();
    frame_of(up, h1)
}

/// Length of the edges within `window` of one of `frame`'s axes.
fn support(segments: &[Segment], frame: &DMat3, window: f64) -> f64 {
    let limit = math::sin_cos(window).0;
    segments
        .iter()
        .filter(|s| {
            let m = frame.transpose() * s.normal;
            math::abs(m.x).min(math::abs(m.y)).min(math::abs(m.z)) <= limit
        })
        .map(|s| s.length)
        .sum()
}

/// `v.normalize_or_zero()` with [`math::sqrt`]: the same bits, but glam takes `libm`'s square
/// root, which in WebAssembly is a loop of integer steps instead of the instruction, and this is
/// called for every edge pixel.
#[inline]
fn normalized_or_zero(v: DVec3) -> DVec3 {
    let rcp = 1.0 / math::sqrt(v.dot(v));
    if rcp.is_finite() && rcp > 0.0 {
        v * rcp
    } else {
        DVec3::ZERO
    }
}

/// The unit vector along `v`.
fn unit(v: DVec3) -> Result<DVec3, Error> {
    if !v.is_finite() {
        return Err(Error::NonFinite(Param::Direction));
    }
    let len = v.length();
    if len.is_nan() || len <= 0.0 || !len.is_finite() {
        return Err(Error::OutOfRange(Param::Direction));
    }
    Ok(v / len)
}

/// The matrix of `v ×`.
fn skew(v: DVec3) -> DMat3 {
    DMat3::from_cols(
        DVec3::new(0.0, v.z, -v.y),
        DVec3::new(-v.z, 0.0, v.x),
        DVec3::new(v.y, -v.x, 0.0),
    )
}

/// The nearest rotation to a nearly orthonormal `m` (Gram–Schmidt on its columns), so that
/// products of many rotations stay rotations.
fn orthonormalized(m: DMat3) -> DMat3 {
    let x = m.x_axis.normalize();
    let y = (m.y_axis - x * x.dot(m.y_axis)).normalize();
    DMat3::from_cols(x, y, x.cross(y))
}

/// Eigenvalues (ascending) and unit eigenvectors of a symmetric 3 × 3 matrix, by cyclic
/// Jacobi rotations: a fixed number of sweeps, so the result is the same on every target.
fn symmetric_eigen(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    let mut a = m.to_cols_array_2d();
    let mut v = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    for _ in 0..12 {
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            let apq = a[p][q];
            if math::abs(apq) < 1e-300 {
                continue;
            }
            let theta = (a[q][q] - a[p][p]) / (2.0 * apq);
            let t = theta.signum() / (math::abs(theta) + math::sqrt(theta * theta + 1.0));
            let c = 1.0 / math::sqrt(t * t + 1.0);
            let s = t * c;
            for row in &mut a {
                let (akp, akq) = (row[p], row[q]);
                row[p] = c * akp - s * akq;
                row[q] = s * akp + c * akq;
            }
            let (rp, rq) = (a[p], a[q]);
            a[p] = core::array::from_fn(|k| c * rp[k] - s * rq[k]);
            a[q] = core::array::from_fn(|k| s * rp[k] + c * rq[k]);
            for row in &mut v {
                let (vp, vq) = (row[p], row[q]);
                row[p] = c * vp - s * vq;
                row[q] = s * vp + c * vq;
            }
        }
    }
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&x, &y| a[x][x].total_cmp(&a[y][y]));
    let values = idx.map(|k| a[k][k]);
    let vectors = idx.map(|k| DVec3::new(v[0][k], v[1][k], v[2][k]).normalize_or_zero());
    (values, vectors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_finds_a_known_spectrum() {
        let r = Rotation::about_axis(DVec3::new(0.3, -0.5, 0.8), 0.9)
            .unwrap()
            .m;
        let m = r * DMat3::from_diagonal(DVec3::new(3.0, 0.5, 1.25)) * r.transpose();
        let (values, vectors) = symmetric_eigen(m);
        assert!((values[0] - 0.5).abs() < 1e-12 && (values[2] - 3.0).abs() < 1e-12);
        assert!(vectors[0].dot(r.y_axis).abs() > 1.0 - 1e-12);
    }
}
