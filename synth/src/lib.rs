//! pnvs-synth: procedural indoor scenes and the ray caster behind the pnvs synthetic dataset.
//!
//! A [`Scene`] is generated from a seed: a Manhattan room of 4–12 corners (rectangle, L, T, U and
//! more) 2.5–8 m across with a 2.4–3.3 m ceiling, furniture built from boxes, doors and windows,
//! procedural materials and point lights. [`render()`] ray-casts it from any camera into an
//! anti-aliased RGB panorama, its distance map and its exact layout, with pnvs-core's conventions
//! and room type.

pub mod material;
pub mod render;
pub mod rng;
pub mod scene;

pub use render::{View, render};
pub use rng::Rng;
pub use scene::{Furnishing, Scene, ShapeKind};
