//! The free floor: where, in each column, the floor seen from the camera ends because something
//! stands on it, and the depth prior that follows from it.
//!
//! The floor plane is known exactly from the camera height, so the row where a column's visible
//! floor ends gives the distance of whatever stands there: `h / tan(−θ)` at that row's latitude
//! `θ`. Most furniture above its foot is upright, so the prior puts an upright face at that
//! distance above the contact, up to the horizon, wherever it is nearer than the room. A
//! kitchen counter, a bed or a wardrobe then starts in front of the wall instead of on it; the
//! depth network that reads this prior beside the room's layout depth decides from the image
//! where each object ends (the training code computes the same: `train/pnvs_train/nets.py`,
//! `free_floor_rows` and `free_floor_depth`).

use crate::buffers::{FeatureMapMut, FeatureMapRef};
use crate::error::{self, Buffer, Error};
use crate::math;
use crate::room::CameraHeight;

/// Columns with fewer rows of free floor than this keep the room's depth: the object's foot is
/// below the image, and a contact that close to the nadir would put it under the camera.
pub const MIN_FLOOR_ROWS: f32 = 0.5;

/// Where each column's free floor ends, in continuous image rows (`v`; the floor lies below),
/// from a free-floor mask in `[0, 1]` (floor 1): `H` less the mask's sum over the lower half.
///
/// The mask is a step per column, so its sum is the step's height to a fraction of a row,
/// without a threshold. Values that are not finite count as 0.
///
/// # Errors
/// [`Error::Channels`] for a mask with more than one channel, [`Error::BufferLength`] when `out`
/// does not hold one value per column.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// // 8 rows: the floor is seen in the bottom 3 rows of column 0, in none of column 1.
/// let mut mask = FeatureMap::zeros(1, 8, 2).unwrap();
/// for j in 5..8 {
///     mask.as_mut_slice()[j * 2] = 1.0;
/// }
/// let mut rows = [0.0f32; 2];
/// pnvs_core::free_floor::rows(mask.view(), &mut rows).unwrap();
/// assert_eq!(rows, [5.0, 8.0]);
/// ```
pub fn rows(mask: FeatureMapRef<'_>, out: &mut [f32]) -> Result<(), Error> {
    error::channels(Buffer::FreeFloorMask, mask.channels(), 1)?;
    let (h, w) = (mask.height(), mask.width());
    error::length(Buffer::FreeFloorRows, out.len(), w)?;
    let data = mask.as_slice();
    for (i, row) in out.iter_mut().enumerate() {
        let mut sum = 0.0f32;
        for j in h / 2..h {
            let m = data[j * w + i];
            if m.is_finite() {
                sum += m.clamp(0.0, 1.0);
            }
        }
        *row = h as f32 - sum;
    }
    Ok(())
}

/// Turns a layout depth map into the free-floor depth, in place: in each column whose free floor
/// ends at `rows[i]` (from [`rows`]) below the horizon, every pixel above that row and below
/// the horizon takes the distance of an upright face standing there,
/// `h / tan(−θ_row) / cos θ`, where it is nearer than the room.
///
/// Columns with fewer than [`MIN_FLOOR_ROWS`] rows of free floor, or whose row is not finite,
/// keep the room's depth; readings that are not a number are left alone.
///
/// # Errors
/// [`Error::Channels`] for more than one channel, [`Error::BufferLength`] when `rows` does not
/// hold one value per column, [`Error::Grid`] for a map that is not `W = 2H`.
///
/// # Examples
/// ```
/// use pnvs_core::{CameraHeight, FeatureMap};
/// // A room 4 m away everywhere, 16 × 32; in column 0 the free floor ends at row 12, whose
/// // latitude is −π/4: something stands 1.5 m away for a camera 1.5 m above the floor.
/// let mut depth = FeatureMap::from_vec(vec![4.0; 16 * 32], 1, 16, 32).unwrap();
/// let mut rows = [16.0f32; 32];
/// rows[0] = 12.0;
/// let h = CameraHeight::new(1.5).unwrap();
/// pnvs_core::free_floor::depth(depth.view_mut(), &rows, h).unwrap();
/// let d = depth.as_slice();
/// let lat = (0.5f64 - 8.5 / 16.0) * std::f64::consts::PI; // row 8, just below the horizon
/// assert!((d[8 * 32] as f64 - 1.5 / lat.cos()).abs() < 1e-5);
/// assert_eq!(d[7 * 32], 4.0); // above the horizon: the room
/// assert_eq!(d[13 * 32], 4.0); // the floor itself
/// assert_eq!(d[8 * 32 + 1], 4.0); // no free floor seen in column 1
/// ```
pub fn depth(
    mut depth: FeatureMapMut<'_>,
    rows: &[f32],
    camera_height: CameraHeight,
) -> Result<(), Error> {
    error::channels(Buffer::LayoutDepth, depth.channels(), 1)?;
    let grid = depth.grid()?;
    let (h, w) = (depth.height(), depth.width());
    error::length(Buffer::FreeFloorRows, rows.len(), w)?;
    let camera = camera_height.get();
    let data = depth.as_mut_slice();
    for (i, &row) in rows.iter().enumerate() {
        if !row.is_finite() || (h as f32 - row) < MIN_FLOOR_ROWS {
            continue;
        }
        let lat_row = grid.lat_of_v(f64::from(row));
        if lat_row >= -1e-3 {
            continue;
        }
        let rho = camera / math::tan(-lat_row).max(1e-3);
        for j in h / 2..h {
            let v = j as f64 + 0.5;
            if v >= f64::from(row) || v <= h as f64 / 2.0 {
                continue;
            }
            let face = (rho / math::sin_cos(grid.lat_of_v(v)).1.max(1e-3)) as f32;
            let d = &mut data[j * w + i];
            // A reading that is not a number stays one (`f32::min` would replace it).
            if face < *d {
                *d = face;
            }
        }
    }
    Ok(())
}

#[cfg(all(test, feature = "alloc"))]
mod tests {
    use super::*;
    use crate::FeatureMap;
    use alloc::vec;

    #[test]
    fn bad_shapes_are_errors() {
        let mask = FeatureMap::zeros(2, 4, 8).unwrap();
        assert_eq!(
            rows(mask.view(), &mut [0.0; 8]),
            Err(Error::Channels {
                buffer: Buffer::FreeFloorMask,
                expected: 1,
                actual: 2
            })
        );
        let mask = FeatureMap::zeros(1, 4, 8).unwrap();
        assert_eq!(
            rows(mask.view(), &mut [0.0; 7]),
            Err(Error::BufferLength {
                buffer: Buffer::FreeFloorRows,
                expected: 8,
                actual: 7
            })
        );
        let h = CameraHeight::new(1.5).unwrap();
        let mut square = FeatureMap::zeros(1, 4, 4).unwrap();
        assert!(matches!(
            depth(square.view_mut(), &[4.0; 4], h),
            Err(Error::Grid { .. })
        ));
        let mut map = FeatureMap::zeros(1, 4, 8).unwrap();
        assert!(matches!(
            depth(map.view_mut(), &[4.0; 9], h),
            Err(Error::BufferLength {
                buffer: Buffer::FreeFloorRows,
                ..
            })
        ));
    }

    #[test]
    fn odd_rows_and_readings_keep_the_room() {
        let h = CameraHeight::new(1.5).unwrap();
        let mut map = FeatureMap::from_vec(vec![4.0; 16 * 32], 1, 16, 32).unwrap();
        map.as_mut_slice()[9 * 32 + 4] = f32::NAN;
        let mut r = [16.0f32; 32];
        // Not finite, above the horizon, beyond the image, a sliver of floor, and a real one.
        r[..5].copy_from_slice(&[f32::NAN, f32::INFINITY, 4.0, 40.0, 12.0]);
        r[5] = 15.8;
        depth(map.view_mut(), &r, h).unwrap();
        let d = map.as_slice();
        for i in [0, 1, 2, 3, 5, 6] {
            assert!((0..16).all(|j| d[j * 32 + i] == 4.0), "column {i}");
        }
        assert!(d[9 * 32 + 4].is_nan());
        assert!(d[10 * 32 + 4] < 4.0 && d[12 * 32 + 4] == 4.0);
    }
}
