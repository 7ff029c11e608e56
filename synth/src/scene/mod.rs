//! Procedural scenes: a Manhattan room (rectangle with corner and edge notches: rectangle, L, T,
//! U and more, 4–12 corners), furniture built from boxes against the walls and in the open,
//! clutter on it (books, boxes, vases, plants, table lamps, cushions), floor plants and lamps,
//! doors, windows with curtains, pictures, rugs, visible ceiling lights, daylight through the
//! windows, and the camera's exposure, white balance, noise and compression. Deterministic from a
//! seed.
//!
//! World frame = camera frame axes (X right, Y forward, Z up, metres), floor at `z = 0`.

use pnvs_core::{Clearance, DVec2, DVec3, Error, FloorPlan, Room};

use crate::material::{self, Material, Palette};
use crate::rng::Rng;

mod decor;
mod furniture;
mod lights;
mod shape;

use furniture::footprint;
use shape::manhattan_polygon;

/// An axis-aligned box (one piece of furniture is several).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cuboid {
    /// Minimum corner.
    pub min: DVec3,
    /// Maximum corner.
    pub max: DVec3,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// What an opening in a wall is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OpeningKind {
    /// A door, from the floor up.
    Door,
    /// A window, above a sill.
    Window,
    /// A framed picture hanging on the wall.
    Picture,
    /// A framed mirror on the wall ([`Scene::with_mirrors`]): its glass shows the room reflected,
    /// and the distance map keeps the wall's distance there.
    Mirror,
}

/// A rug: a rectangle on the floor with its own material.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rug {
    /// Minimum corner (plan).
    pub min: DVec2,
    /// Maximum corner (plan).
    pub max: DVec2,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A door or window: a rectangle on wall `wall`, `s` along the wall from its first corner,
/// `z` above the floor, metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Opening {
    /// Wall index (from corner `wall` to `wall + 1`).
    pub wall: usize,
    /// Span along the wall.
    pub s: [f64; 2],
    /// Span in height.
    pub z: [f64; 2],
    /// Door or window.
    pub kind: OpeningKind,
    /// Index into [`Scene::materials`].
    pub material: usize,
}

/// A spherical light (shadows are soft over its radius).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Light {
    /// Position, world frame.
    pub position: DVec3,
    /// Linear RGB intensity.
    pub intensity: [f64; 3],
    /// Radius, metres.
    pub radius: f64,
}

/// The camera's response: exposure, white balance, sensor noise and compression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Exposure multiplier of the linear radiance.
    pub exposure: f64,
    /// Per-channel gains (white balance; indoor photographs lean warm).
    pub white_balance: [f64; 3],
    /// Saturation gain of the linear colours around their luma (cameras boost colour).
    pub saturation: f64,
    /// Standard deviation of the sensor noise, in encoded (sRGB) units.
    pub noise: f64,
    /// JPEG quality the panoramas are compressed with before they are stored, if any.
    pub jpeg_quality: Option<u8>,
}

/// The room shape family, for reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShapeKind {
    /// 4 corners.
    Rectangle,
    /// One corner notch: 6 corners.
    L,
    /// Two corner notches on one side: 8 corners.
    T,
    /// An edge notch: 8 corners.
    U,
    /// Anything else (two opposite notches, notches and an edge notch…), up to 12 corners.
    Other,
}

/// A generated scene.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Floor polygon, counter-clockwise seen from above, world frame.
    pub polygon: Vec<DVec2>,
    /// Shape family of the polygon.
    pub shape: ShapeKind,
    /// The floor plan as a core room around `anchor`, for inside and distance tests.
    plan: FloorPlan,
    /// A point inside the polygon (the centre of its bounding rectangle).
    anchor: DVec2,
    /// Ceiling height above the floor, metres.
    pub height: f64,
    /// Furniture boxes.
    pub boxes: Vec<Cuboid>,
    /// Doors and windows.
    pub openings: Vec<Opening>,
    /// Materials referenced by index.
    pub materials: Vec<Material>,
    /// Material of each wall.
    pub wall_materials: Vec<usize>,
    /// Floor material.
    pub floor_material: usize,
    /// Ceiling material.
    pub ceiling_material: usize,
    /// Rugs on the floor.
    pub rugs: Vec<Rug>,
    /// Height of the skirting board along the foot of the walls, metres.
    pub baseboard: f64,
    /// Colour of the skirting board (linear RGB).
    pub baseboard_colour: [f64; 3],
    /// Point lights.
    pub lights: Vec<Light>,
    /// Ambient light level.
    pub ambient: f64,
    /// The camera's response.
    pub camera: Camera,
}

/// Which furniture a scene holds.
///
/// # Examples
/// ```
/// use pnvs_synth::scene::{Furnishing, Scene};
/// let worktop = |s: &Scene| s.boxes.iter().any(|b| b.min.z == 0.87 && b.max.z == 0.91);
/// let (mut living, mut kitchens) = (0, 0);
/// for seed in 0..20 {
///     let (a, b) = (Scene::generate(seed), Scene::generate_with(seed, Furnishing::WithKitchens));
///     assert_eq!(a.polygon, b.polygon);
///     (living, kitchens) = (living + usize::from(worktop(&a)), kitchens + usize::from(worktop(&b)));
/// }
/// assert_eq!(living, 0);
/// assert!(kitchens >= 6, "{kitchens} of 20 rooms have a kitchen run");
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Furnishing {
    /// Beds, sofas, cabinets, shelves, tables and chairs (the shipped networks' data).
    Living,
    /// Those, and kitchen runs with wall units, wardrobes and bar stools: the furniture that
    /// hides the floor–wall line of real rooms.
    #[default]
    WithKitchens,
}

impl Scene {
    /// The scene of `seed`, furnished as the shipped networks' training data was
    /// ([`Furnishing::Living`]).
    #[must_use]
    pub fn generate(seed: u64) -> Self {
        Self::generate_with(seed, Furnishing::Living)
    }

    /// The scene of `seed` with `furnishing`. The same seed gives the same room, openings,
    /// lights and camera with either furnishing; [`Furnishing::WithKitchens`] adds its pieces
    /// from a stream of their own before the rest of the furniture, which then stands where
    /// they leave room.
    #[must_use]
    pub fn generate_with(seed: u64, furnishing: Furnishing) -> Self {
        let mut rng = Rng::stream(seed, 0);
        let (w, d) = (rng.range(2.5, 8.0), rng.range(2.5, 8.0));
        let (polygon, shape) = manhattan_polygon(&mut rng, w, d);
        let height = rng.range(2.4, 3.3);
        let palette = Palette::random(&mut rng);
        let mut materials = vec![material::floor(&mut rng), material::ceiling(&mut rng)];
        let wall = materials.len();
        materials.push(material::wall(&mut rng, &palette));
        // Sometimes one accent wall.
        let accent_wall = rng.chance(0.3).then(|| rng.below(polygon.len()));
        if accent_wall.is_some() {
            materials.push(material::wall(&mut rng, &palette));
        }
        let wall_materials = (0..polygon.len())
            .map(|k| {
                if Some(k) == accent_wall {
                    wall + 1
                } else {
                    wall
                }
            })
            .collect();
        // The bounding rectangle's centre is inside: notches take at most 30% of a side.
        let anchor = DVec2::new(0.5 * w, 0.5 * d);
        let local: Vec<DVec2> = polygon.iter().map(|&p| p - anchor).collect();
        let plan = FloorPlan::new(&local).expect("generated floor plans are simple");
        let camera = Camera {
            exposure: (rng.range(-0.6, 0.5f64)).exp(),
            white_balance: {
                let k = rng.range(-0.08, 0.3);
                let tint = rng.range(-0.04, 0.04);
                [1.0 + k, 1.0 + tint, 1.0 - k]
            },
            saturation: rng.range(1.0, 1.7),
            noise: rng.range(0.0, 0.006),
            jpeg_quality: rng.chance(0.7).then(|| 60 + rng.below(36) as u8),
        };
        let mut scene = Self {
            plan,
            anchor,
            polygon,
            shape,
            height,
            boxes: Vec::new(),
            openings: Vec::new(),
            materials,
            wall_materials,
            floor_material: 0,
            ceiling_material: 1,
            rugs: Vec::new(),
            baseboard: rng.range(0.06, 0.14),
            baseboard_colour: if rng.chance(0.5) {
                [0.85, 0.84, 0.8]
            } else {
                [0.25, 0.16, 0.1]
            },
            lights: Vec::new(),
            ambient: rng.range(0.12, 0.35),
            camera,
        };
        let daylight = rng.range(1.5, 6.0);
        scene.add_openings(&mut rng, daylight);
        scene.add_curtains(&mut rng, &palette);
        let mut surfaces = match furnishing {
            Furnishing::Living => Vec::new(),
            Furnishing::WithKitchens => scene.add_kitchen(&mut Rng::stream(seed, 50), &palette),
        };
        surfaces.extend(scene.add_furniture(&mut rng, &palette));
        scene.add_floor_objects(&mut rng, &palette);
        scene.add_clutter(&mut rng, &surfaces);
        scene.add_rugs(&mut rng);
        scene.add_lights(&mut rng, daylight);
        scene
    }

    /// `self` with one to three framed mirrors on its walls, drawn from a stream of their own
    /// from `seed`, so the rest of the scene is the one it was. The renderer reflects the
    /// room in their glass and keeps the wall's distance there, as a depth sensor measures a
    /// mirror.
    ///
    /// # Examples
    /// ```
    /// use pnvs_synth::scene::{OpeningKind, Scene};
    /// let plain = Scene::generate(4);
    /// let mirrored = plain.clone().with_mirrors(4);
    /// let mirrors = mirrored.openings.iter().filter(|o| o.kind == OpeningKind::Mirror).count();
    /// assert!((1..=3).contains(&mirrors), "{mirrors}");
    /// assert_eq!(mirrored.boxes, plain.boxes);
    /// assert_eq!(mirrored.openings.len(), plain.openings.len() + mirrors);
    /// ```
    #[must_use]
    pub fn with_mirrors(mut self, seed: u64) -> Self {
        self.add_mirrors(&mut Rng::stream(seed, 60));
        self
    }

    /// Whether a plan point (world frame) is strictly inside the room.
    fn inside(&self, p: DVec2) -> bool {
        self.plan.contains(p - self.anchor)
    }

    /// Distance from a plan point (world frame) to the nearest wall.
    pub(crate) fn wall_distance(&self, p: DVec2) -> f64 {
        self.plan.wall_distance(p - self.anchor)
    }

    /// The polygon's bounding box.
    #[must_use]
    pub fn bounds(&self) -> (DVec2, DVec2) {
        let lo = self
            .polygon
            .iter()
            .fold(DVec2::splat(f64::INFINITY), |m, &p| m.min(p));
        let hi = self
            .polygon
            .iter()
            .fold(DVec2::splat(f64::NEG_INFINITY), |m, &p| m.max(p));
        (lo, hi)
    }

    /// Whether a camera at `p` is inside the room, at least `clearance` from every wall and every
    /// piece of furniture (in plan for what stands below 1 m, in 3D for what hangs higher: ceiling
    /// lights), and between 0.3 m above the floor and 0.3 m below the ceiling.
    #[must_use]
    pub fn camera_free(&self, p: DVec3, clearance: f64) -> bool {
        let xy = p.truncate();
        // Walls, floor and ceiling: the core's clearance rule, in the room seen from `p`.
        let room_clear = Clearance::new(clearance, 0.3, 0.3).is_ok_and(|margins| {
            self.room_from(p)
                .is_ok_and(|room| room.is_clear(DVec3::ZERO, margins))
        });
        room_clear
            && self.boxes.iter().all(|b| {
                let (lo, hi) = footprint(b);
                let d = (lo - xy).max(xy - hi).max(DVec2::ZERO);
                let dz = (b.min.z - p.z).max(p.z - b.max.z).max(0.0);
                if b.min.z < 1.0 {
                    d.length() >= clearance
                } else {
                    d.length().hypot(dz) >= clearance
                }
            })
    }

    /// The room seen from a camera at `p` (world frame): [`Room`] in that camera's frame.
    ///
    /// # Errors
    /// [`Error::CameraOutsideRoom`] when `p` is not inside the room.
    pub fn room_from(&self, p: DVec3) -> Result<Room, Error> {
        let xy = p.truncate();
        let local: Vec<DVec2> = self.polygon.iter().map(|&q| q - xy).collect();
        Room::new(&local, -p.z, self.height - p.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scenes_are_valid_and_varied() {
        let mut shapes = std::collections::HashMap::new();
        let mut corner_counts = std::collections::BTreeSet::new();
        for seed in 0..300 {
            let s = Scene::generate(seed);
            assert!(
                s.polygon.len() >= 4 && s.polygon.len() <= 12,
                "seed {seed}: {}",
                s.polygon.len()
            );
            assert!((2.4..3.3).contains(&s.height));
            let (lo, hi) = s.bounds();
            let size = hi - lo;
            assert!(
                size.x >= 2.5 - 1e-9 && size.x <= 8.0 && size.y >= 2.5 - 1e-9 && size.y <= 8.0,
                "seed {seed}: {size}"
            );
            assert!(!s.boxes.is_empty(), "seed {seed}: no furniture");
            assert!(
                s.openings.iter().any(|o| o.kind == OpeningKind::Door),
                "seed {seed}: no door"
            );
            *shapes.entry(format!("{:?}", s.shape)).or_insert(0) += 1;
            corner_counts.insert(s.polygon.len());
            // Counter-clockwise and simple: Room::new accepts it around an inside point.
            let inside_point = (0..1000)
                .map(|k| {
                    DVec2::new(
                        lo.x + size.x * ((k * 37 % 100) as f64 + 0.5) / 100.0,
                        lo.y + size.y * ((k * 61 % 100) as f64 + 0.5) / 100.0,
                    )
                })
                .find(|&p| s.inside(p))
                .unwrap();
            s.room_from(inside_point.extend(1.5)).unwrap();
        }
        assert!(shapes.len() == 5, "{shapes:?}");
        assert!(
            corner_counts.contains(&4) && corner_counts.contains(&12),
            "{corner_counts:?}"
        );
    }
}
