//! Route search on the clearance map: the shortest corridor a disc of the
//! vehicle's half-width (plus margin) can follow from start to goal, as a polyline
//! in metres. It is a prior path for the directive force that finds one-cell doors
//! and maze corridors at once, where sampling rarely threads them.
//!
//! - [`astar`]: A* over raster cells ([`CellSearch`]).
//! - [`find_route`]: coarse to fine. A* first runs on the map's blocks
//!   ([`ClearanceMap::block`] cells a side, each as passable and as cheap
//!   as its best cell; weighted A*, [`BLOCK_INFLATION`]), then on the cells of the blocks along that coarse route
//!   and their neighbours (a corridor of [`CORRIDOR_CELLS`] a side). A block step
//!   needs passable cells facing each other across the blocks' common edge (or a
//!   passable corner, [`block_step_has_cells`]); every cell route maps onto a block
//!   route, so no block route means no cell route at all. Where the block route
//!   passes and the cells cannot (a block whose passable cells are not joined
//!   inside it), the stuck block is closed and the block search runs again
//!   ([`BLOCK_REPAIRS`] times at most); then the cell search covers the whole map,
//!   so a route is found whenever one exists.
//! - [`simplify`]: string pulling and corner easing on the map.
//! - [`GridRouteSource`]: the [`crate::optimize::bank::PriorPathSource`] that gives the
//!   best route, then alternatives of other homotopy.
//!
//! Soundness: a cell is passable when its value is at least `radius`, and the disc
//! is then free along every step the search takes. A value is the distance from the
//! cell's centre to the nearest blocked square or bound edge (or the cap), and every
//! obstacle lies in the blocked squares ([`ClearanceMap`]); so it suffices that every
//! point of a step is at least as far from each blocked square as one of the
//! passable cells the step needs:
//! - a side step between centres `a` and `b`: a blocked square in the columns (rows)
//!   of `a` or `b` is as near to the end in its column as to any point of the step;
//!   one beyond them is nearest to the end on its side; a bound edge is a line, so
//!   its distance is least at an end;
//! - a diagonal step, which the search takes only when both side cells are passable
//!   too: a blocked square beyond the 2 x 2 cells is nearest to an end unless the
//!   step's nearest point to it is inside the step, and then (it lies toward a side
//!   cell, the offsets `u, w >= 1/2` cells of that side cell's centre to it differing
//!   by at most 1, so `(u - w)^2 <= 2 (u + w) + 1`) that side cell's centre is at
//!   least as near to it.
//!
//! So a corridor admits the disc when it is only a hair wider than it, as the car's
//! fit does, rather than half a cell diagonal wider. The pieces from the start and
//! to the goal are checked exactly with `World::segment_collides`; shortcuts by the
//! map's proven bound.

pub mod astar;
pub mod simplify;
mod source;

pub use astar::{CellPath, CellSearch};
pub use source::{GridRouteConfig, GridRouteSource};

use crate::geometry::{polyline_length, Vec2};
use crate::world::{ClearanceMap, World};

/// Cells (at least) that the corridor reaches on each side of the block route: about
/// a vehicle width at the usual cell size, so the cell route can swing around the
/// corners the block route cuts.
const CORRIDOR_CELLS: usize = 8;

/// Block routes tried after the first, each without the block where the cells of
/// the one before got stuck, before the cell search covers the whole map.
const BLOCK_REPAIRS: usize = 8;

/// Extra cost per metre of chosen cells (alternatives raise it near earlier routes),
/// with each block's least value for the block-level search.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Penalty {
    cells: Vec<f32>,
    blocks: Vec<f32>,
}

impl Penalty {
    /// No extra cost anywhere on `map`.
    pub fn new(map: &ClearanceMap) -> Self {
        Penalty { cells: vec![0.0; map.values().len()], blocks: vec![0.0; map.block_max().len()] }
    }

    /// Adds `amount` to each of `cells` (indices on `map`, each once).
    pub fn add(&mut self, map: &ClearanceMap, cells: &[usize], amount: f32) {
        if self.cells.len() != map.values().len() {
            *self = Self::new(map);
        }
        for &i in cells {
            self.cells[i] += amount;
        }
        let mut blocks: Vec<usize> = cells.iter().map(|&i| map.block_of(i)).collect();
        blocks.sort_unstable();
        blocks.dedup();
        let (bcols, cols) = (map.block_cols(), map.cols());
        for b in blocks {
            let k = map.block();
            let (c0, r0) = ((b % bcols) * k, (b / bcols) * k);
            let mut least = f32::INFINITY;
            for r in r0..(r0 + k).min(map.rows()) {
                for &v in &self.cells[r * cols + c0..r * cols + (c0 + k).min(cols)] {
                    least = least.min(v);
                }
            }
            self.blocks[b] = least;
        }
    }

    /// Extra cost of cell `i`.
    pub fn cell(&self, i: usize) -> f64 {
        self.cells.get(i).map_or(0.0, |&v| f64::from(v))
    }

    /// Least extra cost of a cell of block `b`.
    pub fn block(&self, b: usize) -> f64 {
        self.blocks.get(b).map_or(0.0, |&v| f64::from(v))
    }
}

/// Heuristic factor of the block-level search (weighted A*): the block route picks
/// the corridor, the exact cell search inside it the route.
pub const BLOCK_INFLATION: f64 = 3.0;

/// Reusable buffers of [`find_route`]: the block-level and cell-level searches and
/// the corridor between them.
#[derive(Clone, Debug)]
pub struct RouteSearch {
    coarse: CellSearch,
    fine: CellSearch,
    corridor: Vec<u32>,
    /// The corridor's cells (same stamp), so the cell search tests one entry per cell.
    corridor_cells: Vec<u32>,
    stamp: u32,
    /// Blocks closed by the repairs of the current search.
    closed: Vec<usize>,
    /// Blocks and cells expanded by the last search, and whether it fell back to
    /// the whole map.
    expanded: (usize, usize),
    fell_back: bool,
}

impl Default for RouteSearch {
    fn default() -> Self {
        RouteSearch {
            coarse: CellSearch::inflated(BLOCK_INFLATION),
            fine: CellSearch::default(),
            corridor: Vec::new(),
            corridor_cells: Vec::new(),
            stamp: 0,
            closed: Vec::new(),
            expanded: (0, 0),
            fell_back: false,
        }
    }
}

impl RouteSearch {
    /// (blocks, cells) the last search expanded.
    pub fn expanded(&self) -> (usize, usize) {
        self.expanded
    }

    /// True when the last cell search found no route in the block route's corridors
    /// and searched the whole map.
    pub fn fell_back(&self) -> bool {
        self.fell_back
    }

    /// Marks the blocks of `path` and `extra`, grown by `k` rings; the new stamp.
    fn mark_corridor(&mut self, map: &ClearanceMap, path: &[usize], extra: &[usize], k: usize) -> u32 {
        let n = map.block_max().len();
        if self.corridor.len() != n || self.corridor_cells.len() != map.values().len() {
            self.corridor = vec![0; n];
            self.corridor_cells = vec![0; map.values().len()];
            self.stamp = 0;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.corridor.fill(0);
            self.corridor_cells.fill(0);
            self.stamp = 1;
        }
        let (bcols, brows, side, cols, rows) =
            (map.block_cols(), map.block_rows(), map.block(), map.cols(), map.rows());
        let stamp = self.stamp;
        let (corridor, cells) = (&mut self.corridor, &mut self.corridor_cells);
        let mut mark = |nr: usize, nc: usize| {
            let block = &mut corridor[nr * bcols + nc];
            if *block == stamp {
                return;
            }
            *block = stamp;
            for row in nr * side..((nr + 1) * side).min(rows) {
                let from = row * cols + nc * side;
                let to = row * cols + ((nc + 1) * side).min(cols);
                cells[from..to].fill(stamp);
            }
        };
        // The square of the block before: all marked, so a route's next block (a
        // neighbour) visits only the rim its own square adds.
        let mut before: Option<[usize; 4]> = None;
        for &b in path.iter().chain(extra) {
            let (c, r) = (b % bcols, b / bcols);
            let square = [r.saturating_sub(k), (r + k).min(brows - 1), c.saturating_sub(k), (c + k).min(bcols - 1)];
            let [r0, r1, c0, c1] = square;
            for nr in r0..=r1 {
                match before {
                    Some([pr0, pr1, pc0, pc1]) if (pr0..=pr1).contains(&nr) => {
                        (c0..pc0.min(c1 + 1)).for_each(|nc| mark(nr, nc));
                        (c0.max(pc1 + 1)..=c1).for_each(|nc| mark(nr, nc));
                    }
                    _ => (c0..=c1).for_each(|nc| mark(nr, nc)),
                }
            }
            before = Some(square);
        }
        self.stamp
    }
}

/// What a route must keep and what it prefers.
#[derive(Clone, Debug, PartialEq)]
pub struct RouteCost {
    /// Disc radius the route must keep free (m).
    pub radius: f64,
    /// Clearance (m) below which a cell costs extra, so routes keep to the middle of
    /// wide streets and swing wide around corners where there is room.
    pub preferred: f64,
    /// Extra cost per metre in a cell at the hard minimum, falling linearly to 0 at
    /// `preferred` (0: plain shortest route).
    pub weight: f64,
    /// Turning radius used to ease corners (m; 0: no easing).
    pub turning_radius: f64,
    /// When the disc does not fit at the goal point itself (a goal cell in a narrow
    /// spot), the route may end at any passable cell within this distance of it: the
    /// goal region's tolerance (m; 0: only at the goal point).
    pub goal_reach: f64,
    /// Clearance beyond `radius` that a passable cell must have (m; 0: the disc just
    /// fits, see the module's soundness note). Some room keeps the search out of
    /// places where a block route passes and its cells barely do, which cost repairs.
    pub room: f64,
}

impl RouteCost {
    /// Weight of a cell of clearance `v` (infinite below `radius + room`: the disc fits
    /// along every step between cells above it, see the module's soundness note).
    pub fn cell_weight(&self, v: f64) -> f64 {
        self.weights()(v)
    }

    /// [`Self::cell_weight`] as a function of the value, with the terms that depend
    /// only on the cost computed once (searches call it per cell).
    pub fn weights(&self) -> impl Fn(f64) -> f64 {
        let hard = self.radius + self.room;
        let span = (self.preferred - hard).max(1e-9);
        let (preferred, weight) = (self.preferred, self.weight);
        move |v| {
            if v < hard {
                return f64::INFINITY;
            }
            1.0 + weight * ((preferred - v) / span).clamp(0.0, 1.0)
        }
    }
}

/// A route found on the clearance map.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Polyline from the start to the goal (m), simplified and eased.
    pub points: Vec<Vec2>,
    /// Its length (m).
    pub length: f64,
    /// The cell route it was simplified from (cell centres between start and goal).
    pub cell_points: Vec<Vec2>,
    /// Blocks and cells the search expanded.
    pub expanded: usize,
}

/// Passable cells within `reach` of `p` that a straight free segment joins to `p`,
/// nearest first (at most `limit` exact segment checks), with the segment lengths.
fn anchors(
    map: &ClearanceMap,
    world: &World,
    cost: &RouteCost,
    penalty: &Penalty,
    p: Vec2,
    reach: f64,
    limit: usize,
) -> Vec<(usize, f64)> {
    let lo = map.nearest_cell(p - Vec2::splat(reach));
    let hi = map.nearest_cell(p + Vec2::splat(reach));
    let mut near = Vec::new();
    for r in lo.1..=hi.1 {
        for c in lo.0..=hi.0 {
            let d = (map.cell_center(c, r) - p).length();
            let i = r * map.cols() + c;
            if d <= reach && (cost.cell_weight(map.value(c, r)) + penalty.cell(i)).is_finite() {
                near.push((i, d));
            }
        }
    }
    near.sort_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
    near.into_iter()
        .take(limit)
        .filter(|&(i, _)| !world.segment_collides(p, map.cell_center(i % map.cols(), i / map.cols()), cost.radius))
        .collect()
}

/// Whether a cell route can step from block `a` to its neighbour block `b`: for
/// blocks side by side, two passable cells face each other across their common
/// edge; for diagonal blocks, the four cells at their common corner are passable.
///
/// Every cell route still maps onto a block route that takes only such steps: a
/// cell step into a side block has its two cells (or, for a diagonal cell step, a
/// cell and a side cell, both passable) facing across the edge, and a cell step
/// across a block corner has all four corner cells passable. So the block level
/// still finds a route whenever the cells have one, and it no longer offers blocks
/// whose passable cells touch only across a corner, which no cell route joins.
fn block_step_has_cells(map: &ClearanceMap, a: usize, b: usize, passable: &impl Fn(usize, usize) -> bool) -> bool {
    let (bcols, k) = (map.block_cols(), map.block());
    let (ac, ar, bc, br) = (a % bcols, a / bcols, b % bcols, b / bcols);
    // The first column and row of the later block of each axis.
    let (x, y) = (ac.max(bc) * k, ar.max(br) * k);
    let (cols, rows) = (map.cols(), map.rows());
    match (ac != bc, ar != br) {
        // Side by side: cells `x - 1` and `x` of a row both blocks span.
        (true, false) => (ar * k..((ar + 1) * k).min(rows)).any(|r| passable(x - 1, r) && passable(x, r)),
        // One above the other.
        (false, true) => (ac * k..((ac + 1) * k).min(cols)).any(|c| passable(c, y - 1) && passable(c, y)),
        (true, true) => passable(x - 1, y - 1) && passable(x, y - 1) && passable(x - 1, y) && passable(x, y),
        (false, false) => true,
    }
}

/// A cheap route for `cost` from `start` to `goal` on `map` (built from `world`),
/// with `penalty` added to the cells' weights (alternatives raise it near earlier
/// routes): the cheapest within the corridor of the cheapest block route (module
/// docs). The route ends at `goal`, or, when the disc does not fit there, at the
/// passable cell within `cost.goal_reach` of it that the search reaches first.
/// `None` when no passable corridor joins them, or the start (or a goal the disc
/// fits at) has no free segment to a passable cell within `2 radius + 2 s`.
pub fn find_route(
    map: &ClearanceMap,
    world: &World,
    start: Vec2,
    goal: Vec2,
    cost: &RouteCost,
    penalty: &Penalty,
    search: &mut RouteSearch,
) -> Option<Route> {
    search.expanded = (0, 0);
    search.fell_back = false;
    let goal_fits = !world.disc_collides(goal, cost.radius);
    if world.disc_collides(start, cost.radius) || !(goal_fits || cost.goal_reach > 0.0) {
        return None;
    }
    let s = map.cell();
    let reach = 2.0 * (cost.radius + s);
    let starts = anchors(map, world, cost, penalty, start, reach, 32);
    let targets = if goal_fits {
        anchors(map, world, cost, penalty, goal, reach, 32)
    } else {
        // Cells of the goal region the disc fits in, ended at (no segment to the goal).
        let lo = map.nearest_cell(goal - Vec2::splat(cost.goal_reach));
        let hi = map.nearest_cell(goal + Vec2::splat(cost.goal_reach));
        let mut inside = Vec::new();
        for r in lo.1..=hi.1 {
            for c in lo.0..=hi.0 {
                let i = r * map.cols() + c;
                let fits = (cost.cell_weight(map.value(c, r)) + penalty.cell(i)).is_finite();
                if fits && (map.cell_center(c, r) - goal).length() <= cost.goal_reach {
                    inside.push((i, 0.0));
                }
            }
        }
        inside
    };
    // No passable cell to leave from or arrive at: no search can succeed, and one
    // would expand the whole of the start's region to find that out.
    if starts.is_empty() || targets.is_empty() {
        return None;
    }
    let reach = if goal_fits { reach } else { reach.max(cost.goal_reach + s) };
    let goal_cell = map.cell_of(goal)?;
    let goal_index = goal_cell.1 * map.cols() + goal_cell.0;
    let values = map.values();
    let weight_of = cost.weights();
    let cell_weight = |i: usize| weight_of(f64::from(values[i])) + penalty.cell(i);

    let block_max = map.block_max();
    let to_blocks = |anchors: &[(usize, f64)]| -> Vec<(usize, f64)> {
        anchors.iter().map(|&(i, c)| (map.block_of(i), c)).collect()
    };
    let (block_starts, block_targets) = (to_blocks(&starts), to_blocks(&targets));
    let ends: Vec<usize> = block_starts.iter().chain(&block_targets).map(|&(b, _)| b).collect();
    let block_side = map.block() as f64 * s;
    let rings = CORRIDOR_CELLS.div_ceil(map.block());
    // The corridor's cells carry its stamp; `None`: the whole map.
    let run_fine = |fine: &mut CellSearch, corridor: Option<(&[u32], u32)>| {
        fine.run(
            map.cols(),
            map.rows(),
            s,
            |i| if corridor.is_none_or(|(cells, stamp)| cells[i] == stamp) { cell_weight(i) } else { f64::INFINITY },
            &starts,
            &targets,
            goal_index,
            reach / s + 2.0,
        )
    };
    let passable = |c: usize, r: usize| weight_of(f64::from(values[r * map.cols() + c])).is_finite();
    let block_step = |a: usize, b: usize| block_step_has_cells(map, a, b, &passable);
    search.closed.clear();
    let mut path = None;
    for _ in 0..=BLOCK_REPAIRS {
        let closed = &search.closed;
        let blocks = search.coarse.run_with_steps(
            map.block_cols(),
            map.block_rows(),
            block_side,
            |b| {
                if closed.contains(&b) {
                    f64::INFINITY
                } else {
                    weight_of(f64::from(block_max[b])) + penalty.block(b)
                }
            },
            block_step,
            &block_starts,
            &block_targets,
            map.block_of(goal_index),
            reach / block_side + 2.0,
        );
        search.expanded.0 += search.coarse.expanded();
        let Some(blocks) = blocks else {
            if search.closed.is_empty() {
                // Every cell route maps onto a block route: there is none.
                return None;
            }
            break;
        };
        let stamp = search.mark_corridor(map, &blocks.cells, &ends, rings);
        path = run_fine(&mut search.fine, Some((&search.corridor_cells, stamp)));
        search.expanded.1 += search.fine.expanded();
        if path.is_some() {
            break;
        }
        // The block route passes where no cell route does (cells joined only across a
        // corner, which a car cannot cut): close the first block of it the cells did
        // not reach and look for another block route.
        let k = map.block();
        let reached = |b: usize| {
            let (c0, r0) = ((b % map.block_cols()) * k, (b / map.block_cols()) * k);
            (r0..(r0 + k).min(map.rows()))
                .any(|r| (c0..(c0 + k).min(map.cols())).any(|c| search.fine.reached(r * map.cols() + c)))
        };
        match blocks.cells.iter().copied().find(|&b| !reached(b)) {
            Some(b) if !ends.contains(&b) => search.closed.push(b),
            _ => break,
        }
    }
    if path.is_none() {
        search.fell_back = true;
        path = run_fine(&mut search.fine, None);
        search.expanded.1 += search.fine.expanded();
    }
    let path = path?;
    let centre = |i: usize| map.cell_center(i % map.cols(), i / map.cols());
    let mut cell_points = vec![start];
    cell_points.extend(path.cells.iter().map(|&i| centre(i)));
    if goal_fits {
        cell_points.push(goal);
    }
    let end = *cell_points.last().expect("the start at least");
    // A shortcut keeps the clearance the cell route had along the part it replaces,
    // up to the preferred clearance, less a diagonal of quantisation: of a cell, but
    // of no more than a quarter of the radius, or routes on coarse maps would hug
    // the corners they turn around (a car needs the room to swing wide).
    let bound: Vec<f64> = cell_points.iter().map(|&p| map.clearance_bound(p).unwrap_or(0.0)).collect();
    let slack = std::f64::consts::SQRT_2 * s.min(0.25 * cost.radius);
    let need = |i: usize, j: usize| {
        let kept = bound[i..=j].iter().copied().fold(f64::INFINITY, f64::min).min(cost.preferred);
        (kept - slack).max(cost.radius)
    };
    // The map's bound loses up to half a cell diagonal between centres: where that is
    // more than the slack a shortcut has (tight corridors, and shortcuts that keep
    // the clearance of a coarse map's route), the world's exact check decides.
    let sight = simplify::Sight { map, world: Some(world) };
    let kept = simplify::pull_string(sight, &cell_points, need);
    let mut pulled: Vec<Vec2> = kept.iter().map(|&i| cell_points[i]).collect();
    // A vertex keeps the clearance of both segments it joins.
    let seg_need: Vec<f64> = kept.windows(2).map(|w| need(w[0], w[1])).collect();
    let vertex_need: Vec<f64> = (0..kept.len())
        .map(|k| {
            let before = if k > 0 { seg_need[k - 1] } else { f64::INFINITY };
            before.min(seg_need.get(k).copied().unwrap_or(f64::INFINITY))
        })
        .collect();
    for _ in 0..3 {
        simplify::tighten(sight, &mut pulled, &vertex_need);
    }
    let points = if cost.turning_radius > 0.0 {
        simplify::ease_corners(sight, &pulled, cost.turning_radius, cost.radius)
    } else {
        pulled
    };
    let direct = !world.segment_collides(start, end, cost.radius);
    let points = if direct && polyline_length(&points) > (end - start).length() { vec![start, end] } else { points };
    let expanded = search.expanded.0 + search.expanded.1;
    Some(Route { length: polyline_length(&points), points, cell_points, expanded })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::world::{Bounds, Obstacle};

    /// A 4 m wide door in a wall across x = 50.
    fn door_world() -> World {
        let wall = |y0, y1| Shape::aabb_rect(vec2(48.0, y0), vec2(52.0, y1));
        World::new(
            Bounds::new(0.0, 0.0, 100.0, 60.0),
            vec![Obstacle::new(0, wall(0.0, 8.0)), Obstacle::new(1, wall(12.0, 60.0))],
        )
        .unwrap()
    }

    fn cost(radius: f64, turn: f64) -> RouteCost {
        RouteCost { radius, preferred: radius + turn, weight: 1.0, turning_radius: turn, goal_reach: 0.0, room: 0.0 }
    }

    #[test]
    fn threads_a_door_and_keeps_the_clearance() {
        let w = door_world();
        let map = ClearanceMap::new(&w, 0.25, 12.0).unwrap();
        let (a, b) = (vec2(10.0, 40.0), vec2(90.0, 50.0));
        let mut search = RouteSearch::default();
        for turn in [0.0, 3.5] {
            let r = find_route(&map, &w, a, b, &cost(1.3, turn), &Penalty::default(), &mut search)
                .expect("through the door");
            assert_eq!((r.points[0], *r.points.last().unwrap()), (a, b));
            for s in r.points.windows(2) {
                assert!(!w.segment_collides(s[0], s[1], 1.3), "segment {s:?} collides");
            }
            assert!(r.points.iter().any(|p| (p.x - 50.0).abs() < 6.0 && (p.y - 10.0).abs() < 3.0), "{:?}", r.points);
            // Simplified far below the cell route's vertex count, and not much longer than
            // the taut string through the door (about 100.6 m).
            assert!(r.points.len() < 12 && r.points.len() < r.cell_points.len() / 10, "{:?}", r.points);
            assert!(r.length < 112.0, "{}", r.length);
        }
        // A disc wider than the door does not fit.
        assert!(find_route(&map, &w, a, b, &cost(2.1, 0.0), &Penalty::default(), &mut search).is_none());
    }

    #[test]
    fn the_plain_cost_gives_the_shortest_route_and_clearance_weight_stays_off_walls() {
        // A pillar in the open: the shortest route grazes it, the weighted one keeps off.
        let w = World::new(
            Bounds::new(0.0, 0.0, 60.0, 40.0),
            vec![Obstacle::new(0, Shape::aabb_rect(vec2(25.0, 10.0), vec2(35.0, 30.0)))],
        )
        .unwrap();
        let map = ClearanceMap::new(&w, 0.25, 12.0).unwrap();
        let (a, b) = (vec2(5.0, 20.0), vec2(55.0, 20.0));
        let mut search = RouteSearch::default();
        let plain =
            RouteCost { radius: 1.0, preferred: 1.0, weight: 0.0, turning_radius: 0.0, goal_reach: 0.0, room: 0.0 };
        let short = find_route(&map, &w, a, b, &plain, &Penalty::default(), &mut search).unwrap();
        // Taut string around the inflated pillar: 2 * hypot(20, 11) + 10 ~ 55.65 m.
        let taut = 2.0 * 20.0f64.hypot(11.0) + 10.0;
        assert!(short.length >= taut - 0.01 && short.length < taut + 1.0, "{} {:?}", short.length, short.points);
        let wide = find_route(&map, &w, a, b, &cost(1.0, 4.0), &Penalty::default(), &mut search).unwrap();
        let min_clear = |pts: &[Vec2]| {
            pts.windows(2)
                .flat_map(|s| (0..=20).map(move |k| s[0] + (s[1] - s[0]) * (k as f64 / 20.0)))
                .map(|p| w.point_clearance(p, 20.0))
                .fold(f64::INFINITY, f64::min)
        };
        assert!(min_clear(&wide.points) > min_clear(&short.points) + 1.0, "{:?}", wide.points);
    }

    #[test]
    fn a_goal_where_the_disc_does_not_fit_is_reached_within_its_tolerance() {
        // The goal point is 1 m from a box: a 1.3 m disc does not fit there.
        let w = World::new(
            Bounds::new(0.0, 0.0, 100.0, 60.0),
            vec![Obstacle::new(0, Shape::aabb_rect(vec2(85.0, 0.0), vec2(95.0, 10.0)))],
        )
        .unwrap();
        let map = ClearanceMap::new(&w, 0.25, 12.0).unwrap();
        let (a, b) = (vec2(10.0, 30.0), vec2(90.0, 11.0));
        let mut search = RouteSearch::default();
        let exact = cost(1.3, 0.0);
        assert!(find_route(&map, &w, a, b, &exact, &Penalty::default(), &mut search).is_none());
        let within = RouteCost { goal_reach: 3.0, ..exact };
        let r = find_route(&map, &w, a, b, &within, &Penalty::default(), &mut search).expect("into the goal region");
        let end = *r.points.last().unwrap();
        assert!((end - b).length() <= 3.0 && !w.disc_collides(end, 1.3), "{end:?}");
        for seg in r.points.windows(2) {
            assert!(!w.segment_collides(seg[0], seg[1], 1.3), "{seg:?}");
        }
    }

    #[test]
    fn regression_a_corridor_a_hair_wider_than_the_disc_has_a_route() {
        // A 3 m corridor (y in [28.5, 31.5]) and a 1.251 m disc: 0.25 m to spare, less
        // than half a cell diagonal (0.265 m), which the search once demanded on top.
        let w = World::new(
            Bounds::new(0.0, 0.0, 100.0, 60.0),
            vec![
                Obstacle::new(0, Shape::aabb_rect(vec2(40.0, 0.0), vec2(60.0, 28.5))),
                Obstacle::new(1, Shape::aabb_rect(vec2(40.0, 31.5), vec2(60.0, 60.0))),
            ],
        )
        .unwrap();
        let map = ClearanceMap::new(&w, 0.375, 12.0).unwrap();
        let (a, b) = (vec2(10.0, 30.0), vec2(90.0, 30.0));
        let mut search = RouteSearch::default();
        let r = find_route(&map, &w, a, b, &cost(1.251, 3.5), &Penalty::default(), &mut search)
            .expect("through the corridor");
        assert_eq!((r.points[0], *r.points.last().unwrap()), (a, b));
        for seg in r.points.windows(2) {
            assert!(!w.segment_collides(seg[0], seg[1], 1.251), "{seg:?}");
        }
        // The best cells of the corridor are 1.3125 m from a wall: a disc just wider
        // stays out.
        assert!(find_route(&map, &w, a, b, &cost(1.32, 3.5), &Penalty::default(), &mut search).is_none());
    }

    #[test]
    fn a_thin_wall_is_not_crossed_at_the_block_level() {
        // 0.2 m walls with one door: the block route goes through the door, so the cell
        // search stays in its corridor.
        let wall = |y0, y1| Shape::aabb_rect(vec2(49.9, y0), vec2(50.1, y1));
        let w = World::new(
            Bounds::new(0.0, 0.0, 100.0, 60.0),
            vec![Obstacle::new(0, wall(0.0, 40.0)), Obstacle::new(1, wall(44.0, 60.0))],
        )
        .unwrap();
        let car = crate::vehicle::Vehicle::paper_car();
        let cell = 0.25;
        let map = ClearanceMap::with_block(&w, cell, 12.0, ClearanceMap::block_for(&car, cell)).unwrap();
        let mut search = RouteSearch::default();
        let r =
            find_route(&map, &w, vec2(10.0, 5.0), vec2(90.0, 5.0), &cost(1.0, 0.0), &Penalty::default(), &mut search)
                .expect("through the door");
        assert!(!search.fell_back(), "the corridor of the block route holds the route");
        assert!(r.points.iter().any(|p| (p.y - 42.0).abs() < 2.5), "{:?}", r.points);
    }

    #[test]
    fn a_block_step_needs_passable_cells_facing_across_the_edge_or_a_passable_corner() {
        // 8 x 8 cells of 1 m in blocks of 2: block (bc, br) is index br * 4 + bc.
        let w = World::new(Bounds::new(0.0, 0.0, 8.0, 8.0), vec![]).unwrap();
        let map = ClearanceMap::with_block(&w, 1.0, 4.0, 2).unwrap();
        let open = |cells: &'static [(usize, usize)]| move |c: usize, r: usize| cells.contains(&(c, r));
        // Side by side (blocks 0 and 1, common edge between columns 1 and 2).
        assert!(!block_step_has_cells(&map, 0, 1, &open(&[(1, 0), (2, 1)])), "cells touch only across a corner");
        assert!(block_step_has_cells(&map, 0, 1, &open(&[(1, 1), (2, 1)])));
        assert!(block_step_has_cells(&map, 1, 0, &open(&[(1, 0), (2, 0)])), "either direction");
        // One above the other (blocks 0 and 4, edge between rows 1 and 2).
        assert!(!block_step_has_cells(&map, 0, 4, &open(&[(0, 1), (1, 2)])));
        assert!(block_step_has_cells(&map, 4, 0, &open(&[(1, 1), (1, 2)])));
        // Diagonal (blocks 0 and 5, corner at (2, 2)): all four corner cells.
        let corner: &[(usize, usize)] = &[(1, 1), (2, 1), (1, 2), (2, 2)];
        assert!(block_step_has_cells(&map, 0, 5, &open(&[(1, 1), (2, 1), (1, 2), (2, 2)])));
        assert!(block_step_has_cells(&map, 5, 0, &move |c, r| corner.contains(&(c, r))));
        assert!(!block_step_has_cells(&map, 0, 5, &open(&[(1, 1), (2, 1), (2, 2)])));
        // Blocks 1 and 4 (anti-diagonal) share the same corner.
        assert!(block_step_has_cells(&map, 1, 4, &open(&[(1, 1), (2, 1), (1, 2), (2, 2)])));
        assert!(!block_step_has_cells(&map, 1, 4, &open(&[(2, 1), (1, 2)])));
    }

    fn random_world(posts: &[(f64, f64, f64)]) -> World {
        let obstacles = posts
            .iter()
            .enumerate()
            .map(|(k, &(x, y, size))| {
                let shape = if k % 2 == 0 {
                    Shape::Circle { center: [x, y], radius: size }
                } else {
                    Shape::aabb_rect(vec2(x - size, y - 2.0 * size), vec2(x + size, y + 2.0 * size))
                };
                Obstacle::new(k as u64, shape)
            })
            .collect();
        World::new(Bounds::new(0.0, 0.0, 40.0, 30.0), obstacles).unwrap()
    }

    proptest::proptest! {
        /// The corridor holds exactly the cells of the blocks within `k` rings of a
        /// listed block, however the blocks follow each other, search after search.
        #[test]
        fn the_corridor_is_every_block_within_its_rings(
            side in 2.0f64..30.0, block in 1usize..5, k in 0usize..4,
            lists in proptest::collection::vec(proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0), 1..30), 1..4),
        ) {
            let w = World::new(Bounds::new(0.0, 0.0, side, 0.7 * side), vec![]).unwrap();
            let map = ClearanceMap::with_block(&w, 1.0, 4.0, block).unwrap();
            let (bcols, brows) = (map.block_cols(), map.block_rows());
            let mut search = RouteSearch::default();
            for list in lists {
                // A walk of neighbouring blocks with jumps, as routes and their ends give.
                let blocks: Vec<usize> = list
                    .iter()
                    .map(|&(x, y)| ((y * brows as f64) as usize).min(brows - 1) * bcols + ((x * bcols as f64) as usize).min(bcols - 1))
                    .collect();
                let (path, extra) = blocks.split_at(blocks.len() / 2);
                let stamp = search.mark_corridor(&map, path, extra, k);
                for i in 0..map.values().len() {
                    let b = map.block_of(i);
                    let near = blocks.iter().any(|&p| (p % bcols).abs_diff(b % bcols) <= k && (p / bcols).abs_diff(b / bcols) <= k);
                    proptest::prop_assert_eq!(search.corridor_cells[i] == stamp, near, "cell {}", i);
                    proptest::prop_assert_eq!(search.corridor[b] == stamp, near);
                }
            }
        }
    }

    proptest::proptest! {
        /// The soundness note's lemma: a disc as wide as the least value of the cells a
        /// step needs (its two ends, and for a diagonal both side cells) is free along
        /// the whole step, on worlds of circles and boxes off the grid.
        #[test]
        fn a_disc_that_fits_the_cells_of_a_step_is_free_along_it(
            posts in proptest::collection::vec((0.0f64..40.0, 0.0f64..30.0, 0.3f64..3.0), 1..24),
            cell in 0.15f64..0.6,
            picks in proptest::collection::vec((0.0f64..1.0, 0.0f64..1.0, 0usize..8), 64),
        ) {
            let w = random_world(&posts);
            let map = ClearanceMap::new(&w, cell, 4.0).unwrap();
            let (cols, rows) = (map.cols() as isize, map.rows() as isize);
            let steps = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)];
            for (x, y, k) in picks {
                let (c, r) = ((x * cols as f64) as isize, (y * rows as f64) as isize);
                let (dc, dr) = steps[k];
                let mut need = vec![(c, r), (c + dc, r + dr)];
                if dc != 0 && dr != 0 {
                    need.extend([(c + dc, r), (c, r + dr)]);
                }
                if need.iter().any(|&(nc, nr)| nc < 0 || nr < 0 || nc >= cols || nr >= rows) {
                    continue;
                }
                let least = need.iter().map(|&(nc, nr)| map.value(nc as usize, nr as usize)).fold(f64::INFINITY, f64::min);
                if least <= 1e-6 || least >= 3.9 {
                    continue; // blocked, or at the cap (the true distance may be anything above)
                }
                let radius = least * (1.0 - 1e-9);
                let (a, b) = (map.cell_center(c as usize, r as usize), map.cell_center((c + dc) as usize, (r + dr) as usize));
                proptest::prop_assert!(!w.segment_collides(a, b, radius), "step {:?} -> {:?}, radius {}", a, b, radius);
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// The coarse-to-fine search finds a route exactly when the cell search over
        /// the whole map does.
        #[test]
        fn coarse_to_fine_finds_a_route_exactly_when_the_whole_map_has_one(
            posts in proptest::collection::vec((0.0f64..40.0, 0.0f64..30.0, 0.3f64..3.0), 1..24),
            radius in 0.4f64..1.6,
        ) {
            let w = random_world(&posts);
            let map = ClearanceMap::with_block(&w, 0.2, 6.0, 4).unwrap();
            let (a, b) = (vec2(1.5, 1.5), vec2(38.5, 28.5));
            let c = cost(radius, 0.0);
            let mut search = RouteSearch::default();
            let found = find_route(&map, &w, a, b, &c, &Penalty::default(), &mut search);
            if w.disc_collides(a, radius) || w.disc_collides(b, radius) {
                proptest::prop_assert!(found.is_none());
                return Ok(());
            }
            let reach = 2.0 * (radius + map.cell());
            let none = Penalty::default();
            let starts = anchors(&map, &w, &c, &none, a, reach, 32);
            let targets = anchors(&map, &w, &c, &none, b, reach, 32);
            let goal = map.cell_of(b).map(|(gc, gr)| gr * map.cols() + gc).unwrap();
            let values = map.values();
            let whole = CellSearch::default().run(
                map.cols(), map.rows(), map.cell(),
                |i| c.cell_weight(f64::from(values[i])),
                &starts, &targets, goal, reach / map.cell() + 2.0,
            );
            proptest::prop_assert_eq!(found.is_some(), whole.is_some());
        }
    }
}
