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
//!
//! [`fill_holes`] draws a mesh on the CPU where a forward splat left holes: a move towards a
//! surface magnifies it, its source pixels land further apart than the splat's points reach, and
//! the cracks between them are surface the source saw. The mesh's triangles span them; its cuts
//! leave the disocclusions, which the source did not see, as holes.

use alloc::vec::Vec;

use glam::DVec3;

use crate::buffers::{FeatureMapMut, FeatureMapRef};
use crate::coords::Warp;
use crate::error::{self, Buffer, Error, Param};
use crate::math;
use crate::resample::bilinear;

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

/// The largest angle, radians, between two vertices of a triangle that [`fill_holes`] draws, seen
/// from the target camera: 0.1 (about 6°, 16 pixels of a 512-row panorama). A triangle of a mesh
/// of 256 rows spans 0.7° from the source, and a move magnifies it eight times only when it
/// brings the surface several times nearer or turns it from edge-on to face-on; a larger one
/// spans a depth step the cut let through, and drawn it would smear the object over what it
/// hides.
pub const MAX_FILL_ANGLE: f64 = 0.1;

/// Side of the blocks of pixels by which [`fill_holes`] passes over triangles that cover no hole.
const BLOCK: usize = 8;

/// How many times its area in the source a triangle must cover in the target for
/// [`FillMode::SeeThrough`] to draw it over covered pixels: 2. Less magnified, the splat's points
/// lie densely enough that nothing shows between them; with the true depth on the held-out hard
/// rooms 1, 2 and 4 times score within 0.03 dB of each other (`models/MODEL_CARD.md`), and 2
/// leaves the densely covered surfaces to the splat's own points.
pub const SEE_THROUGH_MAGNIFIED: f64 = 2.0;

/// How much nearer than a covered pixel's z-buffer distance (a fraction of it) a magnified
/// triangle's hit must be for [`FillMode::SeeThrough`] to take the pixel: 5 %, so the splat's
/// own points of the same surface keep their pixels.
pub const SEE_THROUGH_NEARER: f32 = 0.05;

/// Which pixels [`fill_holes`] draws the mesh into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FillMode {
    /// The splat's holes only.
    Holes,
    /// The holes, and the covered pixels where a triangle magnified more than
    /// [`SEE_THROUGH_MAGNIFIED`] times lies nearer than the pixel's z-buffer distance by more
    /// than [`SEE_THROUGH_NEARER`]: through a surface the move magnifies, the splat's points are
    /// sparse and a soft z-buffer lets what lies behind show between them (the floor through a
    /// bed's hanging cover after a step to the side: a moiré of the two). A covered pixel
    /// without a z-buffer distance (`0`) keeps its colour.
    SeeThrough,
}

/// Fills the `holes` of a splat into the camera moved by `translation` (source frame, metres)
/// with the surface of `mesh` ([`depth_mesh`] of the source's depth): each hole pixel whose ray
/// meets a triangle takes the nearest such hit, its colour sampled bilinearly from `texture` (the
/// source, any 2:1 size, at the hit's interpolated `uv`) into `image`, its distance into
/// `zbuffer`, and stops being a hole; with [`FillMode::SeeThrough`] so do the covered pixels the
/// splat's background shows through. Other pixels are not touched. Triangles spanning more than
/// [`MAX_FILL_ANGLE`] from the target, seen edge-on, with a vertex at the source or target camera
/// or a `uv` that is not finite are not drawn. Returns how many pixels were filled or taken.
///
/// The hit is exact on the triangle's plane (the ray–plane intersection, whose barycentric
/// weights interpolate `uv`), so a triangle around the target's zenith or nadir, or across its
/// seam, fills as any other.
///
/// # Errors
/// [`Error::NonFinite`] for a translation that is not finite, [`Error::Grid`] for maps that are
/// not panoramas, [`Error::Channels`] unless `image` has `texture`'s channels,
/// [`Error::BufferLength`] unless `holes` and `zbuffer` have one entry per pixel of `image` and
/// the mesh has two `uvs` for every three `positions` and whole triangles,
/// [`Error::OutOfRange`] ([`Param::MeshIndex`]) for an index past its vertices.
///
/// # Examples
/// ```
/// use pnvs_core::mesh::{Cut, FillMode, depth_mesh, fill_holes};
/// use pnvs_core::FeatureMap;
/// // A room 2 m away all round, its texture coloured by column; the unmoved camera with every
/// // pixel a hole gets the texture back.
/// let (h, w) = (64, 128);
/// let depth = FeatureMap::from_vec(vec![2.0; h * w], 1, h, w).unwrap();
/// let mesh = depth_mesh(depth.view(), depth.view(), Cut { edge: 0.1, strong: 0.1 }).unwrap();
/// let texture = FeatureMap::from_vec((0..h * w).map(|k| (k % w) as f32).collect(), 1, h, w).unwrap();
/// let mut image = FeatureMap::zeros(1, h, w).unwrap();
/// let (mut holes, mut zbuffer) = (vec![true; h * w], vec![0.0; h * w]);
/// let n = fill_holes(&mesh, texture.view(), glam::DVec3::ZERO, image.view_mut(), &mut holes, &mut zbuffer, FillMode::Holes);
/// assert_eq!(n.unwrap(), h * w);
/// assert!(!holes.contains(&true) && zbuffer.iter().all(|&z| (z - 2.0).abs() < 0.01));
/// // Away from the seam (where the texture wraps from its last column to its first) and the
/// // poles, every pixel is its own column.
/// let row = &image.as_slice()[32 * w..33 * w];
/// assert!(row[1..w - 1].iter().enumerate().all(|(i, &x)| (x - (i + 1) as f32).abs() < 0.01));
/// ```
pub fn fill_holes(
    mesh: &Mesh,
    texture: FeatureMapRef<'_>,
    translation: DVec3,
    mut image: FeatureMapMut<'_>,
    holes: &mut [bool],
    zbuffer: &mut [f32],
    mode: FillMode,
) -> Result<usize, Error> {
    if !translation.is_finite() {
        return Err(Error::NonFinite(Param::Translation));
    }
    let (grid, source) = (image.grid()?, texture.grid()?);
    error::channels(Buffer::SplatTarget, image.channels(), texture.channels())?;
    let pixels = grid.pixels();
    error::length(Buffer::HoleMask, holes.len(), pixels)?;
    error::length(Buffer::SplatDepth, zbuffer.len(), pixels)?;
    let vertices = mesh.positions.len() / 3;
    error::length(Buffer::MeshVertices, mesh.positions.len(), 3 * vertices)?;
    error::length(Buffer::MeshVertices, mesh.uvs.len(), 2 * vertices)?;
    error::length(
        Buffer::MeshIndices,
        mesh.indices.len(),
        mesh.indices.len() / 3 * 3,
    )?;
    if mesh.indices.iter().any(|&k| k as usize >= vertices) {
        return Err(Error::OutOfRange(Param::MeshIndex));
    }
    if mode == FillMode::Holes && !holes.contains(&true) {
        return Ok(0);
    }
    let (w, h) = (grid.width() as usize, grid.height() as usize);
    // Each vertex seen from the target: its unit direction and distance from the target camera
    // and where the direction lands on the target grid; `None` where it has no depth or lies at
    // either camera.
    let warp = Warp::new(grid, grid, translation)?;
    let seen: Vec<Option<Seen>> = mesh
        .positions
        .chunks_exact(3)
        .map(|p| {
            let p = DVec3::new(f64::from(p[0]), f64::from(p[1]), f64::from(p[2]));
            let (uv, distance) = warp.project(p - translation);
            let ok = p.is_finite()
                && p.length_squared() > Warp::MIN_DISTANCE * Warp::MIN_DISTANCE
                && distance > Warp::MIN_DISTANCE;
            ok.then(|| Seen {
                unit: (p - translation) / distance,
                distance,
                uv: [uv.x as f32, uv.y as f32],
            })
        })
        .collect();
    let columns: Vec<(f64, f64)> = (0..w)
        .map(|i| math::sin_cos(grid.lon_of_u(i as f64 + 0.5)))
        .collect();
    let rows: Vec<(f64, f64)> = (0..h)
        .map(|j| math::sin_cos(grid.lat_of_v(j as f64 + 0.5)))
        .collect();
    let least_cos = math::sin_cos(MAX_FILL_ANGLE).1;
    let over = mode == FillMode::SeeThrough;
    // Which blocks of BLOCK × BLOCK pixels hold a hole, so that a triangle over none is passed
    // over before any work on it.
    let (bw, bh) = (w.div_ceil(BLOCK), h.div_ceil(BLOCK));
    let mut blocks = alloc::vec![false; bw * bh];
    for p in (0..pixels).filter(|&p| holes[p]) {
        blocks[(p / w) / BLOCK * bw + (p % w) / BLOCK] = true;
    }
    // A triangle round a pole has its corners within MAX_FILL_ANGLE of it: so many rows.
    let polar_rows = MAX_FILL_ANGLE / math::PI * h as f64 + 1.0;
    // A triangle that covers a hole has every corner within MAX_FILL_ANGLE of it: within
    // `reach` blocks of a hole's block, or (where a turn is few columns) near a pole. Marking
    // the blocks so reached lets most triangles be passed over on their corners alone.
    let reach = (polar_rows / BLOCK as f64) as usize + 1;
    let mut across = alloc::vec![false; bw * bh];
    for bj in 0..bh {
        // MAX_FILL_ANGLE of arc is 1/cos(latitude) times as many columns as rows: at the most
        // polar row a corner may lie on.
        let (top, bottom) = (
            bj.saturating_sub(reach) * BLOCK,
            ((bj + reach + 1) * BLOCK).min(h),
        );
        let polar = [top, bottom].map(|v| math::abs(grid.lat_of_v(v as f64)));
        let cos = math::sin_cos(polar[0].max(polar[1])).1.max(1e-3);
        let sideways = ((polar_rows / cos / BLOCK as f64) as usize + 1).min(bw / 2);
        let row = &blocks[bj * bw..(bj + 1) * bw];
        for (bi, &hole) in row.iter().enumerate() {
            if hole {
                for d in 0..=2 * sideways {
                    across[bj * bw + (bi + bw + d - sideways) % bw] = true;
                }
            }
        }
    }
    let mut reached = alloc::vec![false; bw * bh];
    for bj in 0..bh {
        for bi in 0..bw {
            let mut band = bj.saturating_sub(reach)..(bj + reach + 1).min(bh);
            reached[bj * bw + bi] = band.any(|r| across[r * bw + bi]);
        }
    }
    let near_hole = |s: &Seen| {
        let (u, v) = (f64::from(s.uv[0]), f64::from(s.uv[1]));
        if v < polar_rows || v > h as f64 - polar_rows {
            return true;
        }
        let (bi, bj) = (
            (u as usize).min(w - 1) / BLOCK,
            (v as usize).min(h - 1) / BLOCK,
        );
        reached[bj * bw + bi]
    };
    // The nearest hit of each pixel so far and its interpolated uv.
    let mut nearest = alloc::vec![f32::INFINITY; pixels];
    let mut hit_uv = alloc::vec![[0.0f32; 2]; pixels];
    for t in mesh.indices.chunks_exact(3) {
        let k = [t[0] as usize, t[1] as usize, t[2] as usize];
        let (Some(sa), Some(sb), Some(sc)) = (seen[k[0]], seen[k[1]], seen[k[2]]) else {
            continue;
        };
        if !over && !near_hole(&sa) {
            continue;
        }
        // The triangle's columns and rows on the target grid, from its corners: across the
        // seam the corners on the left are taken round to the right, and round a pole it spans
        // every column from its corners' rows to the pole.
        let wf = w as f64;
        let mut us = [sa, sb, sc].map(|s| f64::from(s.uv[0]));
        let vs = [sa, sb, sc].map(|s| f64::from(s.uv[1]));
        let (lo, hi) = span(us);
        if hi - lo > wf / 2.0 {
            for u in &mut us {
                if *u < wf / 2.0 {
                    *u += wf;
                }
            }
        }
        let ((mut u0, mut u1), (mut v0, mut v1)) = (span(us), span(vs));
        let (a, b, c) = (sa.offset(), sb.offset(), sc.offset());
        // A ray d meets the triangle where d·(b×c), d·(c×a), d·(a×b) all share the sign of
        // a·(b×c); those products over their sum are the hit's barycentric weights, and
        // |a·(b×c)| over it its distance.
        let (na, nb, nc) = (b.cross(c), c.cross(a), a.cross(b));
        let det = a.dot(na);
        let sign = det.signum();
        let (na, nb, nc) = (na * sign, nb * sign, nc * sign);
        let inside = |d: DVec3| d.dot(na) >= 0.0 && d.dot(nb) >= 0.0 && d.dot(nc) >= 0.0;
        if v0 < polar_rows && inside(DVec3::Z) {
            (u0, u1, v0) = (0.0, wf - 1.0, 0.0);
        } else if v1 > h as f64 - polar_rows && inside(DVec3::NEG_Z) {
            (u0, u1, v1) = (0.0, wf - 1.0, h as f64);
        }
        // A great-circle edge bows from the straight line between its corners' (u, v) by a
        // fraction of a pixel for these small triangles: a pixel of margin.
        let (i0, i1) = (math::floor(u0 - 1.0) as i64, math::ceil(u1 + 1.0) as i64);
        let j0 = math::floor(v0 - 1.0).max(0.0) as usize;
        let j1 = (math::ceil(v1 + 1.0).max(0.0) as usize).min(h);
        let blocks_of = |i: i64| i.rem_euclid(w as i64) as usize / BLOCK;
        let any_hole = (j0 / BLOCK..j1.div_ceil(BLOCK).min(bh)).any(|bj| {
            let row = &blocks[bj * bw..(bj + 1) * bw];
            (i0..=i1)
                .step_by(BLOCK)
                .chain([i1])
                .any(|i| row[blocks_of(i)])
        });
        let uvs = k.map(|v| [mesh.uvs[2 * v], mesh.uvs[2 * v + 1]]);
        // Twice the triangle's area in target pixels, and in the source (its texture
        // coordinates, in pixels of the target's size).
        let magnified = over && {
            let target_area =
                ((us[1] - us[0]) * (vs[2] - vs[0]) - (us[2] - us[0]) * (vs[1] - vs[0])).abs();
            let source_area = (f64::from(uvs[1][0] - uvs[0][0]) * f64::from(uvs[2][1] - uvs[0][1])
                - f64::from(uvs[2][0] - uvs[0][0]) * f64::from(uvs[1][1] - uvs[0][1]))
            .abs()
                * (w * h) as f64;
            target_area > SEE_THROUGH_MAGNIFIED * source_area
        };
        if !any_hole && !magnified {
            continue;
        }
        let (ua, ub, uc) = (sa.unit, sb.unit, sc.unit);
        if ua.dot(ub).min(ub.dot(uc)).min(uc.dot(ua)) < least_cos
            || det.abs() <= 1e-12 * a.length() * b.length() * c.length()
        {
            continue;
        }
        if !uvs.iter().flatten().all(|x| x.is_finite()) {
            continue;
        }
        for (j, &(sin_lat, cos_lat)) in rows.iter().enumerate().take(j1).skip(j0) {
            for i in i0..=i1 {
                let i = i.rem_euclid(w as i64) as usize;
                let p = j * w + i;
                if !holes[p] && !magnified {
                    continue;
                }
                let (sin_lon, cos_lon) = columns[i];
                let d = DVec3::new(cos_lat * sin_lon, cos_lat * cos_lon, sin_lat);
                let e = [d.dot(na), d.dot(nb), d.dot(nc)];
                if e.iter().any(|&x| x < 0.0) {
                    continue;
                }
                let sum = e[0] + e[1] + e[2];
                let distance = (det.abs() / sum) as f32;
                // A covered pixel is open to a nearer hit (NaN compares false: kept).
                let open = holes[p] || distance < zbuffer[p] * (1.0 - SEE_THROUGH_NEARER);
                if !open || distance >= nearest[p] {
                    continue;
                }
                nearest[p] = distance;
                let weight = e.map(|x| (x / sum) as f32);
                hit_uv[p] = [0, 1]
                    .map(|a| weight[0] * uvs[0][a] + weight[1] * uvs[1][a] + weight[2] * uvs[2][a]);
            }
        }
    }
    let (sw, sh) = (source.width() as usize, source.height() as usize);
    let channels = image.channels();
    let (src, out) = (texture.as_slice(), image.as_mut_slice());
    let mut filled = 0;
    for p in 0..pixels {
        if !nearest[p].is_finite() {
            continue;
        }
        let [u, v] = hit_uv[p];
        let x = f64::from(u) * sw as f64 - 0.5;
        let y = (f64::from(v) * sh as f64 - 0.5).clamp(0.0, (sh - 1) as f64);
        let (x0, y0) = (math::floor(x), math::floor(y));
        let (fx, fy) = ((x - x0) as f32, (y - y0) as f32);
        let (c0, r0) = ((x0 as i64).rem_euclid(sw as i64) as usize, y0 as usize);
        let (c1, r1) = ((c0 + 1) % sw, (r0 + 1).min(sh - 1));
        let taps = [r0 * sw + c0, r0 * sw + c1, r1 * sw + c0, r1 * sw + c1];
        for ch in 0..channels {
            let plane = &src[ch * sw * sh..(ch + 1) * sw * sh];
            out[ch * pixels + p] = bilinear(taps.map(|k| plane[k]), fx, fy);
        }
        holes[p] = false;
        zbuffer[p] = nearest[p];
        filled += 1;
    }
    Ok(filled)
}

/// The smallest and the largest of `xs`.
fn span(xs: [f64; 3]) -> (f64, f64) {
    (xs[0].min(xs[1]).min(xs[2]), xs[0].max(xs[1]).max(xs[2]))
}

/// A mesh vertex seen from [`fill_holes`]'s target camera.
#[derive(Clone, Copy)]
struct Seen {
    /// Its unit direction from the target camera.
    unit: DVec3,
    /// Its distance from the target camera, metres.
    distance: f64,
    /// Where the direction lands on the target grid, `(u, v)`.
    uv: [f32; 2],
}

impl Seen {
    /// From the target camera to the vertex, metres.
    fn offset(self) -> DVec3 {
        self.unit * self.distance
    }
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

    /// A sphere of radius `r` (metres) round the source, `h` rows, with an object at `near`
    /// metres over rows `rows` and columns `columns`, and its texture: each pixel its column.
    fn sphere_with_object(
        h: usize,
        r: f32,
        near: f32,
        rows: core::ops::Range<usize>,
        columns: core::ops::Range<usize>,
    ) -> (FeatureMap, FeatureMap, FeatureMap) {
        let w = 2 * h;
        let layout = FeatureMap::from_vec(alloc::vec![r; h * w], 1, h, w).unwrap();
        let mut depth = layout.clone();
        for j in rows {
            for i in columns.clone() {
                depth.as_mut_slice()[j * w + i] = near;
            }
        }
        let texture =
            FeatureMap::from_vec((0..h * w).map(|k| (k % w) as f32).collect(), 1, h, w).unwrap();
        (depth, layout, texture)
    }

    /// How far along the unit ray `d` from `t` (inside the sphere) it meets the sphere of radius
    /// `r` round the source camera.
    fn sphere_hit(t: DVec3, d: DVec3, r: f64) -> f64 {
        -t.dot(d) + (t.dot(d).powi(2) - t.length_squared() + r * r).sqrt()
    }

    #[test]
    fn a_move_fills_seen_surface_at_its_place_and_leaves_the_disocclusion() {
        // A wall 3 m away all round and an object at 1.5 m in front of the camera (around the
        // forward direction, column w/2); the camera steps 0.25 m to the right, which opens a gap
        // beside it narrower than MAX_FILL_ANGLE: only the cut keeps it open.
        let h = 128;
        let w = 2 * h;
        let (depth, layout, texture) = sphere_with_object(h, 3.0, 1.5, 56..72, 120..136);
        let mesh = depth_mesh(depth.view(), layout.view(), WALK).unwrap();
        let t = DVec3::new(0.25, 0.0, 0.0);
        let mut image = FeatureMap::zeros(1, h, w).unwrap();
        let (mut holes, mut zbuffer) = (alloc::vec![true; h * w], alloc::vec![0.0; h * w]);
        // One pixel is no hole: it is left as it is.
        let (kept, kept_value) = (10 * w + 10, -7.0);
        holes[kept] = false;
        image.as_mut_slice()[kept] = kept_value;
        let filled = fill_holes(
            &mesh,
            texture.view(),
            t,
            image.view_mut(),
            &mut holes,
            &mut zbuffer,
            FillMode::Holes,
        )
        .unwrap();
        assert_eq!(image.as_slice()[kept], kept_value);
        assert_eq!(filled, h * w - 1 - holes.iter().filter(|&&x| x).count());
        let grid = image.grid().unwrap();
        let (mut checked, mut disoccluded) = (0, 0);
        for j in 0..h {
            for i in 0..w {
                let p = j * w + i;
                let d = grid
                    .uv_to_direction(grid.pixel_center(i as u32, j as u32))
                    .unwrap();
                // Where the target's ray meets the wall, and where the source sees that point.
                let s = sphere_hit(t, d, 3.0);
                let wall = t + d * s;
                let seen = grid.point_to_uv(wall).unwrap().0;
                let (row, column) = (seen.y, seen.x);
                let behind = (56.0..72.0).contains(&row) && (120.0..136.0).contains(&column);
                if holes[p] {
                    disoccluded += 1;
                    // What stays a hole is wall the object hides from the source, or next to
                    // it (the cut takes the object's rim with it).
                    assert!(
                        (52.0..76.0).contains(&row) && (116.0..140.0).contains(&column),
                        "({i}, {j}) stayed a hole"
                    );
                } else if p != kept && !behind && zbuffer[p] > 2.9 && (8..h - 8).contains(&j) {
                    // Wall pixels away from the poles and the seam: at the wall's distance,
                    // coloured by the source column that saw it.
                    assert!((f64::from(zbuffer[p]) - s).abs() < 0.02 * s, "({i}, {j})");
                    if (2.0..w as f64 - 2.0).contains(&column) {
                        let colour = f64::from(image.as_slice()[p]);
                        assert!(
                            (colour - (column - 0.5)).abs() < 0.6,
                            "({i}, {j}): {colour} against {column}"
                        );
                        checked += 1;
                    }
                }
            }
        }
        assert!(checked > h * w / 3, "{checked}");
        assert!(
            disoccluded > 20,
            "the move opens a gap beside the object: {disoccluded}"
        );
    }

    #[test]
    fn fill_holes_refuses_bad_inputs() {
        let h = 64;
        let w = 2 * h;
        let (depth, layout, texture) = sphere_with_object(h, 2.0, 2.0, 0..0, 0..0);
        let mesh = depth_mesh(depth.view(), layout.view(), WALK).unwrap();
        let mut image = FeatureMap::zeros(1, h, w).unwrap();
        let (mut holes, mut zbuffer) = (alloc::vec![true; h * w], alloc::vec![0.0; h * w]);
        let mut run = |mesh: &Mesh, t: DVec3, holes: &mut [bool], zbuffer: &mut [f32]| {
            fill_holes(
                mesh,
                texture.view(),
                t,
                image.view_mut(),
                holes,
                zbuffer,
                FillMode::Holes,
            )
        };
        let t = DVec3::ZERO;
        // Which buffer a length error names.
        let length_error = |r: Result<usize, Error>| match r {
            Err(Error::BufferLength { buffer, .. }) => Some(buffer),
            _ => None,
        };
        assert_eq!(
            run(
                &mesh,
                DVec3::new(f64::NAN, 0.0, 0.0),
                &mut holes,
                &mut zbuffer
            ),
            Err(Error::NonFinite(Param::Translation))
        );
        assert_eq!(
            length_error(run(&mesh, t, &mut holes[1..], &mut zbuffer)),
            Some(Buffer::HoleMask)
        );
        assert_eq!(
            length_error(run(&mesh, t, &mut holes, &mut zbuffer[1..])),
            Some(Buffer::SplatDepth)
        );
        let mut short = mesh.clone();
        short.uvs.pop();
        assert_eq!(
            length_error(run(&short, t, &mut holes, &mut zbuffer)),
            Some(Buffer::MeshVertices)
        );
        let mut torn = mesh.clone();
        torn.indices.pop();
        assert_eq!(
            length_error(run(&torn, t, &mut holes, &mut zbuffer)),
            Some(Buffer::MeshIndices)
        );
        let mut past = mesh.clone();
        past.indices[4] = (mesh.positions.len() / 3) as u32;
        assert_eq!(
            run(&past, t, &mut holes, &mut zbuffer),
            Err(Error::OutOfRange(Param::MeshIndex))
        );
        let two = FeatureMap::zeros(2, h, w).unwrap();
        let mut image = FeatureMap::zeros(1, h, w).unwrap();
        assert!(matches!(
            fill_holes(
                &mesh,
                two.view(),
                t,
                image.view_mut(),
                &mut holes,
                &mut zbuffer,
                FillMode::Holes
            ),
            Err(Error::Channels { .. })
        ));
        // Nothing was filled by the refused calls; a valid one fills every hole.
        assert!(holes.iter().all(|&x| x));
        let n = fill_holes(
            &mesh,
            texture.view(),
            t,
            image.view_mut(),
            &mut holes,
            &mut zbuffer,
            FillMode::Holes,
        );
        assert_eq!(n, Ok(h * w));
    }

    #[test]
    fn a_magnified_surface_covers_what_shows_through_it() {
        // An object at 1.5 m in front of a wall at 3 m; the camera steps 1 m towards it, which
        // magnifies it about three times along each axis (at 256 rows, so that its triangles
        // stay within MAX_FILL_ANGLE from 0.5 m). The splat is taken to have covered every
        // pixel with the wall (its colour -1, its distance), as a soft z-buffer does between an
        // object's sparse points.
        let h = 256;
        let w = 2 * h;
        let (depth, layout, texture) = sphere_with_object(h, 3.0, 1.5, 112..144, 240..272);
        let mesh = depth_mesh(depth.view(), layout.view(), WALK).unwrap();
        let t = DVec3::new(0.0, 1.0, 0.0);
        let grid = depth.grid().unwrap();
        let direction = |k: usize| {
            grid.uv_to_direction(grid.pixel_center((k % w) as u32, (k / w) as u32))
                .unwrap()
        };
        // The wall's distance from the moved camera along each pixel's ray.
        let walls: Vec<f32> = (0..h * w)
            .map(|k| sphere_hit(t, direction(k), 3.0) as f32)
            .collect();
        let wall = |mode| {
            let mut image = FeatureMap::from_vec(alloc::vec![-1.0; h * w], 1, h, w).unwrap();
            let mut holes = alloc::vec![false; h * w];
            let mut zbuffer = walls.clone();
            let n = fill_holes(
                &mesh,
                texture.view(),
                t,
                image.view_mut(),
                &mut holes,
                &mut zbuffer,
                mode,
            )
            .unwrap();
            (n, image, zbuffer)
        };
        assert_eq!(wall(FillMode::Holes).0, 0, "no holes, nothing to fill");
        let (n, image, zbuffer) = wall(FillMode::SeeThrough);
        // The object's pixels, and only they, take its colours (its source columns) and its
        // distance from the moved camera, about 0.5 m; it spans about ±31° of the view.
        assert!(n > 200, "{n}");
        for (k, (&colour, &z)) in image.as_slice().iter().zip(&zbuffer).enumerate() {
            let ahead = direction(k).y;
            if ahead > 0.95 {
                assert_ne!(colour, -1.0, "{k}: the object straight ahead");
            }
            if colour == -1.0 {
                continue;
            }
            assert!(ahead > 0.7, "{k}: only ahead");
            assert!((0.45..0.8).contains(&z), "{k}: {z}");
            assert!((239.0..273.0).contains(&colour), "{k}");
        }
    }
}
