//! A triangle mesh over a panorama's depth, for renderers that draw the moved view on a GPU (the
//! page's walk viewer; an engine): a vertex at every pixel centre at its distance, one vertex for
//! each pole cap, the seam joined, and no triangle across a depth discontinuity.
//!
//! A triangle that spans an object's edge would stretch the object onto the wall behind it. The
//! jump is found in the ratio of the depth to the room's layout depth along the same rays: the
//! layout depth is smooth wherever the room is, so the ratio changes little across a floor seen
//! at a grazing angle (whose depth changes fast) and much at an object's silhouette.
//!
//! Which jumps cut is decided with hysteresis, as an edge detector links its edges ([`Cut`]): a
//! jump over `strong` always cuts, and a jump over `edge` cuts only where it continues one, so
//! the silhouette is cut along its whole length where it fades at its ends. An estimated depth
//! also steps by tens of per cent inside one object (the panels of a wardrobe, the
//! reflection in a mirror, the front of a chest of drawers): cut, those steps would tear the
//! object into fragments with the background showing between them, and kept they stretch it by
//! no more than the step. What lies behind a cut shows whatever the renderer draws behind the
//! mesh.

use alloc::vec::Vec;

use crate::buffers::FeatureMapRef;
use crate::error::{self, Buffer, Error, Param};
use crate::math;

/// A triangle mesh ([`depth_mesh`]).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// `x, y, z` per vertex, metres, in the source camera frame (X right, Y forward, Z up).
    pub positions: Vec<f32>,
    /// `u, v` per vertex: where it samples the panorama, in `[0, 1]` (`v` down from the top row;
    /// `u` reaches `1 + ½/W` on the column that closes the seam, for a texture that repeats).
    pub uvs: Vec<f32>,
    /// Three vertex indices per triangle.
    pub indices: Vec<u32>,
    /// Triangles left out at depth discontinuities (or where a depth is missing).
    pub cut: usize,
}

/// Where [`depth_mesh`] cuts: jumps within a triangle of the ratio of depth to layout depth (the
/// largest ratio over the smallest, less one), with hysteresis (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cut {
    /// A jump over this cuts where it joins, through triangles that all jump over it, one over
    /// `strong`.
    pub edge: f32,
    /// A jump over this cuts wherever it is; at least `edge`.
    pub strong: f32,
}

/// The mesh over `depth` (distances along each pixel's ray, metres; `0` or not finite where
/// unknown), its discontinuities found against `layout` (the room's layout depth on the same
/// grid) and cut as `cut` says; a missing depth always cuts.
///
/// The vertices are the `H` rows of pixel centres between a north and a south pole row, each of
/// `W + 1` columns (the first again at the end, so the last quad joins across the seam); a pole
/// row takes the median of the valid depths of the image row beside it, so each cap is a fan to
/// one point. `(H + 2)(W + 1)` vertices, `2 (H + 1) W` triangles before the cut.
///
/// # Errors
/// [`Error::Channels`] for a map with more than one channel, [`Error::Size`] when `layout` is not
/// the size of `depth`, [`Error::Grid`] for a map that is not `W = 2H` (or over
/// [`Equirect::MAX_HEIGHT`](crate::Equirect::MAX_HEIGHT) rows), [`Error::NonFinite`] /
/// [`Error::OutOfRange`] ([`Param::MeshEdge`]) for an `edge` that is not a positive number,
/// ([`Param::MeshStrong`]) for a `strong` that is not a number of at least `edge`.
///
/// # Examples
/// ```
/// use pnvs_core::FeatureMap;
/// use pnvs_core::mesh::{Cut, depth_mesh};
/// // A room 2 m away everywhere, 4 × 8, with an object at 1 m in pixel (3, 1).
/// let layout = FeatureMap::from_vec(vec![2.0; 32], 1, 4, 8).unwrap();
/// let mut depth = layout.clone();
/// depth.as_mut_slice()[8 + 3] = 1.0;
/// let cut = Cut { edge: 0.1, strong: 0.5 };
/// let mesh = depth_mesh(depth.view(), layout.view(), cut).unwrap();
/// assert_eq!(mesh.positions.len(), 3 * 6 * 9);
/// // The six triangles around the object's vertex are cut; the rest of the sphere is whole.
/// assert_eq!((mesh.indices.len() / 3, mesh.cut), (2 * 5 * 8 - 6, 6));
/// // Every vertex lies at its distance: the object's at 1 m, the others at 2 m.
/// let object = 3 * (2 * 9 + 3);
/// let p = &mesh.positions[object..object + 3];
/// assert!(((p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt() - 1.0).abs() < 1e-6);
/// // A step of 20 % alone is kept: the mesh stretches over it.
/// depth.as_mut_slice()[8 + 3] = 1.6;
/// assert_eq!(depth_mesh(depth.view(), layout.view(), cut).unwrap().cut, 0);
/// let reversed = Cut { edge: 0.5, strong: 0.1 };
/// assert!(depth_mesh(depth.view(), layout.view(), reversed).is_err());
/// ```
pub fn depth_mesh(
    depth: FeatureMapRef<'_>,
    layout: FeatureMapRef<'_>,
    cut: Cut,
) -> Result<Mesh, Error> {
    error::channels(Buffer::MeshDepth, depth.channels(), 1)?;
    error::channels(Buffer::MeshLayout, layout.channels(), 1)?;
    let (h, w) = (depth.height(), depth.width());
    if (layout.height(), layout.width()) != (h, w) {
        return Err(Error::Size {
            buffer: Buffer::MeshLayout,
            expected: [h, w],
            actual: [layout.height(), layout.width()],
        });
    }
    // W = 2H ≤ 2^16 bounds the vertices, (2^15 + 2)(2^16 + 1), below u32's range.
    let grid = depth.grid()?;
    let Cut { edge, strong } = cut;
    error::finite(f64::from(edge), Param::MeshEdge)?;
    if edge <= 0.0 {
        return Err(Error::OutOfRange(Param::MeshEdge));
    }
    error::finite(f64::from(strong), Param::MeshStrong)?;
    if strong < edge {
        return Err(Error::OutOfRange(Param::MeshStrong));
    }
    let (d, l) = (depth.as_slice(), layout.as_slice());
    let (rows, cols) = (h + 2, w + 1);
    let mut mesh = Mesh {
        positions: Vec::with_capacity(3 * rows * cols),
        uvs: Vec::with_capacity(2 * rows * cols),
        indices: Vec::with_capacity(6 * (h + 1) * w),
        cut: 0,
    };
    let mut ratio = Vec::with_capacity(rows * cols);
    let caps = [
        pole(d, 0, w),
        pole(l, 0, w),
        pole(d, h - 1, w),
        pole(l, h - 1, w),
    ];
    let directions: Vec<(f64, f64)> = (0..cols)
        .map(|c| math::sin_cos(grid.lon_of_u(c as f64 + 0.5)))
        .collect();
    for r in 0..rows {
        // v in pixels: 0 at the north pole, H at the south pole, the pixel centres between.
        let v = match r {
            0 => 0.0,
            r if r == rows - 1 => h as f64,
            r => r as f64 - 0.5,
        };
        let (sin_lat, cos_lat) = math::sin_cos(grid.lat_of_v(v));
        for (c, &(sin_lon, cos_lon)) in directions.iter().enumerate() {
            let (distance, room) = match r {
                0 => (caps[0], caps[1]),
                r if r == rows - 1 => (caps[2], caps[3]),
                r => {
                    let k = (r - 1) * w + c % w;
                    (d[k], l[k])
                }
            };
            let distance = if distance.is_finite() && distance > 0.0 {
                distance
            } else {
                0.0
            };
            let rho = f64::from(distance) * cos_lat;
            mesh.positions.extend([
                (rho * sin_lon) as f32,
                (rho * cos_lon) as f32,
                (f64::from(distance) * sin_lat) as f32,
            ]);
            mesh.uvs
                .extend([((c as f64 + 0.5) / w as f64) as f32, (v / h as f64) as f32]);
            ratio.push(if distance > 0.0 && room.is_finite() && room > 0.0 {
                distance / room
            } else {
                f32::NAN
            });
        }
    }
    // Each triangle's jump, its largest ratio over its smallest less one; infinite where a
    // depth is missing. Triangle 2q and 2q + 1 make quad q (row-major over the `H + 1` rows and
    // `W` columns of quads).
    let quads = (rows - 1) * (cols - 1);
    let mut jump = Vec::with_capacity(2 * quads);
    let corners = |q: usize| {
        let a = (q / (cols - 1)) * cols + q % (cols - 1);
        let (b, below) = (a + 1, a + cols);
        [[a, below, b], [b, below, below + 1]]
    };
    for q in 0..quads {
        for t in corners(q) {
            let (x, y, z) = (ratio[t[0]], ratio[t[1]], ratio[t[2]]);
            let (lo, hi) = (x.min(y).min(z), x.max(y).max(z));
            jump.push(if x > 0.0 && y > 0.0 && z > 0.0 {
                hi / lo - 1.0
            } else {
                f32::INFINITY
            });
        }
    }
    // Hysteresis (module docs): the quads with a strong jump, grown through the quads with a
    // jump over `edge`, 8-connected, across the seam.
    let largest = |q: usize| jump[2 * q].max(jump[2 * q + 1]);
    let mut cuts: Vec<bool> = (0..quads).map(|q| largest(q) > strong).collect();
    let mut stack: Vec<usize> = (0..quads).filter(|&q| cuts[q]).collect();
    let (quad_rows, quad_cols) = (rows - 1, cols - 1);
    while let Some(q) = stack.pop() {
        let (r, c) = (q / quad_cols, q % quad_cols);
        for n_r in r.saturating_sub(1)..(r + 2).min(quad_rows) {
            for d_c in [quad_cols - 1, 0, 1] {
                let n = n_r * quad_cols + (c + d_c) % quad_cols;
                if !cuts[n] && largest(n) > edge {
                    cuts[n] = true;
                    stack.push(n);
                }
            }
        }
    }
    for q in 0..quads {
        for (k, t) in corners(q).into_iter().enumerate() {
            if cuts[q] && jump[2 * q + k] > edge {
                mesh.cut += 1;
            } else {
                mesh.indices.extend(t.map(|i| i as u32));
            }
        }
    }
    Ok(mesh)
}

/// The median of the valid (finite, positive) values of image row `row`, 0 when there are none.
fn pole(map: &[f32], row: usize, w: usize) -> f32 {
    let mut values: Vec<f32> = map[row * w..(row + 1) * w]
        .iter()
        .copied()
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    if values.is_empty() {
        return 0.0;
    }
    values.sort_unstable_by(f32::total_cmp);
    values[(values.len() - 1) / 2]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::FeatureMap;

    /// The walk viewer's thresholds.
    const WALK: Cut = Cut {
        edge: 0.1,
        strong: 0.5,
    };

    #[test]
    fn a_room_of_one_distance_is_a_closed_sphere_joined_at_the_seam() {
        let (h, w) = (8, 16);
        let map = FeatureMap::from_vec(alloc::vec![3.0; h * w], 1, h, w).unwrap();
        let mesh = depth_mesh(map.view(), map.view(), WALK).unwrap();
        let cols = w + 1;
        assert_eq!(mesh.positions.len(), 3 * (h + 2) * cols);
        assert_eq!((mesh.indices.len() / 3, mesh.cut), (2 * (h + 1) * w, 0));
        for p in mesh.positions.chunks_exact(3) {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!((r - 3.0).abs() < 1e-5, "{r}");
        }
        for r in 0..h + 2 {
            let (first, last) = (3 * r * cols, 3 * (r * cols + w));
            for k in 0..3 {
                let (a, b) = (mesh.positions[first + k], mesh.positions[last + k]);
                assert!(
                    (a - b).abs() < 1e-5,
                    "row {r}: the seam column is column 0 again"
                );
            }
            assert!((mesh.uvs[2 * (r * cols + w)] - (1.0 + 0.5 / w as f32)).abs() < 1e-6);
        }
        // The caps are single points at the poles.
        assert!((mesh.positions[2] - 3.0).abs() < 1e-6);
        assert!((mesh.positions[3 * (h + 1) * cols + 2] + 3.0).abs() < 1e-6);
        // Pixel (i, j) is the vertex of row j + 1, column i, looking the way the grid says.
        let grid = map.grid().unwrap();
        let (i, j) = (5, 2);
        let d = grid
            .uv_to_direction(grid.pixel_center(i as u32, j as u32))
            .unwrap();
        let k = 3 * ((j + 1) * cols + i);
        let p = &mesh.positions[k..k + 3];
        for (a, b) in p.iter().zip(d.to_array()) {
            assert!((f64::from(*a) - 3.0 * b).abs() < 1e-5);
        }
    }

    #[test]
    fn a_weak_step_cuts_only_where_it_joins_a_strong_one() {
        // Two steps 30 % in front of a wall 2 m away, columns 3..6 of 16, rows 2..10 of 12.
        // The second one's top row is 60 % in front: its whole outline is cut, the first's not.
        let (h, w) = (12, 24);
        let layout = FeatureMap::from_vec(alloc::vec![2.0; h * w], 1, h, w).unwrap();
        let mut depth = layout.clone();
        for (offset, top) in [(0, 1.4), (12, 0.8)] {
            for r in 2..10 {
                for c in 3..6 {
                    depth.as_mut_slice()[r * w + offset + c] = if r == 2 { top } else { 1.4 };
                }
            }
        }
        let cols = w + 1;
        let mesh = depth_mesh(depth.view(), layout.view(), WALK).unwrap();
        // Triangles whose corners are all vertices of the step's columns ± 1: the outline.
        let outline = |offset: usize| {
            (0..mesh.indices.len() / 3)
                .filter(|&t| {
                    mesh.indices[3 * t..3 * t + 3]
                        .iter()
                        .all(|&k| (offset + 2..offset + 7).contains(&(k as usize % cols)))
                })
                .count()
        };
        // The first step's columns keep all their 4 × (H + 1) quads.
        assert_eq!(
            outline(0),
            2 * 4 * (h + 1),
            "a step of 30 % alone is kept whole"
        );
        // The second's lowest vertex on its left side, 7 rows below the strong jump, is cut
        // from the wall beside it.
        let (object, wall) = (10 * cols + 15, 10 * cols + 14);
        let joined = mesh
            .indices
            .chunks_exact(3)
            .any(|t| t.contains(&(object as u32)) && t.contains(&(wall as u32)));
        assert!(!joined, "the strong jump's outline is cut all round");
        assert_eq!(mesh.cut, 2 * 4 * (h + 1) - outline(12));
        // With no jump strong enough (the top, 0.8 m against 2 m, jumps 150 %), nothing is cut.
        let lenient = Cut {
            strong: 2.0,
            ..WALK
        };
        assert_eq!(
            depth_mesh(depth.view(), layout.view(), lenient)
                .unwrap()
                .cut,
            0
        );
    }

    #[test]
    fn missing_depths_are_cut_and_bad_inputs_are_errors() {
        let layout = FeatureMap::from_vec(alloc::vec![2.0; 32], 1, 4, 8).unwrap();
        let mut depth = layout.clone();
        depth.as_mut_slice()[10] = f32::NAN;
        depth.as_mut_slice()[20] = 0.0;
        let mesh = depth_mesh(depth.view(), layout.view(), WALK).unwrap();
        assert_eq!(mesh.cut, 12);
        assert!(mesh.positions.iter().all(|x| x.is_finite()));
        let wide = FeatureMap::zeros(1, 4, 12).unwrap();
        assert!(matches!(
            depth_mesh(wide.view(), wide.view(), WALK),
            Err(Error::Grid { .. })
        ));
        assert!(matches!(
            depth_mesh(depth.view(), wide.view(), WALK),
            Err(Error::Size { .. })
        ));
        let two = FeatureMap::zeros(2, 4, 8).unwrap();
        assert!(matches!(
            depth_mesh(two.view(), layout.view(), WALK),
            Err(Error::Channels { .. })
        ));
        assert_eq!(
            depth_mesh(
                depth.view(),
                layout.view(),
                Cut {
                    edge: f32::NAN,
                    ..WALK
                }
            ),
            Err(Error::NonFinite(Param::MeshEdge))
        );
        assert_eq!(
            depth_mesh(depth.view(), layout.view(), Cut { edge: 0.0, ..WALK }),
            Err(Error::OutOfRange(Param::MeshEdge))
        );
        assert_eq!(
            depth_mesh(
                depth.view(),
                layout.view(),
                Cut {
                    strong: f32::INFINITY,
                    ..WALK
                }
            ),
            Err(Error::NonFinite(Param::MeshStrong))
        );
        assert_eq!(
            depth_mesh(
                depth.view(),
                layout.view(),
                Cut {
                    strong: 0.05,
                    ..WALK
                }
            ),
            Err(Error::OutOfRange(Param::MeshStrong))
        );
    }
}
