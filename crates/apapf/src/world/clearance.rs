//! Clearance map: a conservative distance (m) from each cell centre to the nearest
//! obstacle or bound edge, on a grid sized to the vehicle. It serves route search,
//! the `unreachable` diagnosis and fast clearance bounds.
//!
//! **Rasterisation.** A cell is blocked when an obstacle meets its open square (see
//! [`ClearanceMap`] for how each shape is tested). The nearest obstacle point `q`
//! of any point lies in the closed square of a blocked cell, since every obstacle
//! is the closure of its interior. Each cell stores the exact distance from its
//! centre to the nearest blocked square ([`super::distance_transform`]), the exact
//! distance to the bounds, or `max_distance`, whichever is least. Hence, for the
//! centre `c` of every cell, with `v` the stored value and `s` the cell size:
//!
//! `min(true clearance(c), max_distance) >= v >= min(true clearance(c), max_distance) - s * sqrt(2)`
//!
//! (the right side because the blocked square holds an obstacle point at most its
//! diagonal away). The left side holds up to `1e-7 s` from snapping grid-aligned
//! rectangle edges onto cell edges, and values are rounded down to `f32`. For worlds
//! made from occupancy grids the cell divides the grid's pitch, the blocked cells
//! are exactly the occupied ones and `v` is the true clearance.
//!
//! **Local update.** [`ClearanceMap::update`] compares the world's obstacles with
//! those the map was built from and re-rasterises only the changed ones. Because
//! values are capped at `max_distance`, only cells within `max_distance` of a changed
//! cell can change, and their nearest blocked cell lies within `max_distance` more:
//! the transform runs on that window and gives bit for bit the full rebuild's values.

use super::distance_transform::squared_distances;
use super::{Bounds, ObstacleId, World};
use crate::error::{require_positive, Error, Result};
use crate::geometry::{vec2, Shape, Vec2};
use crate::vehicle::Vehicle;
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::query;
use parry2d_f64::shape::Cuboid;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Largest number of cells a map built by [`ClearanceMap::cell_size_for`] holds:
/// 2^22 (e.g. 2048 x 2048). At 6 bytes a cell (an `f32` value and a `u16` coverage
/// count) plus 4 transient bytes a cell while the transform runs, about 42 MB; a
/// 1024 x 1024 map at 2 m/cell (2048 m square) gets 1 m cells.
pub const MAX_CLEARANCE_CELLS: usize = 1 << 22;

/// Cells per vehicle width the map aims for. A route's cells need a value of at
/// least the disc's radius (`planner::route`), and the best centre of a corridor
/// lies at most half a cell off its axis, so a corridor admits the car when it is a
/// cell (a quarter of the car's width) wider than the car. Each halving of the cell
/// costs four times the cells; the `unreachable` proof keeps its own, finer ones
/// ([`crate::planner::diagnosis::PROOF_CELLS_PER_VEHICLE_WIDTH`]).
pub const CELLS_PER_VEHICLE_WIDTH: f64 = 4.0;

/// Side, in cells, of the blocks whose largest value [`ClearanceMap::new`] keeps
/// ([`ClearanceMap::block_max`]); [`ClearanceMap::for_vehicle`] picks it from the
/// vehicle ([`ClearanceMap::block_for`]).
pub const DEFAULT_BLOCK: usize = 4;

/// Longest table of stored values by squared distance (in quarter cells squared)
/// that a map build makes: 256 KiB, for caps up to 128 cells.
const MAX_QUARTERS: usize = 1 << 16;

/// Relative tolerance with which grid-aligned rectangle edges snap onto cell edges.
const SNAP: f64 = 1e-7;

/// What [`ClearanceMap::update`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ClearanceUpdate {
    /// Obstacles added, removed or changed since the map last saw the world.
    pub changed_obstacles: usize,
    /// Cells whose value was recomputed (0 when nothing changed).
    pub recomputed_cells: usize,
    /// True when the window covered so much of the map that it was rebuilt whole.
    pub full_rebuild: bool,
}

/// Conservative clearance on a square grid over the world's bounds (row-major, row
/// 0 at the bottom, cell `(col, row)` centred at `origin + ((col + 1/2) s, (row + 1/2) s)`).
/// See the module docs for the bound it guarantees.
///
/// Shapes are rasterised as follows: axis-aligned rectangles (the parts occupancy
/// grids become) by exact index ranges, circles by the exact square-disc distance,
/// any other shape by parry's intersection test against the closed cell square
/// (which blocks a superset, so the bound still holds).
#[derive(Clone, Debug)]
pub struct ClearanceMap {
    bounds: Bounds,
    origin: Vec2,
    cell: f64,
    cols: usize,
    rows: usize,
    max_distance: f64,
    /// Number of obstacles meeting each cell.
    coverage: Vec<u16>,
    values: Vec<f32>,
    /// Largest value in each block of `BLOCK x BLOCK` cells (row-major over blocks):
    /// the coarse level a route search first runs on.
    block_max: Vec<f32>,
    /// Block side in cells.
    block: usize,
    /// The obstacles the map was built from, to find what an update changed.
    shapes: BTreeMap<ObstacleId, Shape>,
    /// Obstacles not rasterised exactly (anything but rectangles on cell edges).
    inexact: usize,
}

/// The largest `f32` not above `v`, so stored clearances never round up.
fn f32_down(v: f64) -> f32 {
    let f = v as f32;
    if v >= 0.0 {
        // The usual case, without branches: one step down (f > 0 then) when the
        // conversion rounded up.
        return f32::from_bits(f.to_bits() - u32::from(f64::from(f) > v));
    }
    if f64::from(f) <= v || f.is_nan() {
        f
    } else if f > 0.0 {
        f32::from_bits(f.to_bits() - 1)
    } else if f == 0.0 {
        -f32::from_bits(1)
    } else {
        f32::from_bits(f.to_bits() + 1)
    }
}

/// Cell range `[lo, hi)` along one axis whose open intervals meet `[a, b]`, and
/// whether both ends lie on cell edges (then the cells cover exactly `[a, b]`).
fn open_range(a: f64, b: f64, origin: f64, cell: f64, n: usize) -> (usize, usize, bool) {
    let on_edge = |t: f64| (t - t.round()).abs() < SNAP;
    let snap = |t: f64| if on_edge(t) { t.round() } else { t };
    let (ta, tb) = ((a - origin) / cell, (b - origin) / cell);
    let clamp = |t: f64| if t.is_nan() { 0 } else { t.clamp(0.0, n as f64) as usize };
    (clamp(snap(ta).floor()), clamp(snap(tb).ceil()), on_edge(ta) && on_edge(tb))
}

/// The pitch of the grid a world was made from: the smallest side of its
/// rectangles, if every obstacle part is an axis-aligned rectangle whose edges (and
/// the bounds) lie on multiples of it.
fn grid_pitch(world: &World) -> Option<f64> {
    let mut rects = Vec::new();
    fn collect(shape: &Shape, rects: &mut Vec<([f64; 2], [f64; 2])>) -> bool {
        match shape {
            Shape::Rectangle { center, size, angle } if *angle == 0.0 => {
                rects.push((*center, *size));
                true
            }
            Shape::Compound { parts } => parts.iter().all(|p| collect(p, rects)),
            _ => false,
        }
    }
    if !world.obstacles().iter().all(|o| collect(&o.shape, &mut rects)) {
        return None;
    }
    let pitch = rects.iter().map(|(_, s)| s[0].min(s[1])).reduce(f64::min)?;
    let b = world.bounds();
    let on = |v: f64| {
        let t = v / pitch;
        (t - t.round()).abs() < 1e-6
    };
    let aligned = on(b.width())
        && on(b.height())
        && rects.iter().all(|(c, s)| {
            on(c[0] - 0.5 * s[0] - b.min[0])
                && on(c[0] + 0.5 * s[0] - b.min[0])
                && on(c[1] - 0.5 * s[1] - b.min[1])
                && on(c[1] + 0.5 * s[1] - b.min[1])
        });
    aligned.then_some(pitch)
}

impl ClearanceMap {
    /// The cell size the map uses for `vehicle` in `world`:
    /// [`Self::cell_size_with`] [`CELLS_PER_VEHICLE_WIDTH`] cells per vehicle width.
    pub fn cell_size_for(world: &World, vehicle: &Vehicle) -> f64 {
        Self::cell_size_with(world, vehicle, CELLS_PER_VEHICLE_WIDTH)
    }

    /// The cell size for `per_width` cells across `vehicle`'s width in `world`.
    ///
    /// Rule: `vehicle.width / per_width`, raised until the bounds need at most
    /// [`MAX_CLEARANCE_CELLS`] cells; then, for a world made from an occupancy grid of
    /// pitch `p`, lowered to `p / k` for the least whole `k` that keeps within the
    /// budget, so the cells tile the grid's cells exactly.
    pub fn cell_size_with(world: &World, vehicle: &Vehicle, per_width: f64) -> f64 {
        let b = world.bounds();
        let target = vehicle.width / per_width;
        let fits = |cell: f64| ((b.width() / cell).ceil() * (b.height() / cell).ceil()) <= MAX_CLEARANCE_CELLS as f64;
        let mut budget = (b.width() * b.height() / MAX_CLEARANCE_CELLS as f64).sqrt();
        if !budget.is_finite() {
            // Bounds too large for their area to be a finite number: no map fits.
            return f64::INFINITY;
        }
        // From the area bound a few rounding steps suffice; doubling ends it regardless.
        let mut steps = 0;
        while !fits(budget) {
            steps += 1;
            budget *= if steps < 1000 { 1.0 + 1e-6 } else { 2.0 };
        }
        let cell = target.max(budget);
        if let Some(p) = grid_pitch(world) {
            let k = (p / cell).ceil().max(1.0);
            for k in [k, k - 1.0] {
                if k >= 1.0 && fits(p / k) {
                    return p / k;
                }
            }
        }
        cell
    }

    /// Values are capped here for `vehicle`: twice its width plus turning radius,
    /// more than any route search or corner easing asks for.
    pub fn max_distance_for(vehicle: &Vehicle) -> f64 {
        2.0 * (vehicle.width + vehicle.min_turning_radius())
    }

    /// The map for `vehicle` ([`Self::cell_size_for`], [`Self::max_distance_for`]).
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn for_vehicle(world: &World, vehicle: &Vehicle) -> Result<Self> {
        let cell = Self::cell_size_for(world, vehicle);
        Self::with_block(world, cell, Self::max_distance_for(vehicle), Self::block_for(vehicle, cell))
    }

    /// Builds the map of `world` with square cells of `cell` metres and values
    /// capped at `max_distance`.
    ///
    /// # Errors
    /// When `cell` or `max_distance` is not a positive finite number, the grid would
    /// have more than `4 * MAX_CLEARANCE_CELLS` cells, or more than 65535 obstacles
    /// overlap one cell.
    pub fn new(world: &World, cell: f64, max_distance: f64) -> Result<Self> {
        Self::with_block(world, cell, max_distance, DEFAULT_BLOCK)
    }

    /// Block side (cells) for `vehicle` on cells of `cell` m: half the vehicle's
    /// width, between 2 and 8 cells. A wall, widened by the half-width the car
    /// keeps from it on both sides, is then at least two blocks wide and holds a
    /// whole row of impassable blocks, so the block level does not see through it.
    pub fn block_for(vehicle: &Vehicle, cell: f64) -> usize {
        let half = 0.5 * vehicle.width / cell;
        if half.is_finite() {
            (half.floor() as usize).clamp(2, 8)
        } else {
            2
        }
    }

    /// As [`Self::new`], with blocks of `block` cells a side (at least 1).
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn with_block(world: &World, cell: f64, max_distance: f64, block: usize) -> Result<Self> {
        let block = block.max(1);
        require_positive("cell", cell)?;
        require_positive("max_distance", max_distance)?;
        let bounds = *world.bounds();
        let cols = (bounds.width() / cell).ceil().max(1.0);
        let rows = (bounds.height() / cell).ceil().max(1.0);
        if cols * rows > 4.0 * MAX_CLEARANCE_CELLS as f64 {
            return Err(Error::argument(
                "cell",
                format!(
                    "a {} m clearance map of this {} x {} m world has {cols} x {rows} cells, more than {}",
                    crate::error::Num(cell),
                    crate::error::Num(bounds.width()),
                    crate::error::Num(bounds.height()),
                    4 * MAX_CLEARANCE_CELLS
                ),
            ));
        }
        let (cols, rows) = (cols as usize, rows as usize);
        let mut map = ClearanceMap {
            bounds,
            origin: vec2(bounds.min[0], bounds.min[1]),
            cell,
            cols,
            rows,
            max_distance,
            coverage: vec![0; cols * rows],
            values: vec![0.0; cols * rows],
            block_max: vec![0.0; cols.div_ceil(block) * rows.div_ceil(block)],
            block,
            shapes: BTreeMap::new(),
            inexact: 0,
        };
        for o in world.obstacles() {
            map.rasterise(&o.shape, true)?;
            map.shapes.insert(o.id, o.shape.clone());
        }
        map.recompute([0, 0, cols, rows]);
        Ok(map)
    }

    /// Brings the map up to date with `world` (same bounds): re-rasterises the
    /// obstacles added, removed or changed since the map last saw it and recomputes
    /// the window they affect (module docs). A world with other bounds is rebuilt.
    ///
    /// # Errors
    /// As [`Self::new`]; the map is then rebuilt from scratch or left as it was.
    pub fn update(&mut self, world: &World) -> Result<ClearanceUpdate> {
        if *world.bounds() != self.bounds {
            *self = Self::with_block(world, self.cell, self.max_distance, self.block)?;
            let cells = self.values.len();
            return Ok(ClearanceUpdate {
                changed_obstacles: world.obstacles().len(),
                recomputed_cells: cells,
                full_rebuild: true,
            });
        }
        let mut now: BTreeMap<ObstacleId, &Shape> = world.obstacles().iter().map(|o| (o.id, &o.shape)).collect();
        let mut removed = Vec::new();
        for (id, shape) in &self.shapes {
            match now.get(id) {
                Some(s) if *s == shape => {
                    now.remove(id);
                }
                _ => removed.push(*id),
            }
        }
        let added: Vec<(ObstacleId, Shape)> = now.into_iter().map(|(id, s)| (id, s.clone())).collect();
        let changed = removed.len() + added.len();
        if changed == 0 {
            return Ok(ClearanceUpdate::default());
        }
        let mut dirty = [usize::MAX, usize::MAX, 0, 0];
        for id in removed {
            let shape = self.shapes.remove(&id).expect("listed from the map's own shapes");
            let r = self.rasterise(&shape, false)?;
            merge(&mut dirty, r);
        }
        for (id, shape) in added {
            let r = self.rasterise(&shape, true)?;
            merge(&mut dirty, r);
            self.shapes.insert(id, shape);
        }
        if dirty[0] >= dirty[2] || dirty[1] >= dirty[3] {
            return Ok(ClearanceUpdate { changed_obstacles: changed, ..Default::default() });
        }
        let window = self.widened(dirty);
        let area = (window[2] - window[0]) * (window[3] - window[1]);
        let full = 2 * area > self.values.len();
        let recomputed = if full { self.recompute([0, 0, self.cols, self.rows]) } else { self.recompute(window) };
        Ok(ClearanceUpdate { changed_obstacles: changed, recomputed_cells: recomputed, full_rebuild: full })
    }

    /// Recomputes the values of the cells in `window` (`[col0, row0, col1, row1)`)
    /// from the blocked cells within `max_distance` of it; returns the cell count.
    fn recompute(&mut self, window: [usize; 4]) -> usize {
        let src = self.widened(window);
        let (w, h) = (src[2] - src[0], src[3] - src[1]);
        let cols = self.cols;
        let coverage = &self.coverage;
        let (cell, origin, bounds, cap) = (self.cell, self.origin, self.bounds, self.max_distance);
        let limit = (cap / cell).powi(2) * (1.0 + 1e-9);
        // The window's rows of the map, each `cols` values; the transform's row `r` is
        // map row `src[1] + r`.
        let rows_out = &mut self.values[window[1] * cols..window[3] * cols];
        let to_side: Vec<f64> = (window[0]..window[2])
            .map(|gc| {
                let x = origin.x + (gc as f64 + 0.5) * cell;
                (x - bounds.min[0]).min(bounds.max[0] - x)
            })
            .collect();
        // The stored value of every squared distance the transform reports up to the
        // limit, by quarter cells squared (each is a multiple of 1/4): a look-up
        // instead of a square root per cell. `f32_down` is monotone, so rounding each
        // term of the minimum first gives the same value; beyond the limit the
        // distance term exceeds the cap, which the other terms do not.
        let quarters = (4.0 * limit).floor();
        let by_quarter: Option<Vec<f32>> = (quarters <= MAX_QUARTERS as f64)
            .then(|| (0..=quarters as usize).map(|k| f32_down((0.25 * k as f64).sqrt() * cell)).collect());
        let side_down: Vec<f32> = to_side.iter().map(|&d| f32_down(d)).collect();
        squared_distances(
            w,
            h,
            limit,
            &coverage[src[1] * cols + src[0]..],
            cols,
            rows_out,
            cols,
            window[1] - src[1],
            |r, row, values| {
                let y = origin.y + ((src[1] + r) as f64 + 0.5) * cell;
                // `Bounds::inner_distance` split by axis (min is exact in any order).
                let cap_y = (y - bounds.min[1]).min(bounds.max[1] - y).min(cap);
                let row = &row[window[0] - src[0]..window[2] - src[0]];
                let values = &mut values[window[0]..window[2]];
                if let Some(table) = &by_quarter {
                    let cap_y = f32_down(cap_y);
                    let lesser = |a: f32, b: f32| if a < b { a } else { b };
                    for ((v, &sq), &dx) in values.iter_mut().zip(row).zip(&side_down) {
                        // `as` saturates: `inf` is past the table.
                        let d = table.get((4.0 * sq) as usize).copied().unwrap_or(f32::INFINITY);
                        *v = lesser(lesser(d, dx), cap_y);
                    }
                } else {
                    for ((v, &sq), &dx) in values.iter_mut().zip(row).zip(&to_side) {
                        *v = f32_down((sq.sqrt() * cell).min(dx).min(cap_y));
                    }
                }
            },
        );
        self.refresh_blocks(window);
        (window[2] - window[0]) * (window[3] - window[1])
    }

    /// Recomputes [`Self::block_max`] of the blocks meeting `window`, block rows in
    /// parallel (each block's maximum is computed alone: any thread count gives the
    /// same result).
    fn refresh_blocks(&mut self, window: [usize; 4]) {
        let (bcols, k, cols, rows) = (self.block_cols(), self.block, self.cols, self.rows);
        let (bc0, bc1) = (window[0] / k, window[2].div_ceil(k));
        let (br0, br1) = (window[1] / k, window[3].div_ceil(k));
        let values = &self.values;
        self.block_max[br0 * bcols..br1 * bcols].par_chunks_mut(bcols).enumerate().for_each(|(i, maxima)| {
            let br = br0 + i;
            let maxima = &mut maxima[bc0..bc1];
            maxima.fill(f32::NEG_INFINITY);
            for r in br * k..((br + 1) * k).min(rows) {
                let row = &values[r * cols + bc0 * k..r * cols + (bc1 * k).min(cols)];
                // `a > b ? a : b` (values are never NaN): one instruction, unlike `f32::max`.
                let greater = |a: f32, b: f32| if a > b { a } else { b };
                for (best, part) in maxima.iter_mut().zip(row.chunks(k)) {
                    *best = part.iter().copied().fold(*best, greater);
                }
            }
        });
    }

    /// Block side in cells.
    pub fn block(&self) -> usize {
        self.block
    }

    /// Columns of blocks (the last may be partial).
    pub fn block_cols(&self) -> usize {
        self.cols.div_ceil(self.block)
    }

    /// Rows of blocks.
    pub fn block_rows(&self) -> usize {
        self.rows.div_ceil(self.block)
    }

    /// Largest value (m) of each block, row-major over blocks: a block holds a cell
    /// of clearance `v` or more exactly when its entry is at least `v`.
    pub fn block_max(&self) -> &[f32] {
        &self.block_max
    }

    /// The block holding cell index `i` (row-major over cells).
    pub fn block_of(&self, i: usize) -> usize {
        let (c, r) = (i % self.cols, i / self.cols);
        (r / self.block) * self.block_cols() + c / self.block
    }

    /// `window` widened by `max_distance` (and a cell) on every side, within the grid:
    /// every cell whose value a cell of `window` can affect, or be affected by.
    fn widened(&self, window: [usize; 4]) -> [usize; 4] {
        let reach = (self.max_distance / self.cell).ceil() as usize + 1;
        [
            window[0].saturating_sub(reach),
            window[1].saturating_sub(reach),
            (window[2] + reach).min(self.cols),
            (window[3] + reach).min(self.rows),
        ]
    }

    /// Adds (`add`) or removes one obstacle's cover; returns the cell range touched.
    fn rasterise(&mut self, shape: &Shape, add: bool) -> Result<[usize; 4]> {
        let mut touched = [usize::MAX, usize::MAX, 0, 0];
        let mut cells = Vec::new();
        if !self.covered_cells(shape, &mut cells)? {
            self.inexact = if add { self.inexact + 1 } else { self.inexact.saturating_sub(1) };
        }
        for &i in &cells {
            let c = &mut self.coverage[i];
            *c = if add {
                c.checked_add(1).ok_or_else(|| {
                    Error::argument("obstacles", "more than 65535 obstacles overlap one clearance-map cell")
                })?
            } else {
                c.checked_sub(1).ok_or_else(|| Error::Internal("clearance map coverage below zero".into()))?
            };
            let (col, row) = (i % self.cols, i / self.cols);
            merge(&mut touched, [col, row, col + 1, row + 1]);
        }
        Ok(touched)
    }

    /// Indices of the cells `shape` blocks (each once per part that meets it);
    /// true if they cover exactly the shape.
    fn covered_cells(&self, shape: &Shape, out: &mut Vec<usize>) -> Result<bool> {
        let s = self.cell;
        let range = |lo: Vec2, hi: Vec2| {
            let (c0, c1, ex) = open_range(lo.x, hi.x, self.origin.x, s, self.cols);
            let (r0, r1, ey) = open_range(lo.y, hi.y, self.origin.y, s, self.rows);
            (c0, c1, r0, r1, ex && ey)
        };
        let mut exact = false;
        match shape {
            Shape::Compound { parts } => {
                exact = true;
                for p in parts {
                    exact &= self.covered_cells(p, out)?;
                }
            }
            Shape::Rectangle { center, size, angle } if angle.sin().abs() < 1e-12 || angle.cos().abs() < 1e-12 => {
                let half =
                    if angle.sin().abs() < 1e-12 { vec2(size[0], size[1]) } else { vec2(size[1], size[0]) } * 0.5;
                let c = vec2(center[0], center[1]);
                let (c0, c1, r0, r1, on_edges) = range(c - half, c + half);
                exact = on_edges;
                for r in r0..r1 {
                    out.extend((c0..c1).map(|col| r * self.cols + col));
                }
            }
            Shape::Circle { center, radius } => {
                let c = vec2(center[0], center[1]);
                let (c0, c1, r0, r1, _) = range(c - Vec2::splat(*radius), c + Vec2::splat(*radius));
                let reach = radius + SNAP * s;
                for r in r0..r1 {
                    for col in c0..c1 {
                        let lo = self.origin + vec2(col as f64 * s, r as f64 * s);
                        let nearest = c.clamp(lo, lo + Vec2::splat(s));
                        if (nearest - c).length() < reach {
                            out.push(r * self.cols + col);
                        }
                    }
                }
            }
            other => {
                let (pose, parry) = other.to_parry()?;
                let aabb = parry.compute_aabb(&pose);
                let (c0, c1, r0, r1, _) = range(aabb.mins, aabb.maxs);
                let square = Cuboid::new(Vec2::splat(0.5 * s));
                for r in r0..r1 {
                    for col in c0..c1 {
                        let centre = self.cell_center(col, r);
                        let hit = query::intersection_test(&PPose::new(centre, 0.0), &square, &pose, parry.as_ref())
                            .map(|r| r.intersecting)
                            .unwrap_or(true);
                        if hit {
                            out.push(r * self.cols + col);
                        }
                    }
                }
            }
        }
        Ok(exact)
    }

    /// How much the true clearance of a cell centre may exceed its value (below the
    /// cap): a cell diagonal, or 0 (to `f32` rounding) when every obstacle is a
    /// rectangle on cell edges, as for worlds made from occupancy grids.
    pub fn overstatement(&self) -> f64 {
        if self.inexact == 0 {
            0.0
        } else {
            std::f64::consts::SQRT_2 * self.cell
        }
    }

    /// Cell size (m).
    pub fn cell(&self) -> f64 {
        self.cell
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The cap on stored values (m).
    pub fn max_distance(&self) -> f64 {
        self.max_distance
    }

    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// Row-major values (m), row 0 at the bottom.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// Value of cell `(col, row)` (m). Panics out of range.
    pub fn value(&self, col: usize, row: usize) -> f64 {
        f64::from(self.values[row * self.cols + col])
    }

    /// True if an obstacle meets cell `(col, row)`.
    pub fn is_blocked(&self, col: usize, row: usize) -> bool {
        self.coverage[row * self.cols + col] > 0
    }

    /// World position of the centre of cell `(col, row)`.
    pub fn cell_center(&self, col: usize, row: usize) -> Vec2 {
        self.origin + vec2((col as f64 + 0.5) * self.cell, (row as f64 + 0.5) * self.cell)
    }

    /// The cell containing `p`, if inside the grid.
    pub fn cell_of(&self, p: Vec2) -> Option<(usize, usize)> {
        let l = (p - self.origin) / self.cell;
        if !(l.x >= 0.0 && l.y >= 0.0) {
            return None;
        }
        // Truncation is the floor of a non-negative number, and inline where `floor`
        // is a library call on the baseline x86-64 target.
        let (c, r) = (l.x as usize, l.y as usize);
        (c < self.cols && r < self.rows).then_some((c, r))
    }

    /// The cell containing `p`, or the grid cell nearest to it when `p` is outside.
    pub fn nearest_cell(&self, p: Vec2) -> (usize, usize) {
        let l = (p - self.origin) / self.cell;
        let clamp = |v: f64, n: usize| if v.is_nan() { 0 } else { v.floor().clamp(0.0, (n - 1) as f64) as usize };
        (clamp(l.x, self.cols), clamp(l.y, self.rows))
    }

    /// A lower bound on the true clearance of `p` (capped at `max_distance`): the
    /// value of its cell minus the distance from `p` to that cell's centre; `None`
    /// outside the grid.
    pub fn clearance_bound(&self, p: Vec2) -> Option<f64> {
        let (c, r) = self.cell_of(p)?;
        Some(self.value(c, r) - (p - self.cell_center(c, r)).length())
    }
}

fn merge(acc: &mut [usize; 4], r: [usize; 4]) {
    if r[0] >= r[2] || r[1] >= r[3] {
        return;
    }
    *acc = [acc[0].min(r[0]), acc[1].min(r[1]), acc[2].max(r[2]), acc[3].max(r[3])];
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{grid_world, GridConversion, OccupancyGrid};
    use crate::world::{Obstacle, WorldUpdate};
    use proptest::prelude::*;

    fn shape_strategy() -> impl Strategy<Value = Shape> {
        prop_oneof![
            (1.0f64..29.0, 1.0f64..19.0, 0.2f64..4.0).prop_map(|(x, y, r)| Shape::Circle { center: [x, y], radius: r }),
            (1.0f64..29.0, 1.0f64..19.0, 0.2f64..6.0, 0.2f64..6.0, 0.0f64..3.2)
                .prop_map(|(x, y, w, h, a)| Shape::Rectangle { center: [x, y], size: [w, h], angle: a }),
            (1.0f64..29.0, 1.0f64..19.0, 0.2f64..6.0, 0.2f64..6.0).prop_map(|(x, y, w, h)| Shape::Rectangle {
                center: [x, y],
                size: [w, h],
                angle: 0.0
            }),
            (1.0f64..25.0, 1.0f64..15.0, 1.0f64..5.0).prop_map(|(x, y, d)| Shape::Polygon {
                points: vec![[x, y], [x + d, y], [x + d, y + d], [x + 0.5 * d, y + 0.3 * d], [x, y + d]],
            }),
        ]
    }

    fn world(shapes: &[Shape]) -> World {
        let obstacles = shapes.iter().enumerate().map(|(i, s)| Obstacle::new(i as u64, s.clone())).collect();
        World::new(Bounds::new(0.0, 0.0, 30.0, 20.0), obstacles).unwrap()
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

        /// `min(true, cap) >= v >= min(true, cap) - s sqrt(2)` at every cell centre.
        #[test]
        fn bounds_the_true_clearance_at_every_centre(
            shapes in proptest::collection::vec(shape_strategy(), 0..5), cell in 0.3f64..1.3
        ) {
            let w = world(&shapes);
            let map = ClearanceMap::new(&w, cell, 6.0).unwrap();
            for r in 0..map.rows() {
                for c in 0..map.cols() {
                    let p = map.cell_center(c, r);
                    let truth = w.point_clearance(p, 6.0).clamp(0.0, 6.0);
                    let truth = if w.bounds().contains(p) { truth } else { w.bounds().inner_distance(p) };
                    let v = map.value(c, r);
                    prop_assert!(v <= truth + 1e-9, "cell ({c}, {r}) at {p:?}: map {v} > true {truth}");
                    prop_assert!(v >= truth - cell * std::f64::consts::SQRT_2 - 1e-9, "cell ({c}, {r}): map {v} << true {truth}");
                }
            }
        }

        #[test]
        fn local_update_equals_full_rebuild(
            shapes in proptest::collection::vec(shape_strategy(), 1..5),
            extra in shape_strategy(),
            dx in -6.0f64..6.0,
            which in 0usize..3,
        ) {
            let mut w = world(&shapes);
            let mut map = ClearanceMap::new(&w, 0.4, 3.0).unwrap();
            let update = match which {
                0 => WorldUpdate::Add(Obstacle::new(99, extra)),
                1 => WorldUpdate::Remove { id: ObstacleId(0) },
                _ => WorldUpdate::Move { id: ObstacleId(0), target: crate::world::MoveTarget::Shape(shapes[0].translated(vec2(dx, 0.5 * dx))) },
            };
            update.apply(&mut w).unwrap();
            let stats = map.update(&w).unwrap();
            prop_assert_eq!(stats.changed_obstacles, if which == 2 && dx == 0.0 { 0 } else { if which == 2 { 2 } else { 1 } });
            let full = ClearanceMap::new(&w, 0.4, 3.0).unwrap();
            prop_assert_eq!(&map.coverage, &full.coverage);
            prop_assert_eq!(map.inexact, full.inexact);
            prop_assert!(map.values().iter().zip(full.values()).all(|(a, b)| a.to_bits() == b.to_bits()));
            prop_assert_eq!(map.block_max(), full.block_max());
            // Each block's entry is the largest value of its cells.
            let mut brute = vec![f32::NEG_INFINITY; map.block_max().len()];
            for (i, &v) in map.values().iter().enumerate() {
                let b = map.block_of(i);
                brute[b] = brute[b].max(v);
            }
            prop_assert_eq!(map.block_max(), &brute[..]);
        }
    }

    #[test]
    fn grid_worlds_get_aligned_cells_and_exact_values() {
        // A room of 4 m cells with a one-cell door.
        let rows = ["#######", "#.....#", "#.....#", "###.###", "#.....#", "#######"];
        let grid = OccupancyGrid::from_text(&rows, 4.0, crate::geometry::Pose::new(0.0, 0.0, 0.0)).unwrap();
        let world = grid_world(&grid, &GridConversion::default()).unwrap();
        let car = Vehicle::paper_car();
        let cell = ClearanceMap::cell_size_for(&world, &car);
        assert!(
            (4.0 / cell - (4.0 / cell).round()).abs() < 1e-9 && cell <= car.width / CELLS_PER_VEHICLE_WIDTH,
            "{cell}"
        );
        let map = ClearanceMap::for_vehicle(&world, &car).unwrap();
        assert_eq!(map.overstatement(), 0.0);
        // Every centre is exact: the blocked cells are exactly the occupied ones.
        for r in 0..map.rows() {
            for c in 0..map.cols() {
                let p = map.cell_center(c, r);
                let truth = world.point_clearance(p, map.max_distance()).max(0.0);
                assert!((map.value(c, r) - truth).abs() < 1e-5, "({c}, {r}): {} vs {truth}", map.value(c, r));
            }
        }
        // The door's centre is 2 m from both jambs.
        let door = vec2(14.0, 10.0);
        assert!((map.clearance_bound(door).unwrap() - 2.0).abs() < 0.25);
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

        /// A short cap (few taps, values by table) and a long one (lower envelope,
        /// square roots) give the same bits wherever the long one is below the short cap.
        #[test]
        fn short_and_long_caps_agree_below_the_short_one(
            shapes in proptest::collection::vec(shape_strategy(), 0..5), cell in 0.05f64..0.4, short in 0.3f64..3.0
        ) {
            let w = world(&shapes);
            let near = ClearanceMap::new(&w, cell, short).unwrap();
            // Over 128 cells: past the taps' reach and the table's length.
            let far = ClearanceMap::new(&w, cell, 130.0 * cell).unwrap();
            let cap = f32_down(short);
            for (i, (a, b)) in near.values().iter().zip(far.values()).enumerate() {
                prop_assert!(if *b < cap { a.to_bits() == b.to_bits() } else { *a == cap }, "cell {i}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn any_thread_count_builds_the_same_map() {
        // Several strips of columns and block rows; circles, rectangles and a polygon.
        let shapes = [
            Shape::Circle { center: [7.0, 6.0], radius: 2.5 },
            Shape::aabb_rect(vec2(12.0, 2.0), vec2(13.0, 15.0)),
            Shape::Polygon { points: vec![[20.0, 4.0], [27.0, 5.0], [22.0, 12.0]] },
        ];
        let w = world(&shapes);
        let build = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| ClearanceMap::new(&w, 0.1, 4.0).unwrap())
        };
        let one = build(1);
        assert!(one.cols() > 128, "{} columns", one.cols());
        for threads in [2, 3] {
            let many = build(threads);
            assert!(one.values().iter().zip(many.values()).all(|(a, b)| a.to_bits() == b.to_bits()));
            assert_eq!(one.block_max(), many.block_max());
        }
    }

    #[test]
    fn the_budget_caps_a_2048_m_map_at_1_m_cells() {
        let w = World::new(Bounds::new(0.0, 0.0, 2048.0, 2048.0), vec![]).unwrap();
        let cell = ClearanceMap::cell_size_for(&w, &Vehicle::paper_car());
        assert!((cell - 1.0).abs() < 1e-6, "{cell}");
        let small = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![]).unwrap();
        assert_eq!(ClearanceMap::cell_size_for(&small, &Vehicle::paper_car()), 2.5 / 4.0);
        assert_eq!(ClearanceMap::cell_size_with(&small, &Vehicle::paper_car(), 8.0), 2.5 / 8.0);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let w = World::new(Bounds::new(0.0, 0.0, 10.0, 10.0), vec![]).unwrap();
        assert!(ClearanceMap::new(&w, 0.0, 1.0).is_err());
        assert!(ClearanceMap::new(&w, 1.0, f64::NAN).is_err());
        assert!(ClearanceMap::new(&w, 1e-4, 1.0).unwrap_err().to_string().contains("cells"));
    }

    #[test]
    fn f32_rounding_never_goes_up() {
        for v in [0.1f64, 1.0 / 3.0, 2047.9999999, -0.3, 0.0, 1e-50, -1e-50, 0.5, f64::INFINITY] {
            let f = f32_down(v);
            assert!(f64::from(f) <= v, "{v}");
            // The largest such f32: the next one up is above v.
            let up = match f {
                f if f.is_infinite() && f > 0.0 => f,
                f if f > 0.0 => f32::from_bits(f.to_bits() + 1),
                0.0 => f32::from_bits(1),
                f => f32::from_bits(f.to_bits() - 1),
            };
            assert!(f.is_infinite() || f64::from(up) > v, "{v}: {f}");
        }
        assert_eq!(f32_down(0.5), 0.5);
        assert_eq!(f32_down(0.0).to_bits(), 0.0f32.to_bits());
    }
}
