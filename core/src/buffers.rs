//! Feature maps: `C × H × W` grids of `f32`, channel-major (CHW), rows top to bottom.
//!
//! Element `(c, j, i)` (channel, row, column) is at index `(c·H + j)·W + i`. One owned type
//! ([`FeatureMap`], with the `alloc` feature) and two borrowed views, so an embedder can hand the
//! core its own memory.

use crate::coords::Equirect;
#[cfg(feature = "alloc")]
use crate::error::LimitExceeded;
use crate::error::{self, Buffer, Error};

/// The number of elements of a `channels × height × width` map, with checked arithmetic.
fn element_count(channels: usize, height: usize, width: usize) -> Result<usize, Error> {
    channels
        .checked_mul(height)
        .and_then(|n| n.checked_mul(width))
        .ok_or(Error::ShapeOverflow)
}

/// The index range of plane `c` of planes of `n` elements, `None` when it overflows `usize`
/// (then it is past the end of any buffer).
fn plane_range(c: usize, n: usize) -> Option<core::ops::Range<usize>> {
    let start = c.checked_mul(n)?;
    Some(start..start.checked_add(n)?)
}

fn check_shape(len: usize, channels: usize, height: usize, width: usize) -> Result<(), Error> {
    if channels == 0 || height == 0 || width == 0 {
        return Err(Error::EmptyShape);
    }
    let expected = element_count(channels, height, width)?;
    error::length(Buffer::FeatureMap, len, expected)
}

macro_rules! shape_accessors {
    () => {
        /// The `H·W` values of channel `c`, or `None` when `c ≥ C`.
        ///
        /// # Examples
        /// ```
        /// let data = [1.0f32, 1.0, 2.0, 2.0];
        /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 2, 1, 2).unwrap();
        /// assert_eq!(map.channel(1), Some(&[2.0, 2.0][..]));
        /// assert_eq!(map.channel(2), None);
        /// ```
        #[must_use]
        pub fn channel(&self, c: usize) -> Option<&[f32]> {
            self.data.get(plane_range(c, self.plane_len())?)
        }

        /// Number of channels `C`.
        ///
        /// # Examples
        /// ```
        /// let data = [0.0f32; 2 * 3 * 6];
        /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 2, 3, 6).unwrap();
        /// assert_eq!(map.channels(), 2);
        /// ```
        #[must_use]
        pub const fn channels(&self) -> usize {
            self.channels
        }

        /// Number of rows `H`.
        ///
        /// # Examples
        /// ```
        /// let data = [0.0f32; 2 * 3 * 6];
        /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 2, 3, 6).unwrap();
        /// assert_eq!(map.height(), 3);
        /// ```
        #[must_use]
        pub const fn height(&self) -> usize {
            self.height
        }

        /// Number of columns `W`.
        ///
        /// # Examples
        /// ```
        /// let data = [0.0f32; 2 * 3 * 6];
        /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 2, 3, 6).unwrap();
        /// assert_eq!(map.width(), 6);
        /// ```
        #[must_use]
        pub const fn width(&self) -> usize {
            self.width
        }

        /// Number of pixels per channel, `H·W`.
        ///
        /// # Examples
        /// ```
        /// let data = [0.0f32; 2 * 3 * 6];
        /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 2, 3, 6).unwrap();
        /// assert_eq!(map.plane_len(), 18);
        /// ```
        #[must_use]
        pub const fn plane_len(&self) -> usize {
            self.height * self.width
        }

        /// The equirectangular grid of this map.
        ///
        /// # Errors
        /// [`Error::Grid`] when the map is not `W = 2H` or exceeds the grid limits.
        ///
        /// # Examples
        /// ```
        /// let data = [0.0f32; 4 * 8];
        /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 1, 4, 8).unwrap();
        /// assert_eq!(map.grid().unwrap().width(), 8);
        /// let square = [0.0f32; 16];
        /// assert!(pnvs_core::FeatureMapRef::from_slice(&square, 1, 4, 4).unwrap().grid().is_err());
        /// ```
        pub fn grid(&self) -> Result<Equirect, Error> {
            let (Ok(w), Ok(h)) = (u32::try_from(self.width), u32::try_from(self.height)) else {
                // usize is at most 64 bits on every target Rust supports.
                return Err(Error::Grid {
                    width: self.width as u64,
                    height: self.height as u64,
                });
            };
            Equirect::new(w, h)
        }
    };
}

/// A borrowed read-only `C × H × W` feature map (CHW, row-major).
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMapRef;
/// let data = [0.0f32; 2 * 4 * 8];
/// let map = FeatureMapRef::from_slice(&data, 2, 4, 8).unwrap();
/// assert_eq!(map.channel(1).unwrap().len(), 32);
/// assert!(FeatureMapRef::from_slice(&data, 3, 4, 8).is_err());
/// ```
#[derive(Clone, Copy, Debug)]
pub struct FeatureMapRef<'a> {
    data: &'a [f32],
    channels: usize,
    height: usize,
    width: usize,
}

impl<'a> FeatureMapRef<'a> {
    /// Wraps `data` as a `channels × height × width` map.
    ///
    /// # Errors
    /// [`Error::EmptyShape`] for a zero dimension, [`Error::ShapeOverflow`] when the element count
    /// overflows, [`Error::BufferLength`] when `data.len()` differs from it.
    ///
    /// # Examples
    /// ```
    /// let data = [0.0f32; 6];
    /// assert!(pnvs_core::FeatureMapRef::from_slice(&data, 1, 2, 3).is_ok());
    /// assert!(pnvs_core::FeatureMapRef::from_slice(&data, 1, 2, 4).is_err());
    /// ```
    pub fn from_slice(
        data: &'a [f32],
        channels: usize,
        height: usize,
        width: usize,
    ) -> Result<Self, Error> {
        check_shape(data.len(), channels, height, width)?;
        Ok(Self {
            data,
            channels,
            height,
            width,
        })
    }

    /// All elements, CHW.
    ///
    /// # Examples
    /// ```
    /// let data = [3.0f32; 2];
    /// let map = pnvs_core::FeatureMapRef::from_slice(&data, 1, 1, 2).unwrap();
    /// assert_eq!(map.as_slice(), &[3.0, 3.0]);
    /// ```
    #[must_use]
    pub const fn as_slice(&self) -> &'a [f32] {
        self.data
    }

    /// The `H·W` values of channel `c` (borrowed for the map's lifetime), or `None` when `c ≥ C`.
    ///
    /// # Examples
    /// ```
    /// let data = [1.0f32, 2.0];
    /// let plane = pnvs_core::FeatureMapRef::from_slice(&data, 2, 1, 1).unwrap().plane(1).unwrap();
    /// assert_eq!(plane, &[2.0]);
    /// ```
    #[must_use]
    pub fn plane(&self, c: usize) -> Option<&'a [f32]> {
        self.data.get(plane_range(c, self.plane_len())?)
    }

    shape_accessors!();
}

/// A borrowed mutable `C × H × W` feature map (CHW, row-major).
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMapMut;
/// let mut data = [0.0f32; 4 * 8];
/// let mut map = FeatureMapMut::from_slice(&mut data, 1, 4, 8).unwrap();
/// map.as_mut_slice()[3] = 1.0;
/// assert_eq!(data[3], 1.0);
/// ```
#[derive(Debug)]
pub struct FeatureMapMut<'a> {
    data: &'a mut [f32],
    channels: usize,
    height: usize,
    width: usize,
}

impl<'a> FeatureMapMut<'a> {
    /// Wraps `data` as a mutable `channels × height × width` map.
    ///
    /// # Errors
    /// As [`FeatureMapRef::from_slice`].
    ///
    /// # Examples
    /// ```
    /// let mut data = [0.0f32; 6];
    /// assert!(pnvs_core::FeatureMapMut::from_slice(&mut data, 2, 1, 3).is_ok());
    /// assert!(pnvs_core::FeatureMapMut::from_slice(&mut data, 0, 1, 3).is_err());
    /// ```
    pub fn from_slice(
        data: &'a mut [f32],
        channels: usize,
        height: usize,
        width: usize,
    ) -> Result<Self, Error> {
        check_shape(data.len(), channels, height, width)?;
        Ok(Self {
            data,
            channels,
            height,
            width,
        })
    }

    /// All elements, CHW.
    ///
    /// # Examples
    /// ```
    /// let mut data = [1.0f32; 2];
    /// let map = pnvs_core::FeatureMapMut::from_slice(&mut data, 1, 1, 2).unwrap();
    /// assert_eq!(map.as_slice(), &[1.0, 1.0]);
    /// ```
    #[must_use]
    pub fn as_slice(&self) -> &[f32] {
        self.data
    }

    /// All elements, CHW, mutable.
    ///
    /// # Examples
    /// ```
    /// let mut data = [1.0f32; 2];
    /// let mut map = pnvs_core::FeatureMapMut::from_slice(&mut data, 1, 1, 2).unwrap();
    /// map.as_mut_slice()[1] = 5.0;
    /// assert_eq!(data, [1.0, 5.0]);
    /// ```
    #[must_use]
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        self.data
    }

    /// The `H·W` values of channel `c`, mutable, or `None` when `c ≥ C`.
    ///
    /// # Examples
    /// ```
    /// let mut data = [0.0f32; 4];
    /// let mut map = pnvs_core::FeatureMapMut::from_slice(&mut data, 2, 1, 2).unwrap();
    /// map.channel_mut(1).unwrap().fill(7.0);
    /// assert!(map.channel_mut(2).is_none());
    /// assert_eq!(data, [0.0, 0.0, 7.0, 7.0]);
    /// ```
    #[must_use]
    pub fn channel_mut(&mut self, c: usize) -> Option<&mut [f32]> {
        self.data.get_mut(plane_range(c, self.plane_len())?)
    }

    /// A read-only view of the same memory.
    ///
    /// # Examples
    /// ```
    /// let mut data = [2.0f32; 2];
    /// let map = pnvs_core::FeatureMapMut::from_slice(&mut data, 1, 1, 2).unwrap();
    /// assert_eq!(map.as_ref().as_slice(), &[2.0, 2.0]);
    /// ```
    #[must_use]
    pub fn as_ref(&self) -> FeatureMapRef<'_> {
        FeatureMapRef {
            data: self.data,
            channels: self.channels,
            height: self.height,
            width: self.width,
        }
    }

    /// A shorter-lived mutable view of the same memory.
    ///
    /// # Examples
    /// ```
    /// let mut data = [0.0f32; 2];
    /// let mut map = pnvs_core::FeatureMapMut::from_slice(&mut data, 1, 1, 2).unwrap();
    /// map.reborrow().as_mut_slice()[0] = 1.0;
    /// assert_eq!(map.as_slice()[0], 1.0);
    /// ```
    #[must_use]
    pub fn reborrow(&mut self) -> FeatureMapMut<'_> {
        FeatureMapMut {
            data: self.data,
            channels: self.channels,
            height: self.height,
            width: self.width,
        }
    }

    shape_accessors!();
}

/// An owned `C × H × W` feature map (CHW, row-major).
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// let map = FeatureMap::zeros(3, 2, 4).unwrap();
/// assert_eq!(map.as_slice().len(), 24);
/// assert_eq!(map.view().width(), 4);
/// ```
#[cfg(feature = "alloc")]
#[derive(Clone, Debug, PartialEq)]
pub struct FeatureMap {
    data: alloc::vec::Vec<f32>,
    channels: usize,
    height: usize,
    width: usize,
}

#[cfg(feature = "alloc")]
impl FeatureMap {
    /// Largest map [`FeatureMap::zeros`] allocates: 2³⁰ elements (4 GiB).
    ///
    /// # Examples
    /// ```
    /// assert!(pnvs_core::FeatureMap::zeros(1, 1 << 15, 1 << 16).is_err()); // 2³¹ elements
    /// ```
    pub const MAX_ELEMENTS: usize = 1 << 30;

    /// A map of zeros.
    ///
    /// # Errors
    /// [`Error::EmptyShape`] for a zero dimension, [`Error::Limit`] for more than
    /// [`Self::MAX_ELEMENTS`] elements (checked before allocating), [`Error::ShapeOverflow`] on
    /// overflow.
    ///
    /// # Examples
    /// ```
    /// let map = pnvs_core::FeatureMap::zeros(2, 4, 8).unwrap();
    /// assert!(map.as_slice().iter().all(|&x| x == 0.0));
    /// assert!(pnvs_core::FeatureMap::zeros(0, 4, 8).is_err());
    /// ```
    pub fn zeros(channels: usize, height: usize, width: usize) -> Result<Self, Error> {
        if channels == 0 || height == 0 || width == 0 {
            return Err(Error::EmptyShape);
        }
        let n = element_count(channels, height, width)?;
        if n > Self::MAX_ELEMENTS {
            return Err(LimitExceeded::MapElements {
                elements: n,
                max: Self::MAX_ELEMENTS,
            }
            .into());
        }
        Ok(Self {
            data: alloc::vec![0.0; n],
            channels,
            height,
            width,
        })
    }

    /// Takes ownership of `data` as a `channels × height × width` map.
    ///
    /// # Errors
    /// As [`FeatureMapRef::from_slice`].
    ///
    /// # Examples
    /// ```
    /// let map = pnvs_core::FeatureMap::from_vec(vec![1.0; 8], 1, 2, 4).unwrap();
    /// assert_eq!(map.height(), 2);
    /// assert!(pnvs_core::FeatureMap::from_vec(vec![1.0; 7], 1, 2, 4).is_err());
    /// ```
    pub fn from_vec(
        data: alloc::vec::Vec<f32>,
        channels: usize,
        height: usize,
        width: usize,
    ) -> Result<Self, Error> {
        check_shape(data.len(), channels, height, width)?;
        Ok(Self {
            data,
            channels,
            height,
            width,
        })
    }

    /// A read-only view.
    ///
    /// # Examples
    /// ```
    /// let map = pnvs_core::FeatureMap::zeros(3, 2, 4).unwrap();
    /// assert_eq!(map.view().channels(), 3);
    /// ```
    #[must_use]
    pub fn view(&self) -> FeatureMapRef<'_> {
        FeatureMapRef {
            data: &self.data,
            channels: self.channels,
            height: self.height,
            width: self.width,
        }
    }

    /// A mutable view.
    ///
    /// # Examples
    /// ```
    /// let mut map = pnvs_core::FeatureMap::zeros(1, 2, 4).unwrap();
    /// map.view_mut().as_mut_slice()[0] = 1.0;
    /// assert_eq!(map.as_slice()[0], 1.0);
    /// ```
    #[must_use]
    pub fn view_mut(&mut self) -> FeatureMapMut<'_> {
        FeatureMapMut {
            data: &mut self.data,
            channels: self.channels,
            height: self.height,
            width: self.width,
        }
    }

    /// All elements, CHW.
    ///
    /// # Examples
    /// ```
    /// let map = pnvs_core::FeatureMap::zeros(1, 1, 2).unwrap();
    /// assert_eq!(map.as_slice(), &[0.0, 0.0]);
    /// ```
    #[must_use]
    pub fn as_slice(&self) -> &[f32] {
        &self.data
    }

    /// All elements, CHW, mutable.
    ///
    /// # Examples
    /// ```
    /// let mut map = pnvs_core::FeatureMap::zeros(1, 1, 2).unwrap();
    /// map.as_mut_slice()[1] = 4.0;
    /// assert_eq!(map.as_slice(), &[0.0, 4.0]);
    /// ```
    #[must_use]
    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        &mut self.data
    }

    /// The underlying vector.
    ///
    /// # Examples
    /// ```
    /// let map = pnvs_core::FeatureMap::zeros(1, 1, 2).unwrap();
    /// assert_eq!(map.into_vec(), vec![0.0, 0.0]);
    /// ```
    #[must_use]
    pub fn into_vec(self) -> alloc::vec::Vec<f32> {
        self.data
    }

    shape_accessors!();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::upsample_nearest_2x;

    #[test]
    fn channel_index_overflow_is_none() {
        // c·n overflows usize: wrapping would land on channel 0 of this two-pixel map.
        let data = [1.0f32, 2.0];
        let map = FeatureMapRef::from_slice(&data, 1, 1, 2).unwrap();
        assert_eq!(map.channel(1 << 63), None);
        assert_eq!(map.plane(1 << 63), None);
        assert_eq!(map.channel(usize::MAX), None);
        let mut data = [1.0f32, 2.0];
        let mut map = FeatureMapMut::from_slice(&mut data, 1, 1, 2).unwrap();
        assert_eq!(map.channel_mut(1 << 63), None);
        assert_eq!(map.channel(0), Some(&[1.0, 2.0][..]));
    }

    #[test]
    fn shapes_are_checked() {
        let data = [0.0f32; 12];
        assert!(FeatureMapRef::from_slice(&data, 1, 3, 4).is_ok());
        assert!(matches!(
            FeatureMapRef::from_slice(&data, 1, 0, 4),
            Err(Error::EmptyShape)
        ));
        assert!(matches!(
            FeatureMapRef::from_slice(&data, 2, 3, 4),
            Err(Error::BufferLength {
                expected: 24,
                actual: 12,
                ..
            })
        ));
        assert_eq!(
            FeatureMapRef::from_slice(&data, usize::MAX, 3, 4).unwrap_err(),
            Error::ShapeOverflow
        );
    }

    #[test]
    fn upsample_rejects_wrong_shapes() {
        let src = [0.0f32; 8];
        let mut dst = [0.0f32; 32];
        let s = FeatureMapRef::from_slice(&src, 1, 2, 4).unwrap();
        assert_eq!(
            upsample_nearest_2x(s, FeatureMapMut::from_slice(&mut dst, 2, 2, 8).unwrap()),
            Err(Error::Channels {
                buffer: Buffer::Upsampled,
                expected: 1,
                actual: 2
            })
        );
        assert_eq!(
            upsample_nearest_2x(s, FeatureMapMut::from_slice(&mut dst, 1, 2, 16).unwrap()),
            Err(Error::Size {
                buffer: Buffer::Upsampled,
                expected: [4, 8],
                actual: [2, 16]
            })
        );
        assert!(
            upsample_nearest_2x(s, FeatureMapMut::from_slice(&mut dst, 1, 4, 8).unwrap()).is_ok()
        );
    }
}
