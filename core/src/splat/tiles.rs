//! The splat's tile engine: where a tile's points land and with what weights (footprints), and
//! the scatter of a tile's channels into the target. [`super::parallel`](crate::parallel) drives
//! the same engine on threads.

use super::*;

/// Source pixels per tile: a row segment of up to 1024 pixels. Its geometry is computed once,
/// then each channel is scattered for the whole tile, reading the channel's row contiguously (the
/// planes lie a power-of-two stride apart, and switching between them per point thrashes caches).
/// A tile's scratch ([`Footprints`] and [`Rows`]) takes about 140 KB of stack.
pub(crate) const TILE: usize = 1024;

/// Columns of a supersampled splat's tile ([`super::splat_supersampled`]): two rows of up to 128
/// source pixels, each pixel at most four points, fill a [`TILE`].
pub(crate) const SUPERSAMPLED_COLUMNS: usize = TILE / 8;

/// Per-tile scratch: where each source pixel of a tile goes, with its full weights.
#[derive(Clone)]
pub(crate) struct Footprints {
    /// Source pixel index (row-major) of each tile point.
    source: [u32; TILE],
    /// The weight of each point, as a share of the 2× upsampled source's (supersampled splats:
    /// `4 / points of its pixel`).
    scale: [f32; TILE],
    index: [[u32; 4]; TILE],
    /// Bilinear weights, then (after [`Pass::weigh`]) the full weights `w = b·z(D)`.
    bilinear: [[f32; 4]; TILE],
    nearest: [u32; TILE],
    depth: [f32; TILE],
    ok: [bool; TILE],
    /// The tile points that are splatted, in order.
    live: [u16; TILE],
    /// Runs of consecutive entries of `live` with the same four target pixels: run `r` is
    /// `run_start[r]..run_start[r + 1]`.
    run_start: [u16; TILE + 1],
    /// Points in the tile, entries in `live`, runs in `run_start`.
    len: usize,
    live_count: usize,
    run_count: usize,
    /// What happened to the tile's points.
    pub(crate) stats: SplatStats,
}

/// Scratch of [`Pass::footprints`] that its result does not need: the geometry of one tile.
#[derive(Clone)]
pub(crate) struct Rows {
    /// `sin`, `cos` of the longitudes of the column block `lon_key = (first column, source
    /// width, supersampled)`, kept from tile to tile of the block. Supersampled, the block's
    /// `n` pixel centres are followed by the longitudes `¼` pixel left of them, then `¼` right.
    sin_lon: [f64; TILE],
    cos_lon: [f64; TILE],
    lon_key: (usize, usize, bool),
    /// Target positions and distances of the tile's points ([`Warp::map_row`]); supersampled,
    /// of its pixel centres.
    u: [f64; TILE],
    v: [f64; TILE],
    distance: [f64; TILE],
    /// Supersampled: the points' positions, distances and source depths, and the longitudes of
    /// the split points gathered for [`Warp::map_row`].
    point_u: [f64; TILE],
    point_v: [f64; TILE],
    point_distance: [f64; TILE],
    point_depth: [f32; TILE],
    gather_sin: [f64; TILE],
    gather_cos: [f64; TILE],
}

impl Rows {
    pub(crate) const EMPTY: Self = Self {
        sin_lon: [0.0; TILE],
        cos_lon: [0.0; TILE],
        lon_key: (usize::MAX, 0, false),
        u: [0.0; TILE],
        v: [0.0; TILE],
        distance: [0.0; TILE],
        point_u: [0.0; TILE],
        point_v: [0.0; TILE],
        point_distance: [0.0; TILE],
        point_depth: [0.0; TILE],
        gather_sin: [0.0; TILE],
        gather_cos: [0.0; TILE],
    };
}

impl Footprints {
    pub(crate) const EMPTY: Self = Self {
        source: [0; TILE],
        scale: [1.0; TILE],
        index: [[0; 4]; TILE],
        bilinear: [[0.0; 4]; TILE],
        nearest: [0; TILE],
        depth: [0.0; TILE],
        ok: [false; TILE],
        live: [0; TILE],
        run_start: [0; TILE + 1],
        len: 0,
        live_count: 0,
        run_count: 0,
        stats: SplatStats {
            splatted: 0,
            bad_depth: 0,
            bad_feature: 0,
            at_camera: 0,
        },
    };
}

/// The target pixels and bilinear weights around continuous position `(u, v)`, `u ∈ [0, W)`,
/// `v ∈ [0, H]` (where [`Warp::map_row`] puts every point): rows above the first and below the last
/// cross the pole to the opposite column, columns wrap around the seam. Without branches, so the
/// loop over a tile's points vectorizes; any other `(u, v)` gives some pixel of the grid or an
/// index that is never read (points that are not splatted).
#[inline(always)]
pub(crate) fn neighbours(u: f64, v: f64, w: usize, h: usize) -> ([u32; 4], [f32; 4]) {
    let (i0, j0, weights) = corner(u, v);
    let (wi, hi) = (w as i32, h as i32);
    let at = |i: i32, j: i32| -> u32 {
        let (above, below) = (j < 0, j >= hi);
        let i = if above || below {
            i.wrapping_add(wi / 2)
        } else {
            i
        };
        let j = if above {
            -1 - j
        } else if below {
            (2 * hi - 1).wrapping_sub(j)
        } else {
            j
        };
        let i = if i < 0 {
            i.wrapping_add(wi)
        } else if i >= wi {
            i.wrapping_sub(wi)
        } else {
            i
        };
        j.wrapping_mul(wi).wrapping_add(i) as u32
    };
    (
        [
            at(i0, j0),
            at(i0.wrapping_add(1), j0),
            at(i0, j0.wrapping_add(1)),
            at(i0.wrapping_add(1), j0.wrapping_add(1)),
        ],
        weights,
    )
}

/// The upper-left of the four target pixels around continuous position `(u, v)` (column and row,
/// before any wrap) and their bilinear weights.
#[inline(always)]
fn corner(u: f64, v: f64) -> (i32, i32, [f32; 4]) {
    let x = u - 0.5;
    let y = v - 0.5;
    let (i0, j0) = (floor_i32(x), floor_i32(y));
    let (fx, fy) = ((x - f64::from(i0)) as f32, (y - f64::from(j0)) as f32);
    let weights = [
        (1.0 - fx) * (1.0 - fy),
        fx * (1.0 - fy),
        (1.0 - fx) * fy,
        fx * fy,
    ];
    (i0, j0, weights)
}

/// [`neighbours`] for a position whose four pixels lie inside the grid, and whether they do:
/// the same pixels and weights when they do, without the wraps.
#[inline(always)]
fn inner_neighbours(u: f64, v: f64, w: usize, h: usize) -> ([u32; 4], [f32; 4], bool) {
    let (i0, j0, weights) = corner(u, v);
    let (i0, j0) = (i0 as u32, j0 as u32);
    let (w, h) = (w as u32, h as u32);
    // Negative columns and rows are large as unsigned numbers.
    let inner = (i0 < w - 1) & (j0 < h - 1);
    let first = j0.wrapping_mul(w).wrapping_add(i0);
    (
        [
            first,
            first.wrapping_add(1),
            first.wrapping_add(w),
            first.wrapping_add(w + 1),
        ],
        weights,
        inner,
    )
}

/// The nearest target pixel of continuous position `(u, v)`, `u ∈ [0, W)`, `v ∈ [0, H]` (as
/// [`neighbours`]).
#[inline(always)]
pub(super) fn nearest(u: f64, v: f64, w: usize, h: usize) -> u32 {
    let (wi, hi) = (w as i32, h as i32);
    let i = floor_i32(u);
    let i = if i >= wi { i.wrapping_sub(wi) } else { i };
    let j = floor_i32(v).clamp(0, hi - 1);
    j.wrapping_mul(wi).wrapping_add(i) as u32
}

/// `floor(x)` for `|x| < 2³¹` (any value for NaN), without libm's software `floor` and without a
/// saturating float-to-integer conversion, so loops over points vectorize.
#[inline(always)]
pub(super) fn floor_i32(x: f64) -> i32 {
    // Adding 1.5·2⁵² rounds to an integer, which the low bits then hold in two's complement.
    const ROUND: f64 = 6_755_399_441_055_744.0;
    let t = (x + ROUND).to_bits() as i32;
    t.wrapping_sub(i32::from(f64::from(t) > x))
}

/// Which pass over the source a tile's footprints are for.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stage {
    /// Only the z-buffer (first pass of the hard and softmax modes).
    NearestDepth,
    /// Weights and features (and, for the soft mode, the z-buffer).
    Accumulate,
}

/// One splat's inputs. The source is cut into tiles — row segments of up to [`TILE`] pixels,
/// column block by column block, top row first — and each tile's points go through
/// [`Pass::footprints`] (where they land, with their weights: independent per tile), then
/// [`Pass::scatter`] per group of channels (and `Σ w`), tile after tile: every target pixel sums
/// its contributions in the same order however the work is shared out.
pub(crate) struct Pass<'s> {
    pub(super) source: FeatureMapRef<'s>,
    pub(super) depth: &'s [f32],
    pub(super) warp: Warp,
    pub(super) options: SplatOptions,
    pub(super) target_width: usize,
    pub(super) target_height: usize,
    /// Supersampled ([`super::splat_supersampled`]): the spacing beyond which pixels split.
    pub(super) spacing: Option<f64>,
}

impl Pass<'_> {
    /// The hard and softmax z-buffers weigh points against the finished z-buffer, so they take a
    /// first pass that only fills it.
    pub(crate) fn needs_nearest_depth(&self) -> bool {
        !matches!(self.options.zbuffer, ZBuffer::Soft { .. })
    }

    /// The ε of the normalization.
    pub(crate) fn epsilon(&self) -> f32 {
        self.options.epsilon
    }

    /// Number of tiles.
    pub(crate) fn tiles(&self) -> usize {
        let (w, h) = (self.source.width(), self.source.height());
        match self.spacing {
            None => w.div_ceil(TILE) * h,
            Some(_) => w.div_ceil(SUPERSAMPLED_COLUMNS) * h.div_ceil(2),
        }
    }

    /// Where the points of `tile` land, with their full weights for [`Stage::Accumulate`] (which
    /// reads the z-buffer of a finished [`Stage::NearestDepth`] pass for the hard and softmax
    /// modes); `fp` is overwritten.
    pub(crate) fn footprints(
        &self,
        tile: usize,
        fp: &mut Footprints,
        rows: &mut Rows,
        zbuf: &[f32],
        stage: Stage,
    ) {
        fp.stats = SplatStats::default();
        if let Some(spacing) = self.spacing {
            let n = self.supersampled_points(tile, fp, rows, spacing, stage);
            let (u, v) = (&rows.point_u[..n], &rows.point_v[..n]);
            self.land(fp, (u, v), n);
            self.validate(fp, &rows.point_distance, &rows.point_depth[..n], stage);
        } else {
            let (sw, sh) = (self.source.width(), self.source.height());
            let (block, j) = (tile / sh, tile % sh);
            let i0 = block * TILE;
            let n = TILE.min(sw - i0);
            fp.len = n;
            self.longitudes(rows, i0, n, false);
            let row = j * sw + i0;
            let depth = &self.depth[row..row + n];
            self.warp.map_row(
                (&rows.sin_lon, &rows.cos_lon),
                math::sin_cos(self.warp.source().lat_of_v(j as f64 + 0.5)),
                depth,
                (&mut rows.u, &mut rows.v, &mut rows.distance),
            );
            self.land(fp, (&rows.u, &rows.v), n);
            for (k, source) in fp.source[..n].iter_mut().enumerate() {
                *source = (row + k) as u32;
            }
            self.validate(fp, &rows.distance, depth, stage);
            let before = fp.ok[..n].iter().filter(|&&ok| ok).count();
            self.features_ok(row, &mut fp.ok[..n]);
            if stage == Stage::Accumulate {
                fp.stats.bad_feature += before - fp.ok[..n].iter().filter(|&&ok| ok).count();
            }
        }
        let n = fp.len;
        let mut live = 0;
        for (k, &ok) in fp.ok[..n].iter().enumerate() {
            fp.live[live] = k as u16;
            live += usize::from(ok);
        }
        fp.live_count = live;
        if stage == Stage::Accumulate {
            self.weigh(fp, zbuf);
            // A run starts wherever a live point's four pixels differ from the previous one's.
            let mut count = 0;
            let mut previous = [u32::MAX; 4];
            for (m, &k) in fp.live[..live].iter().enumerate() {
                let index = fp.index[usize::from(k)];
                fp.run_start[count] = m as u16;
                count += usize::from(index != previous);
                previous = index;
            }
            fp.run_start[count] = live as u16;
            fp.run_count = count;
        }
    }

    /// The caches of the longitudes of the `n` columns from `i0`: their centres, and supersampled
    /// the quarters left and right of them ([`Rows::sin_lon`]).
    fn longitudes(&self, rows: &mut Rows, i0: usize, n: usize, supersampled: bool) {
        let sw = self.source.width();
        if rows.lon_key == (i0, sw, supersampled) {
            return;
        }
        let grid = self.warp.source();
        let offsets: &[f64] = if supersampled {
            &[0.5, 0.25, 0.75]
        } else {
            &[0.5]
        };
        for (q, &offset) in offsets.iter().enumerate() {
            for k in 0..n {
                (rows.sin_lon[q * n + k], rows.cos_lon[q * n + k]) =
                    math::sin_cos(grid.lon_of_u((i0 + k) as f64 + offset));
            }
        }
        rows.lon_key = (i0, sw, supersampled);
    }

    /// The target pixels and bilinear weights of the tile's `n` points at `(u, v)`.
    fn land(&self, fp: &mut Footprints, (u, v): (&[f64], &[f64]), n: usize) {
        let (tw, th) = (self.target_width, self.target_height);
        fp.len = n;
        // `ok` marks the points whose four pixels lie inside the grid (it is set for its own
        // purpose later).
        for k in 0..n {
            let (u, v) = (u[k], v[k]);
            fp.nearest[k] = nearest(u, v, tw, th);
            (fp.index[k], fp.bilinear[k], fp.ok[k]) = inner_neighbours(u, v, tw, th);
        }
        // Points whose four pixels cross the seam or a pole (a few columns and rows): again,
        // with the wraps.
        for k in 0..n {
            if !fp.ok[k] {
                fp.index[k] = neighbours(u[k], v[k], tw, th).0;
            }
        }
    }

    /// The points of supersampled `tile` (two rows of up to [`SUPERSAMPLED_COLUMNS`] source
    /// pixels), written to `rows.point_*` and `fp.source`/`fp.scale`; returns their number. Each
    /// pixel with a valid depth and features (the others are counted) is split along the axes
    /// where its centre lands more than `spacing` target pixels from its neighbours' (module
    /// docs): the unsplit centres first, then the split pixels' points, row by row.
    fn supersampled_points(
        &self,
        tile: usize,
        fp: &mut Footprints,
        rows: &mut Rows,
        spacing: f64,
        stage: Stage,
    ) -> usize {
        const COLUMNS: usize = SUPERSAMPLED_COLUMNS;
        let (sw, sh) = (self.source.width(), self.source.height());
        let grid = self.warp.source();
        let pairs = sh.div_ceil(2);
        let (block, pair) = (tile / pairs, tile % pairs);
        let (i0, j0) = (block * COLUMNS, 2 * pair);
        let n = COLUMNS.min(sw - i0);
        let height = 2.min(sh - j0);
        self.longitudes(rows, i0, n, true);
        let mut good = [false; 2 * COLUMNS];
        let (mut bad_depth, mut bad_feature) = (0, 0);
        for r in 0..height {
            let row = (j0 + r) * sw + i0;
            let depth = &self.depth[row..row + n];
            self.warp.map_row(
                (&rows.sin_lon, &rows.cos_lon),
                math::sin_cos(grid.lat_of_v((j0 + r) as f64 + 0.5)),
                depth,
                (
                    &mut rows.u[r * n..],
                    &mut rows.v[r * n..],
                    &mut rows.distance[r * n..],
                ),
            );
            let good = &mut good[r * n..(r + 1) * n];
            for (ok, &d) in good.iter_mut().zip(depth) {
                // NaN fails every comparison.
                *ok = d > 0.0 && d < f32::INFINITY;
            }
            bad_depth += good.iter().filter(|&&ok| !ok).count();
            let before = good.iter().filter(|&&ok| ok).count();
            self.features_ok(row, good);
            bad_feature += before - good.iter().filter(|&&ok| ok).count();
        }
        if stage == Stage::Accumulate {
            fp.stats.bad_depth += bad_depth;
            fp.stats.bad_feature += bad_feature;
        }
        // Squared target distances from each pixel's centre to its neighbours' along each axis:
        // the nearer of left and right (so a depth edge on one side does not count), and the
        // pair's other row; infinite, and then not counted, where either does not land.
        let tw = self.target_width as f64;
        let pixels = height * n;
        let mut landed = [false; 2 * COLUMNS];
        for (p, landed) in landed[..pixels].iter_mut().enumerate() {
            *landed = good[p] & (Warp::MIN_DISTANCE..f64::INFINITY).contains(&rows.distance[p]);
        }
        let apart = |a: usize, b: usize| {
            let du = (rows.u[a] - rows.u[b]).abs();
            let du = if du > tw / 2.0 { tw - du } else { du };
            let dv = rows.v[a] - rows.v[b];
            let d2 = du * du + dv * dv;
            if landed[a] & landed[b] {
                d2
            } else {
                f64::INFINITY
            }
        };
        let limit = spacing * spacing;
        let mut split = [(false, false); 2 * COLUMNS];
        for r in 0..height {
            for k in 0..n {
                let p = r * n + k;
                let left = if k > 0 {
                    apart(p, p - 1)
                } else {
                    f64::INFINITY
                };
                let right = if k + 1 < n {
                    apart(p, p + 1)
                } else {
                    f64::INFINITY
                };
                let across = left.min(right);
                let down = if height == 2 {
                    apart(p, (1 - r) * n + k)
                } else {
                    f64::INFINITY
                };
                split[p] = (
                    (across > limit) & (across < f64::INFINITY),
                    (down > limit) & (down < f64::INFINITY),
                );
            }
        }
        // The unsplit pixels' centres.
        let mut m = 0;
        for p in 0..pixels {
            let (r, k) = (p / n, p % n);
            let source = (j0 + r) * sw + i0 + k;
            rows.point_u[m] = rows.u[p];
            rows.point_v[m] = rows.v[p];
            rows.point_distance[m] = rows.distance[p];
            rows.point_depth[m] = self.depth[source];
            fp.source[m] = source as u32;
            fp.scale[m] = 4.0;
            m += usize::from(good[p] & (split[p] == (false, false)));
        }
        // The split pixels' points, a row of points at a time (so that neighbours follow each
        // other): the quarter above the centre, then below it, for those split across rows,
        // else the centre's row; in each, the quarters left and right of the centre for those
        // split across columns, else the centre. Their longitudes and latitudes are the 2×
        // upsampled grid's, so they land where its points do.
        for r in 0..height {
            let j = (j0 + r) as f64;
            for (v, down) in [(j + 0.25, true), (j + 0.75, true), (j + 0.5, false)] {
                let first = m;
                for k in 0..n {
                    let p = r * n + k;
                    let (split_x, split_y) = split[p];
                    if !good[p] || split_y != down || !(split_x || split_y) {
                        continue;
                    }
                    let source = (j0 + r) * sw + i0 + k;
                    let scale = if split_x && split_y { 1.0 } else { 2.0 };
                    let columns = if split_x { [n + k, 2 * n + k] } else { [k, k] };
                    for &c in &columns[..1 + usize::from(split_x)] {
                        rows.gather_sin[m] = rows.sin_lon[c];
                        rows.gather_cos[m] = rows.cos_lon[c];
                        rows.point_depth[m] = self.depth[source];
                        fp.source[m] = source as u32;
                        fp.scale[m] = scale;
                        m += 1;
                    }
                }
                self.warp.map_row(
                    (&rows.gather_sin[first..m], &rows.gather_cos[first..m]),
                    math::sin_cos(grid.lat_of_v(v)),
                    &rows.point_depth[first..m],
                    (
                        &mut rows.point_u[first..],
                        &mut rows.point_v[first..],
                        &mut rows.point_distance[first..],
                    ),
                );
            }
        }
        m
    }

    /// Marks the tile's points that are splatted in `fp.ok` (a depth that is finite and positive,
    /// a point away from the target camera) and sets their z-buffer depths from their target
    /// `distance` or source `depth`. Without branches per point.
    fn validate(&self, fp: &mut Footprints, distance: &[f64], depth: &[f32], stage: Stage) {
        let n = depth.len();
        let (mut bad_depth, mut at_camera) = (0, 0);
        for (k, &d) in depth.iter().enumerate() {
            let distance = distance[k];
            // NaN fails every comparison.
            let good_depth = d > 0.0 && d < f32::INFINITY;
            let away = (Warp::MIN_DISTANCE..f64::INFINITY).contains(&distance);
            bad_depth += usize::from(!good_depth);
            at_camera += usize::from(good_depth & !away);
            fp.ok[k] = good_depth & away;
            fp.depth[k] = match self.options.weight_depth {
                WeightDepth::Target => distance as f32,
                WeightDepth::Source => d,
            };
        }
        if self.options.zbuffer == ZBuffer::Hard {
            for k in 0..n {
                fp.index[k] = [fp.nearest[k]; 4];
                fp.bilinear[k] = [1.0, 0.0, 0.0, 0.0];
            }
        }
        if stage == Stage::Accumulate {
            fp.stats.bad_depth += bad_depth;
            fp.stats.at_camera += at_camera;
        }
    }

    /// Clears `ok` for the pixels of the source row segment from pixel `start` that have a
    /// feature outside `±MAX_FEATURE` (or NaN). Each channel's values are read contiguously,
    /// without branches.
    fn features_ok(&self, start: usize, ok: &mut [bool]) {
        let src = self.source.as_slice();
        let plane = self.source.plane_len();
        let n = ok.len();
        // Eight channels at a time, their rows read side by side, every test evaluated (no
        // early exit), so the loop vectorizes.
        let channels = self.source.channels();
        for first in (0..channels).step_by(8) {
            let rows: [&[f32]; 8] = core::array::from_fn(|lane| {
                let c = (first + lane).min(channels - 1);
                &src[c * plane + start..][..n]
            });
            for (k, ok) in ok.iter_mut().enumerate() {
                // NaN fails the comparison.
                *ok &= rows
                    .iter()
                    .fold(true, |good, row| good & (row[k].abs() <= MAX_FEATURE));
            }
        }
    }

    /// Turns the bilinear weights of the live points into the full weights `w = b·z(D)`.
    fn weigh(&self, fp: &mut Footprints, zbuf: &[f32]) {
        let live = &fp.live[..fp.live_count];
        fp.stats.splatted += live.len();
        // Subnormal weights have too few bits for the ratio Σw·F / Σw to stay exact; the bilinear
        // weights are never negative, so zero ones stay zero.
        let flush = |w: f32| if w < f32::MIN_POSITIVE { 0.0 } else { w };
        match self.options.zbuffer {
            ZBuffer::Soft { d_max } => {
                // The soft weight depends on the point alone: one exponential for its four pixels.
                for &k in live {
                    let k = usize::from(k);
                    let soft = math::expf(-fp.depth[k] / d_max);
                    fp.bilinear[k] = fp.bilinear[k].map(|b| flush(b * soft));
                }
            }
            ZBuffer::Softmax { temperature } => {
                for &k in live {
                    let k = usize::from(k);
                    let d = fp.depth[k];
                    for (&index, b) in fp.index[k].iter().zip(fp.bilinear[k].iter_mut()) {
                        if *b > 0.0 {
                            let near = zbuf[index as usize];
                            *b = flush(*b * math::expf(-(d - near).max(0.0) / temperature));
                        }
                    }
                }
            }
            ZBuffer::Hard => {
                for &k in live {
                    let k = usize::from(k);
                    let front = fp.depth[k] <= zbuf[fp.index[k][0] as usize];
                    fp.bilinear[k][0] = f32::from(u8::from(front));
                }
            }
        }
        if self.spacing.is_some() {
            // Each point's share of its pixel's weight (at least 1: nothing becomes subnormal).
            for &k in live {
                let k = usize::from(k);
                let scale = fp.scale[k];
                fp.bilinear[k] = fp.bilinear[k].map(|b| b * scale);
            }
        }
    }

    /// Takes the tile's depths into the z-buffer minimum (the first pass of the hard and softmax
    /// modes; for the soft mode, along with the weights).
    pub(crate) fn nearest_depth(&self, fp: &Footprints, zbuf: &mut [f32]) {
        for &k in &fp.live[..fp.live_count] {
            let k = usize::from(k);
            let z = &mut zbuf[fp.nearest[k] as usize];
            *z = z.min(fp.depth[k]);
        }
    }

    /// Scatters the channels `first..first + g` of the tile into `planes`, their `g` target planes,
    /// and with `WEIGHTS` its weights into `Σ w` (`g` plus one for the weights at most `G`). Each
    /// point's channels are gathered into `G` lanes (after `Σ w`'s lane, its value 1, if any),
    /// so its weighted values are summed as `G`-wide vectors. Consecutive points often share
    /// their four target pixels (the source is usually denser than the target): such runs are
    /// summed in registers and written once, and when the next run lies one column to the right,
    /// the two pixels they share carry over in registers too. Every value (and `Σ w`) is the same
    /// sum, in the same order, whichever group it is scattered with.
    pub(crate) fn scatter<const G: usize, const WEIGHTS: bool>(
        &self,
        fp: &Footprints,
        first: usize,
        planes: &mut [f32],
        weights: &mut [f32],
    ) {
        if self.spacing.is_some() {
            self.scatter_points::<G, WEIGHTS, true>(fp, first, planes, weights);
        } else {
            self.scatter_points::<G, WEIGHTS, false>(fp, first, planes, weights);
        }
    }

    /// [`Pass::scatter`], the features of point `k` read at its source pixel `fp.source[k]`
    /// (`GATHER`: supersampled tiles) or at pixel `k` of the tile's row segment.
    fn scatter_points<const G: usize, const WEIGHTS: bool, const GATHER: bool>(
        &self,
        fp: &Footprints,
        first: usize,
        planes: &mut [f32],
        weights: &mut [f32],
    ) {
        let plane = self.source.plane_len();
        let target_plane = self.target_width * self.target_height;
        let g = planes.len() / target_plane;
        let live = &fp.live[..fp.live_count];
        let Some(&k0) = live.first() else {
            return;
        };
        let (start, len) = if GATHER {
            (0, plane)
        } else {
            (
                fp.source[usize::from(k0)] as usize - usize::from(k0),
                fp.len,
            )
        };
        let src = self.source.as_slice();
        // With the weights, lane 0 holds their 1 and the channels follow.
        let skip = usize::from(WEIGHTS);
        // The tile's row of each lane's channel (lanes past the channels read channel 0 and go
        // unused, as does lane 0's with the weights).
        let rows: [&[f32]; G] = core::array::from_fn(|lane| {
            let c = if (skip..skip + g).contains(&lane) {
                first + lane - skip
            } else {
                0
            };
            &src[c * plane + start..][..len]
        });
        let mut flush = |i: u32, sum: [f32; G]| {
            add_pixel::<G, WEIGHTS>(planes, target_plane, weights, i as usize, sum);
        };
        let runs = &fp.run_start[..=fp.run_count];
        // The sums of the previous run's right-hand pixels (above, below), when they are this
        // run's left-hand ones (the run moved one column to the right).
        let (mut above, mut below) = ([0.0f32; G], [0.0f32; G]);
        for r in 0..fp.run_count {
            let (a, b) = (usize::from(runs[r]), usize::from(runs[r + 1]));
            let (mut s0, mut s1, mut s2, mut s3) = (above, [0.0; G], below, [0.0; G]);
            for &k in &live[a..b] {
                let k = usize::from(k);
                let at = if GATHER { fp.source[k] as usize } else { k };
                let x: [f32; G] = core::array::from_fn(|lane| {
                    if WEIGHTS && lane == 0 {
                        1.0
                    } else {
                        rows[lane][at]
                    }
                });
                let [w0, w1, w2, w3] = fp.bilinear[k];
                for lane in 0..G {
                    s0[lane] += w0 * x[lane];
                    s1[lane] += w1 * x[lane];
                    s2[lane] += w2 * x[lane];
                    s3[lane] += w3 * x[lane];
                }
            }
            let [i0, i1, i2, i3] = fp.index[usize::from(live[a])];
            let shifted = r + 1 < fp.run_count && {
                let next = fp.index[usize::from(live[b])];
                next[0] == i1 && next[2] == i3
            };
            flush(i0, s0);
            flush(i2, s2);
            if shifted {
                (above, below) = (s1, s3);
            } else {
                flush(i1, s1);
                flush(i3, s3);
                (above, below) = ([0.0; G], [0.0; G]);
            }
        }
    }
}

/// Adds one run's sums at target pixel `i`: to the planes, and lane 0 to `Σ w` with `WEIGHTS`.
#[inline(always)]
fn add_pixel<const G: usize, const WEIGHTS: bool>(
    planes: &mut [f32],
    target_plane: usize,
    weights: &mut [f32],
    i: usize,
    sum: [f32; G],
) {
    let skip = usize::from(WEIGHTS);
    for (out, s) in planes.chunks_exact_mut(target_plane).zip(&sum[skip..]) {
        out[i] += s;
    }
    if WEIGHTS {
        weights[i] += sum[0];
    }
}

/// Channels scattered together (the lanes of [`Pass::scatter`]): 8, or 4 for up to 4 channels.
pub(crate) const GROUP: usize = 8;

/// Whether `Σ w` rides in a spare lane of the last group of a `channels`-channel target
/// (otherwise it is scattered on its own).
pub(crate) fn weights_ride_along(channels: usize) -> bool {
    let last = channels - (channels - 1) / GROUP * GROUP;
    last != 4 && last != GROUP
}

/// Scatters one group of channels (`planes`, up to [`GROUP`] planes, or none) of the tile, and
/// `Σ w` with it when given, in as few lanes as they fit.
pub(crate) fn scatter_group(
    pass: &Pass<'_>,
    fp: &Footprints,
    group: usize,
    planes: &mut [f32],
    weights: Option<&mut [f32]>,
) {
    let first = group * GROUP;
    let g = planes.len() / (pass.target_width * pass.target_height);
    match (g, weights) {
        (0, Some(weights)) => pass.scatter::<1, true>(fp, first, planes, weights),
        (0..=3, Some(weights)) => pass.scatter::<4, true>(fp, first, planes, weights),
        (_, Some(weights)) => pass.scatter::<GROUP, true>(fp, first, planes, weights),
        (0..=4, None) => pass.scatter::<4, false>(fp, first, planes, &mut []),
        (_, None) => pass.scatter::<GROUP, false>(fp, first, planes, &mut []),
    }
}

/// Scatters the tile into `Σ w` and every channel of `target` (`C` planes), in groups of
/// [`GROUP`].
pub(crate) fn scatter_all(
    pass: &Pass<'_>,
    fp: &Footprints,
    target: &mut [f32],
    weights: &mut [f32],
) {
    let plane = weights.len();
    let groups = target.len().div_ceil(GROUP * plane);
    let ride = weights_ride_along(target.len() / plane);
    let mut weights = Some(weights);
    for (k, planes) in target.chunks_mut(GROUP * plane).enumerate() {
        let with = if ride && k + 1 == groups {
            weights.take()
        } else {
            None
        };
        scatter_group(pass, fp, k, planes, with);
    }
    if let Some(weights) = weights {
        scatter_group(pass, fp, 0, &mut [], Some(weights));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pole_neighbours_cross_to_the_opposite_column() {
        // Position just above the first row centre in column 1 of an 8×4 grid.
        let (index, b) = neighbours(1.5, 0.25, 8, 4);
        assert_eq!(index[0], 5, "row −1, column 1 is row 0, column 5");
        assert_eq!(index[2], 1);
        assert!((b.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        let (index, _) = neighbours(7.9, 3.9, 8, 4);
        assert_eq!(index, [3 * 8 + 7, 3 * 8, 3 * 8 + 3, 3 * 8 + 4]);
    }

    /// The neighbours by the plain definition: floor, pole crossing, `rem_euclid` around the seam.
    fn neighbours_by_definition(u: f64, v: f64, w: usize, h: usize) -> ([u32; 4], [f32; 4]) {
        let (x, y) = (u - 0.5, v - 0.5);
        let (i0, j0) = (math::floor(x) as i64, math::floor(y) as i64);
        let (fx, fy) = ((x - i0 as f64) as f32, (y - j0 as f64) as f32);
        let (wi, hi) = (w as i64, h as i64);
        let at = |i: i64, j: i64| -> u32 {
            let (i, j) = if j < 0 {
                (i + wi / 2, -1 - j)
            } else if j >= hi {
                (i + wi / 2, 2 * hi - 1 - j)
            } else {
                (i, j)
            };
            (j * wi + i.rem_euclid(wi)) as u32
        };
        let index = [
            at(i0, j0),
            at(i0 + 1, j0),
            at(i0, j0 + 1),
            at(i0 + 1, j0 + 1),
        ];
        let b = [
            (1.0 - fx) * (1.0 - fy),
            fx * (1.0 - fy),
            (1.0 - fx) * fy,
            fx * fy,
        ];
        (index, b)
    }

    #[test]
    fn branchless_neighbours_agree_with_the_definition_over_the_grid() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut unit = || (math::xorshift(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
        for (w, h) in [(2, 1), (8, 4), (512, 256), (65_536, 32_768)] {
            let (wf, hf) = (w as f64, h as f64);
            // Edges, pixel centres and boundaries, and random positions.
            let edges = [
                (0.0, 0.0),
                (wf - 1e-9, hf),
                (0.5, 0.5),
                (wf - 0.5, hf - 0.5),
            ];
            let more = [
                (0.0, hf),
                (wf - 1e-7, 0.0),
                (1.0, 1.0),
                (wf / 2.0, hf / 2.0),
            ];
            let random = (0..40_000).map(|n| {
                let (a, b) = (unit() * wf, unit() * hf);
                if n % 2 == 0 {
                    (a, b)
                } else {
                    (math::floor(a) + 0.5, math::floor(b) + 0.5)
                }
            });
            for (u, v) in edges.into_iter().chain(more).chain(random) {
                let u = if u >= wf { u - wf } else { u };
                let (index, b) = neighbours(u, v, w, h);
                let (want_index, want_b) = neighbours_by_definition(u, v, w, h);
                assert_eq!(index, want_index, "({u}, {v}) on {w}×{h}");
                assert_eq!(b.map(f32::to_bits), want_b.map(f32::to_bits));
                let i = (math::floor(u) as i64).rem_euclid(w as i64);
                let j = (math::floor(v) as i64).clamp(0, h as i64 - 1);
                assert_eq!(nearest(u, v, w, h), (j * w as i64 + i) as u32);
            }
        }
    }

    #[test]
    fn options_are_validated() {
        let bad = [
            (
                SplatOptions {
                    zbuffer: ZBuffer::Soft { d_max: 0.0 },
                    ..Default::default()
                },
                Error::OutOfRange(Param::DMax),
            ),
            (
                SplatOptions {
                    zbuffer: ZBuffer::Softmax {
                        temperature: f32::NAN,
                    },
                    ..Default::default()
                },
                Error::NonFinite(Param::Temperature),
            ),
            (
                SplatOptions {
                    epsilon: -1.0,
                    ..Default::default()
                },
                Error::OutOfRange(Param::Epsilon),
            ),
        ];
        for (options, error) in bad {
            assert_eq!(check_options(&options), Err(error), "{options:?}");
        }
    }
}
