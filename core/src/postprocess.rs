//! Layout post-processing: boundary map B and corner map C → a Manhattan room, in the spirit of
//! HorizonNet's and LayoutNet's post-processing (one implementation for the browser, the command
//! line and the tests).
//!
//! Steps and parameters ([`FitOptions`], defaults in parentheses):
//! 1. The ceiling–wall rows are the path across the columns through B's channel 1 over the upper
//!    half with the greatest sum of values, where a step of more than two rows (at 128) between
//!    neighbouring columns costs `boundary_jump` (default 3); the floor–wall rows the same
//!    through channel 2 over the lower half. Each row is refined to sub-pixel by a parabola
//!    through it and its neighbours. A boundary is a continuous curve that jumps only where one
//!    wall hides another, so the path does not leave it for a short bright detection elsewhere
//!    in the column (a smoke detector's rim on the real bedroom's ceiling, taken per column, was
//!    a wall at twice the distance). Columns whose floor value is below `min_boundary` (default
//!    0.1) are ignored.
//! 2. Wall–wall candidates are peaks of `max_v C + max_v B₀` (corner map plus the wall–wall
//!    channel), found with circular non-maximum suppression over `nms_radius` (default W/64, at
//!    least 2) columns down to `min_candidate` (default 0.2), refined to sub-pixel.
//! 3. Every column's floor point is placed on the floor plane with the camera height `h`
//!    (a required input: without it the layout is only known up to scale; the command line
//!    assumes 1.6 m): `ρ = h / tan(−θ_floor)`. The ceiling height is the median of
//!    `ρ·tan θ_ceiling` over the columns that show both boundaries (when none does, the ceiling is
//!    as far above the camera as the floor is below it), and with it every column's ceiling
//!    point `ρ = z_c / tan θ_ceiling`. [`WallsFrom`] says which points place the walls: by
//!    default the ceiling's where it is seen, because furniture against a wall hides its floor
//!    line far more often than anything hides its ceiling line (HorizonNet places its walls from
//!    the ceiling boundary for the same reason).
//! 4. For a set of wall–wall columns: the Manhattan frame's rotation is the median, over wall
//!    segments, of their principal direction modulo 90°. Each wall segment (columns between
//!    consecutive wall–wall columns, minus `margin` (default 2) columns at each end) votes for an
//!    axis-aligned line: the orientation with the smaller median absolute deviation, at the
//!    median offset.
//! 5. Consecutive walls must alternate orientation: two parallel neighbours with offsets closer than
//!    `merge_distance` (default 0.15 m) merge; otherwise a perpendicular wall is inserted through the
//!    nearer wall's end on the boundary ray (the occluded connection). Adjacent walls intersect
//!    into corners.
//! 6. Model selection: the simplest room that explains the boundaries. A room costs its misfit —
//!    over every column and both boundaries, the peak strength times the squared row error in
//!    units of 2 rows at 128 (H/64), capped at 1 — plus `corner_cost · W` (default 0.01 · W)
//!    per corner, less half a candidate's peak strength for each candidate it uses: a corner
//!    without a peak pays in full, so a wall split or a notch must explain enough columns to
//!    pay for itself. Starting from the candidates at or above `min_corner` (default 0.5), the
//!    candidate whose toggle lowers the cost most is toggled until none does. If no set gives
//!    a valid simple room around the camera, a cuboid is fitted instead (the median offsets of
//!    the columns facing ±X and ±Y), and [`FittedLayout::cuboid_fallback`] says so.
//! 7. Refinement ([`FitOptions::refine`], on by default): the votes of steps 3–4 take one point
//!    per column, and a row off by a fraction of a pixel near the horizon is a wall tens of
//!    centimetres away. So the chosen room's walls, its ceiling height and its Manhattan turn are
//!    moved, one at a time by steps from 4 cm down to 5 mm, while the sum of the boundary maps
//!    along the room's projected ceiling–wall and floor–wall lines grows, the floor's values at
//!    half weight (as LayoutNet scores its layouts by the maps along them). The corners stay
//!    those the selection chose, but a notch the maps do not support shrinks.
//!    [`fit_layout_views`] refines the consensus room only.
//!
//! Measured on the held-out synthetic rooms at 128×256 and on the real bedroom fixture
//! (`models/MODEL_CARD.md`): the ceiling placement and the selection halve the corner error;
//! the refinement lifts the bedroom's 3D IoU from 0.82 to 0.90.
//!
//! Layout quality measures (IoU, corner errors) are in [`crate::layout_metrics`].

use alloc::vec::Vec;

use glam::DVec2;

use crate::error::{self, Buffer, FitFault, Param, finite};
use crate::room::ray_hit;
use crate::{
    CameraHeight, Equirect, Error, FeatureMapRef, MAX_CORNERS, Room, layout_metrics, math,
};

/// Fewest columns that must show the floor boundary for a fit.
const MIN_FLOOR_COLUMNS: usize = 16;

/// Most wall–wall candidates the model selection considers (the strongest).
const MAX_CANDIDATES: usize = 32;

/// A boundary row off by this fraction of the map's height (2 rows at 128) counts as fully
/// unexplained in the model selection; nearer, quadratically less.
const MISFIT_ROWS: f64 = 2.0 / 128.0;

/// Parameters of [`fit_layout`] (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitOptions {
    /// Columns whose floor-boundary peak is below this are ignored.
    pub min_boundary: f32,
    /// Smallest wall–wall peak (corner map plus wall–wall channel, so in `[0, 2]`) that starts
    /// the model selection as a corner.
    pub min_corner: f32,
    /// Non-maximum suppression radius, columns; `None` (the default) means `max(W/64, 2)`.
    pub nms_radius: Option<core::num::NonZeroUsize>,
    /// Columns skipped at each end of a wall segment.
    pub margin: usize,
    /// Parallel neighbouring walls closer than this (metres at the camera height) are one wall.
    pub merge_distance: f64,
    /// Which boundary places the walls.
    pub walls_from: WallsFrom,
    /// Smallest wall–wall peak that the model selection may add as a corner.
    pub min_candidate: f32,
    /// Cost of one corner of the room in the model selection, as a fraction of the columns
    /// (a corner must explain this share of badly fitted columns to be kept); `0` turns the
    /// selection off and keeps the peaks at or above `min_corner` as they are.
    pub corner_cost: f64,
    /// Cost of a jump in a boundary's path across the columns, in units of map value per 256
    /// columns (so the same fraction of the turn at every map size): the
    /// ceiling–wall and floor–wall rows are the path through each half of the map with the
    /// greatest sum of values, where a step of more than [`PATH_STEP_ROWS`] rows (at 128) between
    /// neighbouring columns costs this much. A wall's boundary is a continuous curve that jumps
    /// only where one wall hides another, so a short bright detection off the curve (a ceiling
    /// lamp, a smoke detector) is not taken for a far wall. `0` takes each column's maximum.
    pub boundary_jump: f32,
    /// Whether the chosen room is refined to the boundary maps (step 7 of the module docs):
    /// its walls, ceiling height and turn moved while the sum of the ceiling–wall and floor–wall
    /// maps along its projected boundaries grows.
    pub refine: bool,
}

/// The largest row step, at a map height of 128, that a boundary's path takes between
/// neighbouring columns for free ([`FitOptions::boundary_jump`]): a ceiling–wall curve of a
/// wall a third of a metre from a camera a metre below the ceiling climbs about one row per
/// column at 128×256.
pub const PATH_STEP_ROWS: f64 = 2.0;

/// The boundary whose per-column points the walls are fitted to.
///
/// The floor–wall boundary gives the distance from the camera height alone, but furniture
/// standing against a wall hides it; the ceiling–wall boundary is rarely hidden and gives the
/// distance once the ceiling height is known (from the columns where both are seen).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallsFrom {
    /// The floor–wall boundary.
    Floor,
    /// The ceiling–wall boundary where it is seen, the floor–wall boundary elsewhere.
    Ceiling,
    /// Both: every column votes with each boundary it shows.
    Both,
}

impl Default for FitOptions {
    fn default() -> Self {
        Self {
            min_boundary: 0.1,
            min_corner: 0.5,
            nms_radius: None,
            margin: 2,
            merge_distance: 0.15,
            walls_from: WallsFrom::Ceiling,
            min_candidate: 0.2,
            corner_cost: 0.01,
            boundary_jump: 3.0,
            refine: true,
        }
    }
}

/// The room recovered from layout maps.
#[derive(Clone, Debug)]
pub struct FittedLayout {
    /// The room in the camera frame.
    pub room: Room,
    /// Mean boundary and corner peak strength over what the fit used, in `[0, 1]`.
    pub confidence: f64,
    /// True when the general fit failed and the cuboid fallback was used.
    pub cuboid_fallback: bool,
    /// For a room chosen by [`fit_layout_views`] among several views' rooms, its mean 3D IoU
    /// with the others (how much the views agree); `None` for a single fit.
    pub agreement: Option<f64>,
}

/// Sub-pixel offset of a peak from a parabola through three samples.
fn parabola(a: f32, b: f32, c: f32) -> f64 {
    let denom = f64::from(a) - 2.0 * f64::from(b) + f64::from(c);
    if math::abs(denom) < 1e-12 {
        0.0
    } else {
        (0.5 * (f64::from(a) - f64::from(c)) / denom).clamp(-0.5, 0.5)
    }
}

/// A wall line in the Manhattan frame: `x = offset` (`along_y`) or `y = offset`.
#[derive(Clone, Copy, Debug)]
struct Line {
    along_y: bool,
    offset: f64,
}

/// A map value as the fit reads it: in `[0, 1]`, and `0` where it is not finite.
fn clean(x: f32) -> f32 {
    if x.is_finite() {
        x.clamp(0.0, 1.0)
    } else {
        0.0
    }
}

/// `angle` folded into `[−45°, 45°)`: a Manhattan frame's turn, whichever wall gave it.
fn quarter_turn(angle: f64) -> f64 {
    math::rem_euclid(angle + math::FRAC_PI_4, math::FRAC_PI_2) - math::FRAC_PI_4
}

fn median(xs: &mut [f64]) -> f64 {
    xs.sort_unstable_by(f64::total_cmp);
    let n = xs.len();
    if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    }
}

fn intersect(a: Line, b: Line) -> DVec2 {
    if a.along_y {
        DVec2::new(a.offset, b.offset)
    } else {
        DVec2::new(b.offset, a.offset)
    }
}

/// Fits a Manhattan room to a boundary map `boundary` (3 channels: wall–wall, ceiling–wall,
/// floor–wall) and a corner map `corners` (1 channel), both `W × H` with `W = 2H`, values in
/// `[0, 1]`. See the module docs for the algorithm and `options` for its parameters.
///
/// # Errors
/// [`Error::Channels`] for wrong channel counts, [`Error::Size`] when the corner map's size
/// differs from the boundary map's, [`Error::Grid`] for a non-2:1 map, [`Error::NonFinite`] /
/// [`Error::OutOfRange`] for invalid options, [`Error::Fit`] when fewer than 16 columns show a
/// floor boundary ([`FitFault::FloorBoundary`]) or the general fit fails and no cuboid can be
/// placed ([`FitFault::NoCuboid`]), and the room errors when even the cuboid is not a valid room
/// around the camera.
///
/// # Examples
/// ```
/// use pnvs_core::{draw_boundaries, draw_corners, fit_layout, CameraHeight, FeatureMap, FitOptions, Room, Sigma};
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -1.0), DVec2::new(3.0, -1.0), DVec2::new(3.0, 2.5), DVec2::new(-2.0, 2.5)];
/// let room = Room::new(&square, -1.6, 1.2).unwrap();
/// let (mut b, mut c) = (FeatureMap::zeros(3, 128, 256).unwrap(), FeatureMap::zeros(1, 128, 256).unwrap());
/// draw_boundaries(&room, b.view_mut(), Sigma::default()).unwrap();
/// draw_corners(&room, c.view_mut(), Sigma::default()).unwrap();
/// let fit = fit_layout(b.view(), c.view(), CameraHeight::new(1.6).unwrap(), FitOptions::default()).unwrap();
/// assert_eq!(fit.room.corners().len(), 4);
/// assert!((fit.room.area() - room.area()).abs() < 0.3);
/// ```
pub fn fit_layout(
    boundary: FeatureMapRef<'_>,
    corners: FeatureMapRef<'_>,
    camera_height: CameraHeight,
    options: FitOptions,
) -> Result<FittedLayout, Error> {
    error::channels(Buffer::BoundaryMap, boundary.channels(), 3)?;
    error::channels(Buffer::CornerMap, corners.channels(), 1)?;
    let grid = boundary.grid()?;
    if [corners.height(), corners.width()] != [boundary.height(), boundary.width()] {
        return Err(Error::Size {
            buffer: Buffer::CornerMap,
            expected: [boundary.height(), boundary.width()],
            actual: [corners.height(), corners.width()],
        });
    }
    if finite(options.merge_distance, Param::MergeDistance)? < 0.0 {
        return Err(Error::OutOfRange(Param::MergeDistance));
    }
    if finite(options.corner_cost, Param::CornerCost)? < 0.0 {
        return Err(Error::OutOfRange(Param::CornerCost));
    }
    if !(options.boundary_jump >= 0.0 && options.boundary_jump.is_finite()) {
        return Err(if options.boundary_jump.is_finite() {
            Error::OutOfRange(Param::BoundaryJump)
        } else {
            Error::NonFinite(Param::BoundaryJump)
        });
    }
    if !(options.min_boundary.is_finite()
        && options.min_corner.is_finite()
        && options.min_candidate.is_finite())
    {
        return Err(Error::NonFinite(Param::FitThreshold));
    }
    let (w, h) = (grid.width() as usize, grid.height() as usize);
    let hc = camera_height.get();
    // Channels checked above: the planes split exactly.
    let (wall_map, rest) = boundary.as_slice().split_at(w * h);
    let (ceiling_map, floor_map) = rest.split_at(w * h);
    let corner_map = corners.as_slice();

    // 1. Per-column boundaries: the best path through each half, refined to sub-pixel.
    let half = h / 2;
    let step = math::ceil(PATH_STEP_ROWS * h as f64 / 128.0) as usize;
    let refine =
        |map: &[f32], i: usize, best: usize, rows: &core::ops::Range<usize>| -> (f64, f32) {
            // A one-row map leaves the floor's half empty: nothing seen there.
            if !rows.contains(&best) {
                return (best as f64 + 0.5, -1.0);
            }
            let at = |j: usize| clean(map[j * w + i]);
            let offset = if best > rows.start && best + 1 < rows.end {
                parabola(at(best - 1), at(best), at(best + 1))
            } else {
                0.0
            };
            (best as f64 + 0.5 + offset, at(best))
        };
    let ceiling_rows = 0..half.max(1);
    let floor_rows = half.max(1)..h;
    // The jump's cost is per 256 columns: a detection off the curve gains in proportion to the
    // columns it spans.
    let jump = options.boundary_jump * w as f32 / 256.0;
    let ceiling_path = boundary_path(ceiling_map, w, ceiling_rows.clone(), step, jump, clean);
    let floor_path = boundary_path(floor_map, w, floor_rows.clone(), step, jump, clean);
    let mut floor_v = Vec::with_capacity(w);
    let mut ceiling_v = Vec::with_capacity(w);
    let mut strength = 0.0;
    for i in 0..w {
        let (vf, sf) = refine(floor_map, i, floor_path[i], &floor_rows);
        let (vc, sc) = refine(ceiling_map, i, ceiling_path[i], &ceiling_rows);
        floor_v.push((sf >= options.min_boundary && vf > 0.5 * h as f64).then_some((vf, sf)));
        ceiling_v.push((sc >= options.min_boundary && vc < 0.5 * h as f64).then_some((vc, sc)));
        strength += f64::from(sf.max(0.0) + sc.max(0.0)) * 0.5;
    }
    let usable = floor_v.iter().filter(|v| v.is_some()).count();
    if usable < MIN_FLOOR_COLUMNS {
        return Err(FitFault::FloorBoundary {
            columns: usable,
            needed: MIN_FLOOR_COLUMNS,
        }
        .into());
    }

    // 3. Horizontal distances per column: the floor boundary's from the camera height, the
    // ceiling boundary's from the ceiling height, the median of ρ tan θ_c where both are seen.
    let floor_rho: Vec<Option<f64>> = floor_v
        .iter()
        .map(|v| Some(hc / math::tan(-grid.lat_of_v((*v)?.0))))
        .collect();
    let mut heights: Vec<f64> = (0..w)
        .filter_map(|i| Some(floor_rho[i]? * math::tan(grid.lat_of_v(ceiling_v[i]?.0))))
        .filter(|z| z.is_finite() && *z > 0.0)
        .collect();
    let ceiling_z = if heights.is_empty() {
        hc
    } else {
        median(&mut heights)
    };
    let points: Vec<[Option<DVec2>; 2]> = (0..w)
        .map(|i| {
            let (s, c) = math::sin_cos(grid.lon_of_u(i as f64 + 0.5));
            let at = |rho: Option<f64>| rho.filter(|r| r.is_finite()).map(|r| DVec2::new(s, c) * r);
            let floor = at(floor_rho[i]);
            let ceiling = at(ceiling_v[i].map(|(v, _)| ceiling_z / math::tan(grid.lat_of_v(v))));
            match options.walls_from {
                WallsFrom::Floor => [floor, None],
                WallsFrom::Ceiling => [ceiling.or(floor), None],
                WallsFrom::Both => [floor, ceiling],
            }
        })
        .collect();

    // 2. Wall–wall candidates: peaks of the corner map plus the wall–wall channel.
    let signal: Vec<f32> = (0..w)
        .map(|i| {
            (0..h)
                .map(|j| clean(corner_map[j * w + i]))
                .fold(0.0, f32::max)
                + (0..h)
                    .map(|j| clean(wall_map[j * w + i]))
                    .fold(0.0, f32::max)
        })
        .collect();
    let radius = options
        .nms_radius
        .map_or((w / 64).max(2), core::num::NonZeroUsize::get);
    let threshold = if options.corner_cost > 0.0 {
        options.min_candidate.min(options.min_corner)
    } else {
        options.min_corner
    };
    let mut candidates: Vec<(f64, f32)> = Vec::new();
    for i in 0..w {
        let x = signal[i];
        if x < threshold {
            continue;
        }
        let is_max = (1..=radius.min(w / 2)).all(|d| {
            let (l, r) = (signal[(i + w - d % w) % w], signal[(i + d) % w]);
            x > l && x >= r
        });
        if is_max {
            let (l, r) = (signal[(i + w - 1) % w], signal[(i + 1) % w]);
            candidates.push((i as f64 + 0.5 + parabola(l, x, r), x));
        }
    }
    // The strongest candidates only, in column order.
    if candidates.len() > MAX_CANDIDATES {
        candidates.sort_unstable_by(|a, b| b.1.total_cmp(&a.1));
        candidates.truncate(MAX_CANDIDATES);
        candidates.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    }

    // 4–6 for a set of chosen candidates, scored by how well the room explains both boundaries
    // plus what its corners cost: a corner without a peak pays in full, a peak's strength pays
    // part of its corner back.
    let evaluate = |chosen: &[bool]| -> Option<(f64, Room)> {
        let peaks: Vec<f64> = candidates
            .iter()
            .zip(chosen)
            .filter_map(|(c, &on)| on.then_some(c.0))
            .collect();
        let corners2d = fit_walls(&points, &peaks, w, options)?;
        let room = Room::new(&corners2d, -hc, ceiling_z).ok()?;
        let mut misfit = 0.0;
        for (i, (f, c)) in floor_v.iter().zip(&ceiling_v).enumerate() {
            let column = room.column(grid, i as u32).ok()?;
            for (seen, predicted) in [(f, column.floor_v), (c, column.ceiling_v)] {
                if let Some((v, s)) = *seen {
                    let r = (predicted - v) / (MISFIT_ROWS * h as f64);
                    misfit += f64::from(s) * (r * r).min(1.0);
                }
            }
        }
        let evidence: f64 = candidates
            .iter()
            .zip(chosen)
            .filter_map(|(c, &on)| on.then_some(f64::from(c.1)))
            .sum();
        let corners = room.corners().len() as f64 - 0.5 * evidence;
        Some((misfit + options.corner_cost * w as f64 * corners, room))
    };
    let mut chosen: Vec<bool> = candidates
        .iter()
        .map(|c| c.1 >= options.min_corner)
        .collect();
    let mut best = evaluate(&chosen);
    if options.corner_cost > 0.0 {
        // Greedy: toggle the candidate that lowers the cost most, until none does. Each step
        // lowers the cost, so the loop ends; it is bounded anyway.
        for _ in 0..2 * candidates.len() {
            let mut step: Option<(f64, Room, usize)> = None;
            for k in 0..candidates.len() {
                chosen[k] = !chosen[k];
                if let Some((cost, room)) = evaluate(&chosen) {
                    let better = best.as_ref().is_none_or(|b| cost < b.0)
                        && step.as_ref().is_none_or(|s| cost < s.0);
                    if better {
                        step = Some((cost, room, k));
                    }
                }
                chosen[k] = !chosen[k];
            }
            let Some((cost, room, k)) = step else { break };
            chosen[k] = !chosen[k];
            best = Some((cost, room));
        }
    }
    let used: Vec<f32> = candidates
        .iter()
        .zip(&chosen)
        .filter_map(|(c, &on)| on.then_some(c.1))
        .collect();
    let corner_strength = if used.is_empty() {
        0.0
    } else {
        used.iter().map(|&x| f64::from(x) * 0.5).sum::<f64>() / used.len() as f64
    };
    let confidence = (strength / w as f64 + corner_strength) * 0.5;

    let (room, cuboid_fallback) = match best {
        Some((_, room)) if options.refine => (refine_to_maps(room, boundary), false),
        Some((_, room)) => (room, false),
        None => (cuboid(&points, hc, ceiling_z, grid)?, true),
    };
    Ok(FittedLayout {
        room,
        confidence: confidence.clamp(0.0, 1.0),
        cuboid_fallback,
        agreement: None,
    })
}

/// Floor-plan samples per side of the 3D IoU with which [`fit_layout_views`] compares rooms
/// (about 1 % of the rooms' extent).
const CONSENSUS_RESOLUTION: usize = 128;

/// Fits a room to each view's boundary and corner maps (as [`fit_layout`], the views already
/// in one camera frame: the maps of one panorama as the layout network saw it turned or
/// mirrored, brought back) and returns the consensus: the room with the greatest summed 3D IoU
/// with the others' rooms (the first of equals), with [`FittedLayout::agreement`] set.
///
/// A network that is not equivariant to every turn of the panorama (a strided one is only to
/// turns by multiples of its stride) reads a real photo a little differently at each, and the
/// model selection may keep a wall split or a notch in one reading and not in the next. The
/// room most alike to the others is the reading least owed to one sampling. The readings are
/// compared unrefined, and only the consensus is refined to its own view's maps
/// ([`FitOptions::refine`]): in a third of the time, rooms as good as refining all three
/// (measured with the floor at full weight: mean 3D IoU within 0.006 on the held-out sets and
/// the real bedroom).
///
/// # Errors
/// [`FitFault::NoViews`] for no views; when no view's maps fit a room, the first view's error
/// from [`fit_layout`] (bad maps or options fail every view).
///
/// # Examples
/// ```
/// use pnvs_core::{draw_boundaries, draw_corners, fit_layout_views, CameraHeight, FeatureMap, FitOptions, Room, Sigma};
/// use glam::DVec2;
/// let square = [DVec2::new(-2.0, -1.0), DVec2::new(3.0, -1.0), DVec2::new(3.0, 2.5), DVec2::new(-2.0, 2.5)];
/// let room = Room::new(&square, -1.6, 1.2).unwrap();
/// let (mut b, mut c) = (FeatureMap::zeros(3, 128, 256).unwrap(), FeatureMap::zeros(1, 128, 256).unwrap());
/// draw_boundaries(&room, b.view_mut(), Sigma::default()).unwrap();
/// draw_corners(&room, c.view_mut(), Sigma::default()).unwrap();
/// let views = [(b.view(), c.view()), (b.view(), c.view())];
/// let fit = fit_layout_views(&views, CameraHeight::new(1.6).unwrap(), FitOptions::default()).unwrap();
/// assert_eq!(fit.room.corners().len(), 4);
/// assert!(fit.agreement.unwrap() > 0.99);
/// assert!(fit_layout_views(&[], CameraHeight::new(1.6).unwrap(), FitOptions::default()).is_err());
/// ```
pub fn fit_layout_views(
    views: &[(FeatureMapRef<'_>, FeatureMapRef<'_>)],
    camera_height: CameraHeight,
    options: FitOptions,
) -> Result<FittedLayout, Error> {
    let mut fits = Vec::with_capacity(views.len());
    let mut first_error = None;
    // Each reading unrefined, the consensus refined: the readings' rooms are compared as their
    // walls were voted, and one refinement costs a third of three.
    let unrefined = FitOptions {
        refine: false,
        ..options
    };
    for (k, (boundary, corners)) in views.iter().enumerate() {
        match fit_layout(*boundary, *corners, camera_height, unrefined) {
            Ok(fit) => fits.push((fit, k)),
            Err(e) => {
                first_error.get_or_insert(e);
            }
        }
    }
    let refined = |(mut fit, k): (FittedLayout, usize)| {
        if options.refine && !fit.cuboid_fallback {
            fit.room = refine_to_maps(fit.room, views[k].0);
        }
        fit
    };
    if fits.len() < 2 {
        return fits
            .pop()
            .map(refined)
            .ok_or_else(|| first_error.unwrap_or(FitFault::NoViews.into()));
    }
    let n = fits.len();
    let mut iou = alloc::vec![0.0; n * n];
    for i in 0..n {
        for j in i + 1..n {
            let x =
                layout_metrics::layout_iou(&fits[i].0.room, &fits[j].0.room, CONSENSUS_RESOLUTION)?
                    .1;
            iou[i * n + j] = x;
            iou[j * n + i] = x;
        }
    }
    let summed = |i: usize| iou[i * n..(i + 1) * n].iter().sum::<f64>();
    let mut best = 0;
    for i in 1..n {
        if summed(i) > summed(best) {
            best = i;
        }
    }
    let agreement = summed(best) / (n - 1) as f64;
    let mut fit = refined(fits.swap_remove(best));
    fit.agreement = Some(agreement);
    Ok(fit)
}

/// The row per column of the path through `rows` of a `w`-column map with the greatest sum of
/// values, where a step of more than `step` rows between neighbouring columns costs `jump`
/// (dynamic programming, `O(w · rows · step)`). The path starts at the column with the
/// brightest value, so the seam where it does not wrap around is where it is surest. `jump`
/// `0` gives each column's maximum (the first, for ties).
fn boundary_path(
    map: &[f32],
    w: usize,
    rows: core::ops::Range<usize>,
    step: usize,
    jump: f32,
    clean: impl Fn(f32) -> f32,
) -> Vec<usize> {
    let n = rows.len();
    let value = |i: usize, r: usize| clean(map[(rows.start + r) * w + i]);
    let maxima: Vec<(usize, f32)> = (0..w)
        .map(|i| argmax((0..n).map(|r| value(i, r))))
        .collect();
    if jump == 0.0 || n == 0 {
        return maxima.iter().map(|m| rows.start + m.0).collect();
    }
    let start = argmax(maxima.iter().map(|m| m.1)).0;
    // score[r]: the best path's sum ending at row r of the current column; back[k - 1][r]: the
    // row it came from in the column before.
    let mut score: Vec<f32> = (0..n).map(|r| value(start, r)).collect();
    let mut next = alloc::vec![0.0f32; n];
    let mut back: Vec<Vec<u32>> = Vec::with_capacity(w.saturating_sub(1));
    for k in 1..w {
        let i = (start + k) % w;
        let (far, far_score) = argmax(score.iter().copied());
        let mut from = alloc::vec![0u32; n];
        for (r, (out, from)) in next.iter_mut().zip(&mut from).enumerate() {
            let lo = r.saturating_sub(step);
            let (mut best, mut best_score) = (far, far_score - jump);
            for (q, &s) in score[lo..(r + step + 1).min(n)].iter().enumerate() {
                if s >= best_score {
                    (best, best_score) = (lo + q, s);
                }
            }
            *out = best_score + value(i, r);
            // Rows index a map whose size fits the grid's u32.
            *from = best as u32;
        }
        core::mem::swap(&mut score, &mut next);
        back.push(from);
    }
    let mut path = alloc::vec![0usize; w];
    let mut r = argmax(score.iter().copied()).0;
    for k in (0..w).rev() {
        path[(start + k) % w] = rows.start + r;
        if k > 0 {
            r = back[k - 1][r] as usize;
        }
    }
    path
}

/// The index and value of the first largest of `xs` (`(0, −∞)` when empty).
fn argmax(xs: impl Iterator<Item = f32>) -> (usize, f32) {
    xs.enumerate().fold(
        (0, f32::NEG_INFINITY),
        |(b, v), (k, x)| if x > v { (k, x) } else { (b, v) },
    )
}

/// Steps 4–6: Manhattan lines per wall segment, alternation, corners (camera frame).
fn fit_walls(
    points: &[[Option<DVec2>; 2]],
    peaks: &[f64],
    w: usize,
    options: FitOptions,
) -> Option<Vec<DVec2>> {
    if peaks.len() < 2 || peaks.len() > MAX_CORNERS {
        return None;
    }
    // Columns of each segment, from peak k to peak k + 1 (circularly).
    let segments: Vec<Vec<DVec2>> = (0..peaks.len())
        .map(|k| {
            let (a, mut b) = (peaks[k], peaks[(k + 1) % peaks.len()]);
            if b <= a {
                b += w as f64;
            }
            let (start, end) = (
                math::ceil(a + options.margin as f64) as usize,
                math::floor(b - options.margin as f64) as usize,
            );
            (start..end.max(start))
                .flat_map(|i| points[i % w].into_iter().flatten())
                .collect()
        })
        .collect();
    // Manhattan rotation: median over segments of the principal direction modulo 90°.
    let mut angles: Vec<f64> = segments
        .iter()
        .filter(|s| s.len() >= 3)
        .map(|s| {
            let mean = s.iter().fold(DVec2::ZERO, |a, &p| a + p) / s.len() as f64;
            let (mut sxx, mut syy, mut sxy) = (0.0, 0.0, 0.0);
            for p in s {
                let d = *p - mean;
                sxx += d.x * d.x;
                syy += d.y * d.y;
                sxy += d.x * d.y;
            }
            let angle = 0.5 * math::atan2(2.0 * sxy, sxx - syy);
            quarter_turn(angle)
        })
        .collect();
    if angles.is_empty() {
        return None;
    }
    let rotation = median(&mut angles);
    let to_frame = DVec2::from_angle(-rotation);
    let from_frame = DVec2::from_angle(rotation);

    // One line per segment with enough points.
    let mut lines: Vec<(Line, usize)> = Vec::new();
    for (k, seg) in segments.iter().enumerate() {
        if seg.len() < 3 {
            continue;
        }
        let local: Vec<DVec2> = seg.iter().map(|&p| to_frame.rotate(p)).collect();
        let mut xs: Vec<f64> = local.iter().map(|p| p.x).collect();
        let mut ys: Vec<f64> = local.iter().map(|p| p.y).collect();
        let (mx, my) = (median(&mut xs), median(&mut ys));
        let mut dx: Vec<f64> = local.iter().map(|p| math::abs(p.x - mx)).collect();
        let mut dy: Vec<f64> = local.iter().map(|p| math::abs(p.y - my)).collect();
        let (madx, mady) = (median(&mut dx), median(&mut dy));
        let line = if madx <= mady {
            Line {
                along_y: true,
                offset: mx,
            }
        } else {
            Line {
                along_y: false,
                offset: my,
            }
        };
        lines.push((line, k));
    }
    if lines.len() < 2 {
        return None;
    }
    // Alternate: merge or connect parallel neighbours.
    let mut walls: Vec<Line> = Vec::new();
    for &(line, k) in &lines {
        if let Some(prev) = walls.last_mut() {
            if prev.along_y == line.along_y {
                if math::abs(prev.offset - line.offset) < options.merge_distance {
                    prev.offset = 0.5 * (prev.offset + line.offset);
                    continue;
                }
                // Hidden connection on the ray of the boundary column between the two segments.
                let connection = connector(*prev, line, peaks[k], w, to_frame);
                walls.push(connection);
            }
        }
        walls.push(line);
    }
    // Close the loop: the last and the first wall.
    loop {
        if walls.len() < 2 {
            return None;
        }
        let (first, last) = (walls[0], walls[walls.len() - 1]);
        if first.along_y != last.along_y {
            break;
        }
        if math::abs(first.offset - last.offset) < options.merge_distance {
            walls[0].offset = 0.5 * (first.offset + last.offset);
            walls.pop();
        } else {
            let k = lines[0].1;
            walls.push(connector(last, first, peaks[k], w, to_frame));
            break;
        }
    }
    if walls.len() < 4 || walls.len() > MAX_CORNERS || walls.len() % 2 != 0 {
        return None;
    }
    let n = walls.len();
    Some(
        (0..n)
            .map(|k| from_frame.rotate(intersect(walls[k], walls[(k + 1) % n])))
            .collect(),
    )
}

/// The perpendicular wall joining parallel walls `a` and `b` where the ray of column `u` meets the
/// nearer one of them.
fn connector(a: Line, b: Line, u: f64, w: usize, to_frame: DVec2) -> Line {
    let lon = (u / w as f64 - 0.5) * math::TAU;
    let (s, c) = math::sin_cos(lon);
    let d = to_frame.rotate(DVec2::new(s, c));
    // Distance along the ray to each line; the nearer one is the occluder.
    let dist = |l: Line| {
        let comp = if l.along_y { d.x } else { d.y };
        if math::abs(comp) < 1e-12 {
            f64::INFINITY
        } else {
            l.offset / comp
        }
    };
    let (da, db) = (dist(a), dist(b));
    let t = [da, db]
        .into_iter()
        .filter(|t| *t > 0.0)
        .fold(f64::INFINITY, f64::min);
    let t = if t.is_finite() { t } else { 1.0 };
    let hit = d * t;
    Line {
        along_y: !a.along_y,
        offset: if a.along_y { hit.y } else { hit.x },
    }
}

/// The cuboid fallback: median offsets of the columns looking mostly along ±X and ±Y.
fn cuboid(
    points: &[[Option<DVec2>; 2]],
    h: f64,
    ceiling_z: f64,
    grid: Equirect,
) -> Result<Room, Error> {
    let mut sides: [Vec<f64>; 4] = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for (i, column) in points.iter().enumerate() {
        for p in column.iter().flatten() {
            let (s, c) = math::sin_cos(grid.lon_of_u(i as f64 + 0.5));
            if math::abs(s) > math::abs(c) {
                sides[if s > 0.0 { 0 } else { 1 }].push(p.x);
            } else {
                sides[if c > 0.0 { 2 } else { 3 }].push(p.y);
            }
        }
    }
    if sides.iter().any(Vec::is_empty) {
        return Err(FitFault::NoCuboid.into());
    }
    let [mut right, mut left, mut front, mut back] = sides;
    let (x1, x0, y1, y0) = (
        median(&mut right),
        median(&mut left),
        median(&mut front),
        median(&mut back),
    );
    let rect = [
        DVec2::new(x0, y0),
        DVec2::new(x1, y0),
        DVec2::new(x1, y1),
        DVec2::new(x0, y1),
    ];
    Room::new(&rect, -h, ceiling_z)
}

/// First step of [`refine_to_maps`], metres (for the turn: the step at 4 m from the camera).
const REFINE_STEP_M: f64 = 0.04;

/// [`refine_to_maps`] stops when its step falls below this, metres.
const REFINE_LAST_STEP_M: f64 = 0.004;

/// What the floor–wall map's values weigh in [`refine_to_maps`]'s sum against the ceiling–wall
/// map's: furniture against a wall hides its floor line, and where it does G_L spreads its
/// floor response down to the furniture's base, which at full weight pulls a far wall nearer.
/// Measured at 1, 0.5 and 0.25 on 360 held-out rooms and the real bedroom (and at 0, with the
/// maps read linearly; `models/MODEL_CARD.md`): at 0.5 the rooms fit as well as without the
/// refinement or better; at 0 nothing holds the room's scale, as the ceiling's rows fix only
/// the ratio of the ceiling height to the walls' distances.
const REFINE_FLOOR_WEIGHT: f64 = 0.5;

/// Most passes over the parameters [`refine_to_maps`] makes (each that moves one raises the sum):
/// on 150 held-out rooms it makes 14 on average, and 64 gives the same rooms to the last digit.
const REFINE_MAX_PASSES: usize = 64;

/// What one column of a room scores in [`refine_to_maps`].
#[derive(Clone, Copy)]
struct Column {
    /// The wall its ray meets first, as its two corners.
    wall: (DVec2, DVec2),
    /// That wall's horizontal distance along the ray, metres.
    distance: f64,
    /// The ceiling–wall map at the room's ceiling row there.
    ceiling: f64,
    /// The floor–wall map at the room's floor row there.
    floor: f64,
}

/// Step 7: a pattern search from `room` over its walls' offsets, its ceiling height and the
/// turn of its Manhattan frame for the greatest sum of the ceiling–wall and floor–wall maps of
/// `boundary` along the room's boundaries: each moved by a step in turn and kept where the sum
/// grows, the step halved when none grows, from [`REFINE_STEP_M`] to [`REFINE_LAST_STEP_M`].
/// The corners stay the intersections of neighbouring walls, so the room stays Manhattan; a
/// notch whose walls the maps do not support shrinks. `room` itself when it is not one of
/// alternating axis-aligned walls (never, for the fit's rooms), a ray misses its walls or the
/// map is not a boundary map.
fn refine_to_maps(room: Room, boundary: FeatureMapRef<'_>) -> Room {
    let Ok(grid) = boundary.grid() else {
        return room;
    };
    let (w, h) = (grid.width() as usize, grid.height() as usize);
    if boundary.channels() != 3 || h < 2 {
        return room;
    }
    let (ceiling_map, floor_map) = boundary.as_slice()[w * h..].split_at(w * h);
    // The columns' directions, once: the score casts every column's ray at every step.
    let rays: Vec<DVec2> = (0..w)
        .map(|i| {
            let (s, c) = math::sin_cos(grid.lon_of_u(i as f64 + 0.5));
            DVec2::new(s, c)
        })
        .collect();
    // A map's value at continuous row `v` of column `i` (row j's centre is at v = j + 0.5),
    // cubic (Catmull–Rom) between rows: linear interpolation peaks at a row's centre whatever
    // the boundary's sub-pixel row, and would pull every boundary onto one. A boundary off the
    // map scores nothing.
    let sample = |map: &[f32], i: usize, v: f64| -> f64 {
        let y = v - 0.5;
        if !(0.0..=(h - 1) as f64).contains(&y) {
            return 0.0;
        }
        let j = y as usize;
        let t = y - j as f64;
        let at = |j: usize| f64::from(clean(map[j.min(h - 1) * w + i]));
        let (p0, p1, p2, p3) = (at(j.saturating_sub(1)), at(j), at(j + 1), at(j + 2));
        p1 + 0.5
            * t
            * ((p2 - p0)
                + t * ((2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) + t * (3.0 * (p1 - p2) + p3 - p0)))
    };
    let corners = room.corners();
    let n = corners.len();
    let edge = corners[1] - corners[0];
    let turn = quarter_turn(math::atan2(edge.y, edge.x));
    let to_frame = DVec2::from_angle(-turn);
    let local: Vec<DVec2> = corners.iter().map(|&c| to_frame.rotate(c)).collect();
    // Wall k joins corner k to corner k + 1, so corner k is where walls k − 1 and k meet.
    let walls: Vec<Line> = (0..n)
        .map(|k| {
            let (a, b) = (local[k], local[(k + 1) % n]);
            let along_y = math::abs(b.x - a.x) < math::abs(b.y - a.y);
            let offset = if along_y { a.x + b.x } else { a.y + b.y } * 0.5;
            Line { along_y, offset }
        })
        .collect();
    if (0..n).any(|k| walls[k].along_y == walls[(k + 1) % n].along_y) {
        return room;
    }
    let floor_z = room.floor_z();
    // The parameters: the n walls' offsets, the ceiling height, the turn.
    let mut x: Vec<f64> = walls.iter().map(|l| l.offset).collect();
    x.extend([room.ceiling_z(), turn]);
    let build = |x: &[f64]| -> Option<Room> {
        let from_frame = DVec2::from_angle(x[n + 1]);
        let line = |k: usize| Line {
            offset: x[k],
            ..walls[k]
        };
        let corners: Vec<DVec2> = (0..n)
            .map(|k| from_frame.rotate(intersect(line((k + n - 1) % n), line(k))))
            .collect();
        Room::new(&corners, floor_z, x[n]).ok()
    };
    // What column `i` of `room` scores: the wall its ray meets, that wall's distance, and the
    // two maps' values at the room's boundary rows there.
    let column = |room: &Room, i: usize| -> Option<Column> {
        let hit = room.cast(rays[i]).ok()?;
        let (ceiling_v, floor_v) = room.boundary_rows(grid, hit.distance);
        Some(Column {
            wall: room.wall(hit.wall),
            distance: hit.distance,
            ceiling: sample(ceiling_map, i, ceiling_v),
            floor: sample(floor_map, i, floor_v),
        })
    };
    let total = |columns: &[Column]| {
        columns.iter().fold(0.0, |sum, c| {
            sum + REFINE_FLOOR_WEIGHT * c.floor + c.ceiling
        })
    };
    // The columns of `room`, which differs from the room of `before` in one parameter `p`:
    // the same values as `column` for every column, found again only where they can change.
    // A wall's move changes the walls through its two corners; a column whose ray met none
    // of those and meets none of them now sees the same wall at the same distance. The
    // ceiling's height changes the ceiling rows alone; the turn, everything.
    let columns_after = |room: &Room, p: usize, before: &[Column]| -> Option<Vec<Column>> {
        if p == n + 1 {
            return (0..w).map(|i| column(room, i)).collect();
        }
        let walls: Vec<(DVec2, DVec2)> = (0..room.len()).map(|k| room.wall(k)).collect();
        if p == n {
            // The plan is the same unless `before` is the room the refinement started from,
            // whose corners the parameters rebuild only to rounding.
            return before
                .iter()
                .enumerate()
                .map(|(i, c)| {
                    if !walls.contains(&c.wall) {
                        return column(room, i);
                    }
                    let ceiling_v = room.boundary_rows(grid, c.distance).0;
                    Some(Column {
                        ceiling: sample(ceiling_map, i, ceiling_v),
                        ..*c
                    })
                })
                .collect();
        }
        // The new room's walls that no column met before: the moved ones, and any hidden
        // before (asked too, which costs a little and changes nothing).
        let moved: Vec<(DVec2, DVec2)> = walls
            .iter()
            .copied()
            .filter(|w| !before.iter().any(|c| c.wall == *w))
            .collect();
        before
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let kept = walls.contains(&c.wall)
                    && !moved.iter().any(|&(a, b)| ray_hit(a, b, rays[i]).is_some());
                if kept { Some(*c) } else { column(room, i) }
            })
            .collect()
    };
    let Some(mut columns) = (0..w).map(|i| column(&room, i)).collect::<Option<Vec<_>>>() else {
        return room;
    };
    let mut best = total(&columns);
    let mut step = REFINE_STEP_M;
    for _ in 0..REFINE_MAX_PASSES {
        if step < REFINE_LAST_STEP_M {
            break;
        }
        let mut moved = false;
        for p in 0..x.len() {
            let delta = if p == n + 1 { step / 4.0 } else { step };
            for sign in [1.0, -1.0] {
                let mut y = x.clone();
                y[p] += sign * delta;
                let Some((candidate, after)) =
                    build(&y).and_then(|r| columns_after(&r, p, &columns).map(|after| (r, after)))
                else {
                    continue;
                };
                let s = total(&after);
                debug_assert!(
                    (0..w)
                        .map(|i| column(&candidate, i))
                        .collect::<Option<Vec<_>>>()
                        .is_some_and(|own| total(&own).to_bits() == s.to_bits()),
                    "the columns found again score as the room's own"
                );
                if s > best {
                    (best, x, columns, moved) = (s, y, after, true);
                    break;
                }
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
    build(&x).unwrap_or(room)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{FeatureMap, Sigma, draw_boundaries};

    fn l_room(dx: f64, turn: f64, ceiling_z: f64) -> Room {
        let p = DVec2::new;
        let plan = [
            p(-1.0, -1.5),
            p(3.0 + dx, -1.5),
            p(3.0 + dx, 1.0),
            p(1.0, 1.0),
            p(1.0, 3.5),
            p(-1.0, 3.5),
        ];
        let r = DVec2::from_angle(turn);
        let plan: Vec<DVec2> = plan.iter().map(|&c| r.rotate(c)).collect();
        Room::new(&plan, -1.6, ceiling_z).unwrap()
    }

    #[test]
    fn refinement_moves_walls_ceiling_and_turn_onto_the_maps() {
        let truth = l_room(0.0, 0.1, 1.1);
        let mut b = FeatureMap::zeros(3, 128, 256).unwrap();
        draw_boundaries(&truth, b.view_mut(), Sigma::default()).unwrap();
        // A wall 0.25 m out, the ceiling 0.12 m high and the frame 1.5° off.
        let start = l_room(0.25, 0.1 + 0.026, 1.22);
        let refined = refine_to_maps(start.clone(), b.view());
        let worst = |room: &Room| {
            room.corners()
                .iter()
                .zip(truth.corners())
                .map(|(a, b)| (*a - *b).length())
                .fold(0.0, f64::max)
        };
        assert!(worst(&start) > 0.2);
        assert!(worst(&refined) < 0.03, "{:?}", refined.corners());
        assert!(
            (refined.ceiling_z() - 1.1).abs() < 0.02,
            "{}",
            refined.ceiling_z()
        );
        // Maps that are not a boundary map leave the room as it is.
        let c = FeatureMap::zeros(1, 128, 256).unwrap();
        assert_eq!(
            refine_to_maps(start.clone(), c.view()).corners(),
            start.corners()
        );
    }
}
