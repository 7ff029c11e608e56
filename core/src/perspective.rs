//! Perspective views of a panorama: what a pinhole camera at the panorama's centre sees, for
//! video frames and previews.

use glam::DVec3;

use crate::buffers::{FeatureMapMut, FeatureMapRef};
use crate::coords::Equirect;
use crate::error::{self, Buffer, Error, Param};
use crate::math;
use crate::resample::Bilinear;

/// A pinhole camera at the panorama's centre, checked by [`Pinhole::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pinhole {
    yaw: f64,
    pitch: f64,
    fov_y: f64,
}

impl Pinhole {
    /// A camera looking at `yaw` (radians; 0 along +Y, π/2 along +X: the panorama's longitude)
    /// and `pitch` (radians, up positive), with a vertical field of view `fov_y` (radians).
    ///
    /// # Errors
    /// [`Error::NonFinite`] for a yaw, pitch or field of view that is not finite;
    /// [`Error::OutOfRange`] for a pitch outside `[−π/2, π/2]` ([`Param::Latitude`]) or a field
    /// of view outside `(0, π)` ([`Param::FieldOfView`]).
    ///
    /// # Examples
    /// ```
    /// use pnvs_core::{Error, Param, perspective::Pinhole};
    /// assert!(Pinhole::new(0.3, -0.2, 1.2).is_ok());
    /// assert_eq!(Pinhole::new(0.0, 2.0, 1.2), Err(Error::OutOfRange(Param::Latitude)));
    /// assert_eq!(Pinhole::new(0.0, 0.0, 3.2), Err(Error::OutOfRange(Param::FieldOfView)));
    /// assert_eq!(Pinhole::new(f64::NAN, 0.0, 1.0), Err(Error::NonFinite(Param::Longitude)));
    /// ```
    pub fn new(yaw: f64, pitch: f64, fov_y: f64) -> Result<Self, Error> {
        let yaw = error::finite(yaw, Param::Longitude)?;
        let pitch = error::finite(pitch, Param::Latitude)?;
        let fov_y = error::finite(fov_y, Param::FieldOfView)?;
        if !(-core::f64::consts::FRAC_PI_2..=core::f64::consts::FRAC_PI_2).contains(&pitch) {
            return Err(Error::OutOfRange(Param::Latitude));
        }
        if !(fov_y > 0.0 && fov_y < core::f64::consts::PI) {
            return Err(Error::OutOfRange(Param::FieldOfView));
        }
        Ok(Self { yaw, pitch, fov_y })
    }

    /// The direction through image point `(x, y)` (continuous coordinates, `y` down) of a
    /// `width × height` image, in the panorama's camera frame (X right, Y forward, Z up).
    #[must_use]
    pub fn ray(&self, x: f64, y: f64, width: usize, height: usize) -> DVec3 {
        let (sy, cy) = math::sin_cos(self.yaw);
        let (sp, cp) = math::sin_cos(self.pitch);
        let forward = DVec3::new(sy * cp, cy * cp, sp);
        let right = DVec3::new(cy, -sy, 0.0);
        let up = right.cross(forward);
        let half = math::tan(self.fov_y / 2.0);
        let aspect = width as f64 / height as f64;
        let nx = (2.0 * x / width as f64 - 1.0) * half * aspect;
        let ny = (1.0 - 2.0 * y / height as f64) * half;
        forward + right * nx + up * ny
    }
}

/// Renders what `camera` sees of the panorama `pano` (`C × H × W`, `W = 2H`) into `out`
/// (`C × h × w`, any size): each pixel centre's ray, bilinear in the panorama (across the seam
/// and across the poles).
///
/// # Errors
/// [`Error::Grid`] when `pano` is not a panorama, [`Error::Channels`] when `out` has another
/// channel count.
///
/// # Examples
/// ```
/// use pnvs_core::{FeatureMap, perspective::{Pinhole, render}};
/// // A panorama whose value is its column index: looking along +Y, the middle of the view is
/// // at u = W/2, halfway between the centres of columns 63 and 64; looking along +X (yaw
/// // π/2), at u = 3W/4.
/// let (h, w) = (64, 128);
/// let pano = FeatureMap::from_vec((0..h * w).map(|k| (k % w) as f32).collect(), 1, h, w).unwrap();
/// let mut out = FeatureMap::zeros(1, 9, 17).unwrap();
/// render(pano.view(), out.view_mut(), Pinhole::new(0.0, 0.0, 1.5).unwrap()).unwrap();
/// assert!((out.as_slice()[4 * 17 + 8] - 63.5).abs() < 1e-4);
/// render(pano.view(), out.view_mut(), Pinhole::new(std::f64::consts::FRAC_PI_2, 0.0, 1.5).unwrap()).unwrap();
/// assert!((out.as_slice()[4 * 17 + 8] - 95.5).abs() < 1e-4);
/// ```
pub fn render(
    pano: FeatureMapRef<'_>,
    mut out: FeatureMapMut<'_>,
    camera: Pinhole,
) -> Result<(), Error> {
    let grid: Equirect = pano.grid()?;
    error::channels(Buffer::FeatureMap, out.channels(), pano.channels())?;
    let (ph, pw) = (pano.height(), pano.width());
    let (h, w) = (out.height(), out.width());
    let (src_plane, dst_plane) = (ph * pw, h * w);
    let src = pano.as_slice();
    let dst = out.as_mut_slice();
    for y_out in 0..h {
        for x_out in 0..w {
            let d = camera.ray(x_out as f64 + 0.5, y_out as f64 + 0.5, w, h);
            let lon = math::atan2(d.x, d.y);
            let lat = math::atan2(d.z, math::hypot(d.x, d.y));
            let sample = Bilinear::new(pw, ph, grid.u_of_lon(lon), grid.v_of_lat(lat));
            for c in 0..pano.channels() {
                let s = &src[c * src_plane..(c + 1) * src_plane];
                dst[c * dst_plane + y_out * w + x_out] = sample.of(s);
            }
        }
    }
    Ok(())
}
