//! A* over the cells of a raster, 8-connected, with the octile heuristic.
//!
//! Each cell has a weight `>= 1` (infinite: impassable); a step between neighbours
//! costs its length times the mean of the two weights, so with every weight 1 the
//! cost is the path length and the octile distance is exact on an empty raster.
//! Several start cells (with initial costs) and several target cells (with final
//! costs) are allowed, so a route can begin and end at points off the cell centres.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

mod queue;
use queue::{BucketQueue, OpenList};

/// Neighbour offsets `(dc, dr)`: four sides, then four diagonals.
const STEPS: [(isize, isize); 8] = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)];

/// Buckets of the exact search's queue per cell side of `f`: the keys held at once
/// span at most one step's cost plus the heuristic's change over it (about
/// `sqrt(2) (w + 1)` cells), so the ring of the queue covers them unless the
/// weights are far above 1, and a bucket holds a few keys.
const BUCKETS_PER_CELL: f64 = 32.0;

/// Parent step of a cell with none (a start cell).
const NO_PARENT: u8 = 8;

/// What a search knows of one cell; valid only when `state` is current. Kept
/// together so a step touches one cache line per neighbour.
#[derive(Clone, Copy, Debug)]
struct Node {
    g: f64,
    /// The cell's weight: computed once per search, read by every neighbour (up to
    /// 16 reads a cell otherwise).
    w: f64,
    /// `generation`: touched by the current search; `generation + 1`: expanded (it
    /// is never expanded again: weighted A* without reopening keeps its bound and
    /// its linear work); anything else: stale.
    state: u32,
    /// Index into `STEPS` of the step that reached the cell, or `NO_PARENT`.
    parent: u8,
    /// A target cell (its final cost is in `exits`): spares the other cells the lookup.
    target: bool,
}

const STALE: Node = Node { g: 0.0, w: 0.0, state: 0, parent: NO_PARENT, target: false };

/// Reusable buffers of an A* search, so repeated searches on one raster do not
/// allocate or clear. 24 bytes a cell.
#[derive(Clone, Debug, Default)]
pub struct CellSearch {
    nodes: Vec<Node>,
    /// Even; advances by two per search.
    generation: u32,
    /// Target cells with their final costs, sorted by cell.
    exits: Vec<(usize, f64)>,
    /// Open cells keyed by `f` (its bits: `f >= 0`) above the cell index, so one
    /// integer comparison orders them as `(f, cell)`. The inflated search's keys are
    /// not monotone, so it keeps a binary heap.
    heap: BinaryHeap<Reverse<u128>>,
    /// The same keys for exact A*: with the consistent octile heuristic every key
    /// pushed is at least the last one popped (to rounding, which the queue
    /// absorbs), so a bucket queue gives the same pops at a fraction of the cost.
    buckets: BucketQueue,
    expanded: usize,
    /// Factor on the heuristic (1: exact A*; `w > 1`: weighted A*, whose path costs at
    /// most `w` times the cheapest and which expands far fewer cells when the cell
    /// weights make the octile distance a weak estimate).
    inflation: f64,
}

/// A shortest cell path.
#[derive(Clone, Debug, PartialEq)]
pub struct CellPath {
    /// Cell indices (row-major) from a start cell to a target cell.
    pub cells: Vec<usize>,
    /// Start cost + steps + target cost.
    pub cost: f64,
}

/// Heap key of cell `i` at `f`.
fn key(f: f64, i: usize) -> u128 {
    (u128::from(f.to_bits()) << 32) | i as u128
}

/// The final cost of cell `i` in `exits` (sorted by cell), infinite if it is not there.
fn exit_cost(exits: &[(usize, f64)], i: usize) -> f64 {
    exits.binary_search_by(|e| e.0.cmp(&i)).map_or(f64::INFINITY, |k| exits[k].1)
}

/// Octile distance in cells.
fn octile(dx: usize, dy: usize) -> f64 {
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    // Through `i64`: one instruction a conversion (a raster side is far below 2^63).
    (hi - lo) as i64 as f64 + std::f64::consts::SQRT_2 * lo as i64 as f64
}

impl CellSearch {
    fn begin(&mut self, cells: usize) {
        if self.nodes.len() != cells {
            *self = CellSearch { nodes: vec![STALE; cells], inflation: self.inflation, ..Default::default() };
        }
        self.generation = self.generation.wrapping_add(2);
        if self.generation == 0 {
            self.nodes.fill(STALE);
            self.generation = 2;
        }
        self.heap.clear();
        self.exits.clear();
        self.expanded = 0;
    }

    /// Makes cell `i` current (unreached, its weight computed); returns the weight.
    #[inline(always)]
    fn touch(&mut self, i: usize, weight: &impl Fn(usize) -> f64) -> f64 {
        let generation = self.generation;
        let node = &mut self.nodes[i];
        // Neither touched (`generation`) nor expanded (`generation + 1`) by this search.
        if node.state.wrapping_sub(generation) > 1 {
            *node = Node { g: f64::INFINITY, w: weight(i), state: generation, parent: NO_PARENT, target: false };
        }
        node.w
    }

    /// A search whose heuristic is multiplied by `inflation` (at least 1; see the field).
    pub fn inflated(inflation: f64) -> Self {
        CellSearch { inflation: inflation.max(1.0), ..Default::default() }
    }

    /// True if the last search found a finite cost to cell `i`.
    pub fn reached(&self, i: usize) -> bool {
        let node = &self.nodes[i];
        (node.state == self.generation || node.state == self.generation + 1) && node.g.is_finite()
    }

    /// Cells popped from the queue by the last search.
    pub fn expanded(&self) -> usize {
        self.expanded
    }

    /// The cheapest path on a `cols x rows` raster with cell side `cell` (the unit of
    /// costs) from any of `starts` `(cell, initial cost)` to any of `targets`
    /// `(cell, final cost)`, where `weight(i)` is cell `i`'s weight (`>= 1`, or
    /// infinite). `goal` is the cell the heuristic aims at; every target must lie
    /// within `target_reach` cells (octile) of it. `None` if no target is reachable.
    #[allow(clippy::too_many_arguments)]
    pub fn run(
        &mut self,
        cols: usize,
        rows: usize,
        cell: f64,
        weight: impl Fn(usize) -> f64,
        starts: &[(usize, f64)],
        targets: &[(usize, f64)],
        goal: usize,
        target_reach: f64,
    ) -> Option<CellPath> {
        self.run_with_steps(cols, rows, cell, weight, |_, _| true, starts, targets, goal, target_reach)
    }

    /// As [`Self::run`], taking a step from cell `i` to its neighbour `j` only where
    /// `step(i, j)` (besides both being passable and, for a diagonal, both side cells).
    #[allow(clippy::too_many_arguments)]
    pub fn run_with_steps(
        &mut self,
        cols: usize,
        rows: usize,
        cell: f64,
        weight: impl Fn(usize) -> f64,
        step: impl Fn(usize, usize) -> bool,
        starts: &[(usize, f64)],
        targets: &[(usize, f64)],
        goal: usize,
        target_reach: f64,
    ) -> Option<CellPath> {
        let heap = self.inflation > 1.0;
        self.run_on(heap, cols, rows, cell, weight, step, starts, targets, goal, target_reach)
    }

    /// As [`Self::run_with_steps`], on the binary heap if `heap`, else on the bucket
    /// queue (which needs the monotone keys of exact A*).
    #[allow(clippy::too_many_arguments)]
    fn run_on(
        &mut self,
        heap: bool,
        cols: usize,
        rows: usize,
        cell: f64,
        weight: impl Fn(usize) -> f64,
        step: impl Fn(usize, usize) -> bool,
        starts: &[(usize, f64)],
        targets: &[(usize, f64)],
        goal: usize,
        target_reach: f64,
    ) -> Option<CellPath> {
        self.begin(cols * rows);
        let (gc, gr) = (goal % cols, goal / cols);
        let scale = cell * self.inflation.max(1.0);
        let h_at = |c: usize, r: usize| (octile(c.abs_diff(gc), r.abs_diff(gr)) - target_reach).max(0.0) * scale;
        for &(t, cost) in targets {
            if self.touch(t, &weight).is_finite() {
                self.exits.push((t, cost));
                self.nodes[t].target = true;
            }
        }
        // The cheapest final cost of each target cell.
        self.exits.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        self.exits.dedup_by_key(|e| e.0);
        let raster = Raster { cols, rows, cell };
        let best = if heap {
            let mut heap = std::mem::take(&mut self.heap);
            let best = self.search(&mut heap, raster, &weight, &step, starts, &h_at);
            self.heap = heap;
            best
        } else {
            let mut buckets = std::mem::take(&mut self.buckets);
            buckets.clear(cell / BUCKETS_PER_CELL);
            let best = self.search(&mut buckets, raster, &weight, &step, starts, &h_at);
            self.buckets = buckets;
            best
        };
        let (cost, end) = best?;
        let mut cells = vec![end];
        let mut at = end;
        while self.nodes[at].parent != NO_PARENT {
            let (dc, dr) = STEPS[self.nodes[at].parent as usize];
            at = ((at / cols) as isize - dr) as usize * cols + ((at % cols) as isize - dc) as usize;
            cells.push(at);
        }
        cells.reverse();
        Some(CellPath { cells, cost })
    }

    /// The search proper, on `open` (empty): the cheapest `(cost, target cell)`.
    #[inline(always)]
    fn search<Q: OpenList>(
        &mut self,
        open: &mut Q,
        raster: Raster,
        weight: &impl Fn(usize) -> f64,
        step: &impl Fn(usize, usize) -> bool,
        starts: &[(usize, f64)],
        h_at: &impl Fn(usize, usize) -> f64,
    ) -> Option<(f64, usize)> {
        let Raster { cols, rows, cell } = raster;
        for &(s, cost) in starts {
            if !self.touch(s, weight).is_finite() {
                continue;
            }
            if cost < self.nodes[s].g {
                self.nodes[s].g = cost;
                open.push(key(cost + h_at(s % cols, s / cols), s));
            }
        }
        // Neighbour index offsets in `STEPS` order, for cells off the raster's rim.
        let offsets = STEPS.map(|(dc, dr)| dr * cols as isize + dc);
        let (side, diagonal) = (cell * 0.5, std::f64::consts::SQRT_2 * cell * 0.5);
        let generation = self.generation;
        let done_state = generation + 1;
        let mut best: Option<(f64, usize)> = None;
        // Plain slices and a local count, which stay in registers across the loop.
        let (nodes, exits) = (&mut self.nodes[..], &self.exits[..]);
        let mut expanded = 0;
        while let Some(entry) = open.pop() {
            let (f, i) = (f64::from_bits((entry >> 32) as u64), entry as u32);
            if best.is_some_and(|(b, _)| f >= b) {
                break;
            }
            let i = i as usize;
            // Every entry but the one of a cell's current cost has a higher key, so it
            // comes out after the cell was expanded.
            let here = &mut nodes[i];
            if here.state == done_state {
                continue; // a stale entry
            }
            here.state = done_state;
            let (gi, wi) = (here.g, here.w);
            expanded += 1;
            if here.target {
                let done = gi + exit_cost(exits, i);
                if done.is_finite() && best.is_none_or(|(b, _)| done < b) {
                    best = Some((done, i));
                }
            }
            let (c, r) = (i % cols, i / cols);
            let inner = c > 0 && r > 0 && c + 1 < cols && r + 1 < rows;
            // Weights of the neighbours seen so far (infinite off the raster), in `STEPS`
            // order: the four sides come first, so a diagonal finds both of its sides.
            let mut around = [f64::INFINITY; 8];
            // One step, `STEPS[k]` with `k` a literal: written out eight times, so the
            // offsets, the side cells of a diagonal and the step length are constants.
            macro_rules! relax {
                ($k:literal) => {
                    'step: {
                        let (dc, dr) = STEPS[$k];
                        let (nc, nr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
                        let j = if inner {
                            i.wrapping_add_signed(offsets[$k])
                        } else {
                            // Off the raster on either side, the wrapped index is past the end.
                            if nc >= cols || nr >= rows {
                                break 'step;
                            }
                            nr * cols + nc
                        };
                        let node = &mut nodes[j];
                        // Neither touched (`generation`) nor expanded (`generation + 1`) yet.
                        if node.state.wrapping_sub(generation) > 1 {
                            *node = Node {
                                g: f64::INFINITY,
                                w: weight(j),
                                state: generation,
                                parent: NO_PARENT,
                                target: false,
                            };
                        }
                        let wj = node.w;
                        around[$k] = wj;
                        if !wj.is_finite() || node.state == done_state {
                            break 'step;
                        }
                        // A diagonal step needs both side cells passable: it must not cut a
                        // corner. Side cells of diagonal k (4..8): the steps (dc, 0) and (0, dr).
                        if $k >= 4 {
                            let side_c = if dc < 0 { 0 } else { 1 };
                            let side_r = if dr < 0 { 2 } else { 3 };
                            if !around[side_c].is_finite() || !around[side_r].is_finite() {
                                break 'step;
                            }
                        }
                        if !step(i, j) {
                            break 'step;
                        }
                        let half = if $k >= 4 { diagonal } else { side };
                        let gj = gi + half * (wi + wj);
                        if gj < node.g {
                            node.g = gj;
                            node.parent = $k;
                            open.push(key(gj + h_at(nc, nr), j));
                        }
                    }
                };
            }
            relax!(0);
            relax!(1);
            relax!(2);
            relax!(3);
            relax!(4);
            relax!(5);
            relax!(6);
            relax!(7);
        }
        self.expanded += expanded;
        best
    }
}

/// A raster's shape and cell size.
#[derive(Clone, Copy)]
struct Raster {
    cols: usize,
    rows: usize,
    cell: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Cheapest cost by Bellman-Ford relaxation over the same step costs.
    fn brute_force(
        cols: usize,
        rows: usize,
        w: &[f64],
        starts: &[(usize, f64)],
        targets: &[(usize, f64)],
    ) -> Option<f64> {
        let n = cols * rows;
        let mut d = vec![f64::INFINITY; n];
        for &(s, c) in starts {
            if w[s].is_finite() {
                d[s] = d[s].min(c);
            }
        }
        for _ in 0..n {
            let mut changed = false;
            for i in 0..n {
                if !d[i].is_finite() {
                    continue;
                }
                let (c, r) = (i % cols, i / cols);
                for j in 0..n {
                    let (jc, jr) = (j % cols, j / cols);
                    let (dc, dr) = (jc.abs_diff(c), jr.abs_diff(r));
                    if dc > 1 || dr > 1 || i == j || !w[j].is_finite() {
                        continue;
                    }
                    if dc == 1 && dr == 1 && (!w[r * cols + jc].is_finite() || !w[jr * cols + c].is_finite()) {
                        continue;
                    }
                    let len = if dc == 1 && dr == 1 { std::f64::consts::SQRT_2 } else { 1.0 };
                    let v = d[i] + len * 0.5 * (w[i] + w[j]);
                    if v < d[j] - 1e-12 {
                        d[j] = v;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        targets
            .iter()
            .filter(|(t, _)| w[*t].is_finite())
            .map(|&(t, c)| d[t] + c)
            .filter(|v| v.is_finite())
            .reduce(f64::min)
    }

    proptest! {
        #[test]
        fn finds_the_cheapest_path_of_a_brute_force_search(
            cols in 2usize..9, rows in 2usize..9, seed in any::<u64>(), density in 0.0f64..0.4
        ) {
            use rand::{RngExt, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let n = cols * rows;
            let w: Vec<f64> = (0..n).map(|_| if rng.random::<f64>() < density { f64::INFINITY } else { 1.0 + 3.0 * rng.random::<f64>() }).collect();
            let starts = vec![(rng.random_range(0..n), 0.0), (rng.random_range(0..n), rng.random::<f64>())];
            let goal = rng.random_range(0..n);
            let targets = vec![(goal, 0.0), (rng.random_range(0..n), 0.5 * rng.random::<f64>())];
            let reach = targets.iter().map(|&(t, _)| octile((t % cols).abs_diff(goal % cols), (t / cols).abs_diff(goal / cols))).fold(0.0, f64::max);
            let mut search = CellSearch::default();
            let got = search.run(cols, rows, 1.0, |i| w[i], &starts, &targets, goal, reach);
            let want = brute_force(cols, rows, &w, &starts, &targets);
            match (got, want) {
                (None, None) => {}
                (Some(p), Some(v)) => {
                    prop_assert!((p.cost - v).abs() < 1e-9, "A* {} vs brute force {v}", p.cost);
                    // The path is connected, passable and costs what it says.
                    let mut cost = starts.iter().filter(|s| s.0 == p.cells[0]).map(|s| s.1).fold(f64::INFINITY, f64::min);
                    for s in p.cells.windows(2) {
                        let (dc, dr) = ((s[0] % cols).abs_diff(s[1] % cols), (s[0] / cols).abs_diff(s[1] / cols));
                        prop_assert!(dc <= 1 && dr <= 1 && s[0] != s[1]);
                        let len = if dc == 1 && dr == 1 { std::f64::consts::SQRT_2 } else { 1.0 };
                        cost += len * 0.5 * (w[s[0]] + w[s[1]]);
                    }
                    cost += targets.iter().filter(|t| t.0 == *p.cells.last().unwrap()).map(|t| t.1).fold(f64::INFINITY, f64::min);
                    prop_assert!((cost - p.cost).abs() < 1e-9);
                }
                (got, want) => prop_assert!(false, "A* {got:?} vs brute force {want:?}"),
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        /// On larger rasters with walls, ties and several ends, the bucket queue pops as
        /// the binary heap does: the same path, cost (to the bit) and expanded count.
        #[test]
        fn the_bucket_queue_searches_as_the_binary_heap_does(
            cols in 8usize..80, rows in 8usize..80, seed in any::<u64>(), density in 0.0f64..0.35, ties in any::<bool>()
        ) {
            use rand::{RngExt, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let n = cols * rows;
            // With `ties`, weights 1 and 2 only: many equal keys, broken by cell index.
            let w: Vec<f64> = (0..n)
                .map(|_| {
                    if rng.random::<f64>() < density {
                        f64::INFINITY
                    } else if ties {
                        1.0 + f64::from(rng.random::<bool>())
                    } else {
                        1.0 + 3.0 * rng.random::<f64>()
                    }
                })
                .collect();
            let starts: Vec<(usize, f64)> = (0..3).map(|_| (rng.random_range(0..n), rng.random::<f64>())).collect();
            let goal = rng.random_range(0..n);
            let targets = vec![(goal, 0.0), (rng.random_range(0..n), rng.random::<f64>())];
            let reach = targets.iter().map(|&(t, _)| octile((t % cols).abs_diff(goal % cols), (t / cols).abs_diff(goal / cols))).fold(0.0, f64::max);
            let cell = 0.5;
            let (mut buckets, mut heap) = (CellSearch::default(), CellSearch::default());
            let a = buckets.run_on(false, cols, rows, cell, |i| w[i], |_, _| true, &starts, &targets, goal, reach);
            let b = heap.run_on(true, cols, rows, cell, |i| w[i], |_, _| true, &starts, &targets, goal, reach);
            prop_assert_eq!(buckets.expanded(), heap.expanded());
            match (a, b) {
                (Some(a), Some(b)) => {
                    prop_assert_eq!(a.cost.to_bits(), b.cost.to_bits());
                    prop_assert_eq!(a.cells, b.cells);
                }
                (a, b) => prop_assert!(a.is_none() && b.is_none(), "{a:?} vs {b:?}"),
            }
        }
    }

    #[test]
    fn an_open_raster_costs_the_octile_distance() {
        let mut s = CellSearch::default();
        let p = s.run(10, 10, 2.0, |_| 1.0, &[(0, 0.0)], &[(99, 0.0)], 99, 0.0).unwrap();
        assert!((p.cost - 2.0 * 9.0 * std::f64::consts::SQRT_2).abs() < 1e-9);
        assert_eq!(p.cells.len(), 10);
        // Reused buffers give the same answer.
        assert_eq!(s.run(10, 10, 2.0, |_| 1.0, &[(0, 0.0)], &[(99, 0.0)], 99, 0.0).unwrap(), p);
        let wall = |i: usize| if i % 10 == 5 { f64::INFINITY } else { 1.0 };
        assert!(s.run(10, 10, 1.0, wall, &[(0, 0.0)], &[(99, 0.0)], 99, 0.0).is_none());
    }
}
