//! pnvs-core: the geometry of panoramic novel view synthesis, `no_std`.
//!
//! From a single indoor equirectangular panorama and a camera translation, the method of "Layout-
//! Guided Novel View Synthesis from a Single Indoor Panorama" (Xu et al., CVPR 2021) synthesizes
//! the panorama seen from the new position. This crate holds every geometric step of it, exact and
//! allocation-free, for the browser pipeline, the command line and any engine that embeds it:
//!
//! - [`coords`]: pixel ↔ (φ, θ) ↔ direction ↔ point, and the warp map `f` of the paper's Eq. (1);
//! - [`room`]: rooms from layout corners and the camera height, camera moves, corner projection with
//!   visibility, exact per-column layout and layout depth;
//! - [`draw`]: the boundary map B and corner map C of a room from any viewpoint;
//! - [`splat`](mod@splat): forward splatting with the paper's soft z-buffer (Eq. 4) and its variants;
//! - [`buffers`]: `C × H × W` feature maps over caller memory;
//! - [`resample`]: every change of size — the one area downsampling of colour and the one depth
//!   reduction every part of the project uses (the training code is held to them by golden
//!   files), nearest 2×, and (with `alloc`) bilinear and edge-aware depth upsampling;
//! - [`free_floor`]: where each column's visible floor ends and the depth prior of upright
//!   furniture standing there;
//! - [`perspective`]: what a pinhole camera at the panorama's centre sees;
//! - with `alloc`: [`upright`] (which way is up in a tilted panorama, from its straight edges,
//!   and the exact rotation that straightens it);
//! - [`limits`](mod@limits): [`Limits`] on sizes taken from untrusted input;
//! - with `alloc`: [`postprocess`] (layout maps → room), [`layout_metrics`] (IoU, corner errors)
//!   and [`fill`] (push–pull hole filling).
//!
//! Conventions (pixel centres, angles, axes, units, layout order) are those of the repository's
//! `docs/architecture.md` and are restated where they matter. Every public function is total: bad input gives an
//! [`Error`], never a panic. Features: `alloc` (the owned [`FeatureMap`]), `std` (implies `alloc`;
//! default), `rayon` (implies `std`: [`parallel`], the splat and the layout maps on threads). All math goes through `libm`, so results are bit-identical on every target.
//!
//! # Examples
//! ```
//! use pnvs_core::{CameraHeight, CornerOptions, Equirect, Room};
//! use glam::{DVec2, DVec3};
//! let grid = Equirect::new(1024, 512).unwrap();
//! // A 3 m square room seen from its centre, camera 1.5 m above the floor.
//! let corners = [128.0, 384.0, 640.0, 896.0].map(|u| [DVec2::new(u, 128.0), DVec2::new(u, 384.0)]);
//! let room = Room::from_corners(grid, corners.as_flattened(), CameraHeight::new(1.5).unwrap(),
//!     CornerOptions::default()).unwrap();
//! // The corners are 1.5 m away, so the right wall is 1.5/√2 m away. Step 0.5 m to the right:
//! let moved = room.moved(DVec3::new(0.5, 0.0, 0.0)).unwrap();
//! let right = moved.nearest_wall(core::f64::consts::FRAC_PI_2).unwrap().distance;
//! assert!((right - (1.5 / 2f64.sqrt() - 0.5)).abs() < 1e-9);
//! ```

#![no_std]
#![forbid(unsafe_code)]

#[cfg(feature = "alloc")]
extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod buffers;
pub mod coords;
pub mod draw;
mod error;
#[cfg(feature = "alloc")]
pub mod fill;
pub mod free_floor;
#[cfg(feature = "alloc")]
pub mod layout_metrics;
pub mod limits;
mod math;
#[cfg(feature = "alloc")]
pub mod mesh;
#[cfg(feature = "rayon")]
pub mod parallel;
pub mod perspective;
#[cfg(feature = "alloc")]
pub mod postprocess;
pub mod resample;
pub mod room;
pub mod splat;
pub mod tonemap;
pub mod units;
#[cfg(feature = "alloc")]
pub mod upright;

#[cfg(feature = "alloc")]
pub use buffers::FeatureMap;
pub use buffers::{FeatureMapMut, FeatureMapRef};
pub use coords::{Equirect, LonLat, Warp, Warped};
pub use draw::{Sigma, draw_boundaries, draw_corners};
pub use error::{Buffer, Error, FitFault, LayoutFault, LimitExceeded, Param};
pub use glam::{DVec2, DVec3};
pub use limits::Limits;
#[cfg(feature = "alloc")]
pub use postprocess::{FitOptions, FittedLayout, WallsFrom, fit_layout, fit_layout_views};
pub use resample::{downsample_area, downsample_depth, upsample_nearest_2x};
pub use room::{
    CameraHeight, Clearance, ColumnLayout, CornerOptions, FloorPlan, MAX_CORNERS, MAX_EXTENT,
    ProjectedCorner, Room, VisibleSpan, WallHit,
};
pub use splat::{MAX_FEATURE, SplatOptions, SplatOutput, SplatStats, WeightDepth, ZBuffer, splat};
pub use units::{Metre, Metres};

/// The crate README's example, run as a doctest so it stays true.
#[doc = include_str!("../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
