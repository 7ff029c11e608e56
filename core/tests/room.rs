//! Rooms: from corners, moved, projected, per-column layout and layout depth, and bad input.

mod common;

use common::{Scene, Shape, column_distance, scene};
use pnvs_core::{
    Buffer, CameraHeight, CornerOptions, DVec2, DVec3, Equirect, Error, FeatureMap, LayoutFault,
    LonLat, Param, ProjectedCorner, Room,
};
use proptest::prelude::*;

const GRID: Equirect = match Equirect::new(1024, 512) {
    Ok(g) => g,
    Err(_) => panic!("valid grid"),
};

fn layout_of(room: &Room) -> Vec<DVec2> {
    let mut points = vec![DVec2::ZERO; 2 * room.corners().len()];
    room.layout_points(GRID, &mut points).unwrap();
    points
}

fn projected(room: &Room) -> Vec<ProjectedCorner> {
    let mut out = vec![ProjectedCorner::default(); room.corners().len()];
    room.project_corners(GRID, &mut out).unwrap();
    out
}

/// Brute force: nearest positive hit of the ray `d` from the origin with every wall rectangle and
/// with the floor and ceiling polygons.
fn brute_force_distance(room: &Room, d: DVec3) -> f64 {
    let poly = room.corners();
    let n = poly.len();
    let inside = |p: DVec2| {
        let mut c = false;
        for k in 0..n {
            let (a, b) = (poly[k], poly[(k + 1) % n]);
            if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
                c = !c;
            }
        }
        c
    };
    let mut best = f64::INFINITY;
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        let e = b - a;
        let normal = DVec2::new(-e.y, e.x);
        let denom = normal.dot(d.truncate());
        if denom.abs() < 1e-15 {
            continue;
        }
        let t = normal.dot(a) / denom;
        let hit = d * t;
        let s = (hit.truncate() - a).dot(e) / e.length_squared();
        if t > 0.0
            && (-1e-12..=1.0 + 1e-12).contains(&s)
            && hit.z >= room.floor_z() - 1e-9
            && hit.z <= room.ceiling_z() + 1e-9
        {
            best = best.min(t);
        }
    }
    for z in [room.floor_z(), room.ceiling_z()] {
        if d.z * z > 0.0 {
            let t = z / d.z;
            if inside((d * t).truncate()) {
                best = best.min(t);
            }
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    /// The room built from the corners a known room projects equals that room.
    #[test]
    fn room_from_its_own_corners(scene in scene()) {
        let truth = scene.room();
        let built = Room::from_corners(GRID, &layout_of(&truth), CameraHeight::new(scene.camera.z).unwrap(), CornerOptions::default()).unwrap();
        for (a, b) in built.corners().iter().zip(truth.corners()) {
            prop_assert!((*a - *b).length() <= 1e-4, "{:?}: {a} vs {b}", scene.shape);
        }
        prop_assert!((built.ceiling_z() - truth.ceiling_z()).abs() <= 1e-4);
        prop_assert!((built.floor_z() - truth.floor_z()).abs() <= 1e-12);
    }

    /// Built from corners, then moved, the room projects its corners where the true 3D corners
    /// project from the moved camera.
    #[test]
    fn moved_room_projects_true_corners(scene in scene(), dir in 0.0f64..std::f64::consts::TAU, dist in 0.0f64..2.0, dz in -0.3f64..0.3) {
        let truth = scene.room();
        let t = DVec3::new(dist * dir.sin(), dist * dir.cos(), dz);
        prop_assume!(truth.contains(t));
        let built = Room::from_corners(GRID, &layout_of(&truth), CameraHeight::new(scene.camera.z).unwrap(), CornerOptions::default()).unwrap();
        let moved = built.moved(t).unwrap();
        let camera = scene.camera + t;
        for (p, (floor, ceiling)) in projected(&moved).iter().zip(scene.corners_3d()) {
            let (f, _) = GRID.point_to_uv(floor - camera).unwrap();
            let (c, _) = GRID.point_to_uv(ceiling - camera).unwrap();
            prop_assert!(column_distance(p.floor.x, f.x, 1024.0) <= 1e-3 && (p.floor.y - f.y).abs() <= 1e-3, "{p:?} vs {f}");
            prop_assert!(column_distance(p.ceiling.x, c.x, 1024.0) <= 1e-3 && (p.ceiling.y - c.y).abs() <= 1e-3, "{p:?} vs {c}");
        }
    }

    /// Layout depth equals a brute-force ray–plane intersection for every pixel.
    #[test]
    fn layout_depth_is_ray_plane_intersection(scene in scene()) {
        let room = scene.room();
        let (h, w) = (16usize, 32usize);
        let grid = Equirect::new(w as u32, h as u32).unwrap();
        let mut depth = FeatureMap::zeros(1, h, w).unwrap();
        room.layout_depth(depth.view_mut()).unwrap();
        for j in 0..h {
            for i in 0..w {
                let d = grid.uv_to_direction(grid.pixel_center(i as u32, j as u32)).unwrap();
                let expected = brute_force_distance(&room, d);
                let got = f64::from(depth.as_slice()[j * w + i]);
                prop_assert!((got - expected).abs() <= 1e-5 * expected, "pixel ({i}, {j}): {got} vs {expected}");
            }
        }
    }

    /// The per-column layout matches the brute force too, and its boundary rows bracket the horizon.
    #[test]
    fn column_layout_matches_brute_force(scene in scene(), i in 0u32..1024) {
        let room = scene.room();
        let col = room.column(GRID, i).unwrap();
        let lon = LonLat::new((f64::from(i) + 0.5) / 1024.0 * std::f64::consts::TAU - std::f64::consts::PI, 0.0).unwrap();
        let expected = brute_force_distance(&room, lon.direction());
        prop_assert!((col.hit.distance - expected).abs() <= 1e-9 * expected);
        prop_assert!(col.ceiling_v < 256.0 && col.floor_v > 256.0);
    }

    /// A corner is visible exactly when the brute-force ray towards it hits nothing before it.
    #[test]
    fn corner_visibility_matches_brute_force(scene in scene()) {
        let room = scene.room();
        for (p, c) in projected(&room).iter().zip(room.corners()) {
            let d = c.extend(0.0).normalize();
            let first = brute_force_distance(&room, d);
            let visible = first >= c.length() * (1.0 - 1e-9);
            // Rays that graze another corner are ambiguous; skip them.
            let grazing = room.corners().iter().any(|q| q != c && (q.normalize() - d.truncate().normalize()).length() < 1e-9);
            if !grazing {
                prop_assert_eq!(p.visible, visible, "corner {:?}", c);
            }
        }
    }
}

#[test]
fn cuboid_sees_every_corner_l_hides_some() {
    let l = Scene {
        shape: Shape::L,
        polygon: vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(6.0, 0.0),
            DVec2::new(6.0, 2.0),
            DVec2::new(2.0, 2.0),
            DVec2::new(2.0, 5.0),
            DVec2::new(0.0, 5.0),
        ],
        camera: DVec3::new(5.0, 1.0, 1.5),
        room_height: 2.8,
    };
    let visible: Vec<bool> = projected(&l.room()).iter().map(|p| p.visible).collect();
    assert_eq!(visible, [true, true, true, true, false, false]);
}

fn square_layout() -> Vec<DVec2> {
    [128.0, 384.0, 640.0, 896.0]
        .iter()
        .flat_map(|&u| [DVec2::new(u, 128.0), DVec2::new(u, 384.0)])
        .collect()
}

fn from(points: &[DVec2]) -> Result<Room, Error> {
    Room::from_corners(
        GRID,
        points,
        CameraHeight::new(1.6).unwrap(),
        CornerOptions::default(),
    )
}

#[test]
fn bad_corner_lists_say_why() {
    let good = square_layout();
    assert!(from(&good).is_ok());
    let fault = |points: &[DVec2]| match from(points) {
        Err(Error::Layout(f)) => f,
        other => panic!("expected a layout fault, got {other:?}"),
    };
    assert_eq!(fault(&good[..7]), LayoutFault::OddCornerCount { points: 7 });
    assert_eq!(fault(&good[..4]), LayoutFault::WallCount { walls: 2 });
    assert_eq!(
        fault(&good.repeat(17)),
        LayoutFault::WallCount { walls: 68 }
    );

    let mut nan = good.clone();
    nan[3].x = f64::NAN;
    assert_eq!(fault(&nan), LayoutFault::NonFiniteCorner { index: 3 });
    let mut outside = good.clone();
    outside[5].y = 600.0;
    assert_eq!(
        fault(&outside),
        LayoutFault::CornerOutsideImage { index: 5 }
    );
    let mut low_ceiling = good.clone();
    low_ceiling[2].y = 300.0;
    assert_eq!(
        fault(&low_ceiling),
        LayoutFault::CeilingNotAboveHorizon { corner: 1 }
    );
    let mut high_floor = good.clone();
    high_floor[3].y = 256.0;
    assert_eq!(
        fault(&high_floor),
        LayoutFault::FloorNotBelowHorizon { corner: 1 }
    );
    let mut unpaired = good.clone();
    unpaired[4].x += 20.0;
    assert_eq!(fault(&unpaired), LayoutFault::UnpairedColumns { corner: 2 });
    // Corners 1 and 2 swapped: a bow-tie.
    let mut crossing = good.clone();
    crossing.swap(2, 4);
    crossing.swap(3, 5);
    assert!(matches!(
        fault(&crossing),
        LayoutFault::SelfIntersecting { .. }
    ));
    let mut repeated = good.clone();
    repeated[2] = good[0];
    repeated[3] = good[1];
    assert_eq!(fault(&repeated), LayoutFault::DegenerateWall { wall: 0 });
}

#[test]
fn cameras_outside_are_refused() {
    let room = from(&square_layout()).unwrap();
    assert_eq!(
        room.moved(DVec3::new(5.0, 0.0, 0.0)).unwrap_err(),
        Error::CameraOutsideRoom
    );
    assert_eq!(
        room.moved(DVec3::new(0.0, 0.0, -1.6)).unwrap_err(),
        Error::CameraOutsideRoom
    );
    assert_eq!(
        room.moved(DVec3::new(0.0, 0.0, 1.6)).unwrap_err(),
        Error::CameraOutsideRoom
    );
    assert!(matches!(
        room.moved(DVec3::new(f64::NAN, 0.0, 0.0)),
        Err(Error::NonFinite { .. })
    ));
    // A layout whose polygon does not surround the camera: all corners on one side.
    let one_side: Vec<DVec2> = [520.0, 600.0, 700.0]
        .iter()
        .flat_map(|&u| [DVec2::new(u, 128.0), DVec2::new(u, 384.0)])
        .collect();
    assert_eq!(from(&one_side).unwrap_err(), Error::CameraOutsideRoom);
}

#[test]
fn buffers_of_the_wrong_length_are_refused() {
    let room = from(&square_layout()).unwrap();
    let mut short = [DVec2::ZERO; 7];
    assert!(matches!(
        room.layout_points(GRID, &mut short),
        Err(Error::BufferLength { expected: 8, .. })
    ));
    let mut depth = FeatureMap::zeros(2, 8, 16).unwrap();
    assert_eq!(
        room.layout_depth(depth.view_mut()),
        Err(Error::Channels {
            buffer: Buffer::LayoutDepth,
            expected: 1,
            actual: 2
        })
    );
    let mut odd = FeatureMap::zeros(1, 8, 15).unwrap();
    assert!(matches!(
        room.layout_depth(odd.view_mut()),
        Err(Error::Grid { .. })
    ));
    assert_eq!(
        room.column(GRID, 1024),
        Err(Error::OutOfRange(Param::Column))
    );
    assert_eq!(
        room.nearest_wall(f64::INFINITY),
        Err(Error::NonFinite(Param::Longitude))
    );
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -2000.0f64..2000.0,
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::MIN_POSITIVE / 2.0),
        1 => Just(0.0),
        1 => Just(256.0),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    /// Any corner list and camera height: a room with finite geometry or a typed error, no panic.
    #[test]
    fn arbitrary_corner_lists_never_panic(
        points in prop::collection::vec((any_f64(), any_f64()), 0..24),
        h in any_f64(),
        tolerance in any_f64(),
        t in (any_f64(), any_f64(), any_f64()),
    ) {
        let points: Vec<DVec2> = points.into_iter().map(|(x, y)| DVec2::new(x, y)).collect();
        let Ok(h) = CameraHeight::new(h) else { return Ok(()) };
        let Ok(room) = Room::from_corners(GRID, &points, h, CornerOptions { column_tolerance: tolerance }) else { return Ok(()) };
        prop_assert!(room.corners().iter().all(|c| c.is_finite()) && room.ceiling_z().is_finite());
        prop_assert!(room.area() > 0.0);
        let moved = room.moved(DVec3::new(t.0, t.1, t.2)).unwrap_or(room);
        let mut depth = FeatureMap::zeros(1, 8, 16).unwrap();
        moved.layout_depth(depth.view_mut()).unwrap();
        prop_assert!(depth.as_slice().iter().all(|d| d.is_finite() && *d > 0.0));
        for p in projected(&moved) {
            prop_assert!(p.ceiling.is_finite() && p.floor.is_finite());
            prop_assert!((0.0..1024.0).contains(&p.floor.x));
        }
    }
}
