//! A* over the cells of a raster, 8-connected, with the octile heuristic.
//!
//! Each cell has a weight `>= 1` (infinite: impassable); a step between neighbours
//! costs its length times the mean of the two weights, so with every weight 1 the
//! cost is the path length and the octile distance is exact on an empty raster.
//! Several start cells (with initial costs) and several target cells (with final
//! costs) are allowed, so a route can begin and end at points off the cell centres.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

const NONE: u32 = u32::MAX;

/// Reusable buffers of an A* search, so repeated searches on one raster do not
/// allocate or clear: a cell's entries are valid only when its stamp is current.
#[derive(Clone, Debug, Default)]
pub struct CellSearch {
    g: Vec<f64>,
    parent: Vec<u32>,
    stamp: Vec<u32>,
    /// Equal to the generation once a cell was expanded: it is never expanded again
    /// (weighted A* without reopening keeps its bound and its linear work).
    done: Vec<u32>,
    /// Target cost of each cell (valid with the stamp), infinite for non-targets.
    exit: Vec<f64>,
    generation: u32,
    heap: BinaryHeap<Reverse<(u64, u32)>>,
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

/// Octile distance in cells.
fn octile(dx: usize, dy: usize) -> f64 {
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    (hi - lo) as f64 + std::f64::consts::SQRT_2 * lo as f64
}

impl CellSearch {
    fn begin(&mut self, cells: usize) {
        if self.g.len() != cells {
            *self = CellSearch {
                g: vec![0.0; cells],
                parent: vec![NONE; cells],
                stamp: vec![0; cells],
                done: vec![0; cells],
                exit: vec![0.0; cells],
                inflation: self.inflation,
                ..Default::default()
            };
        }
        self.generation = self.generation.wrapping_add(1);
        if self.generation == 0 {
            self.stamp.fill(0);
            self.done.fill(0);
            self.generation = 1;
        }
        self.heap.clear();
        self.expanded = 0;
    }

    fn touch(&mut self, i: usize) {
        if self.stamp[i] != self.generation {
            self.stamp[i] = self.generation;
            self.g[i] = f64::INFINITY;
            self.parent[i] = NONE;
            self.exit[i] = f64::INFINITY;
        }
    }

    /// A search whose heuristic is multiplied by `inflation` (at least 1; see the field).
    pub fn inflated(inflation: f64) -> Self {
        CellSearch { inflation: inflation.max(1.0), ..Default::default() }
    }

    /// True if the last search found a finite cost to cell `i`.
    pub fn reached(&self, i: usize) -> bool {
        self.stamp[i] == self.generation && self.g[i].is_finite()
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
        self.begin(cols * rows);
        let (gc, gr) = (goal % cols, goal / cols);
        let scale = cell * self.inflation.max(1.0);
        let h = |i: usize| {
            let (c, r) = (i % cols, i / cols);
            (octile(c.abs_diff(gc), r.abs_diff(gr)) - target_reach).max(0.0) * scale
        };
        for &(t, cost) in targets {
            if weight(t).is_finite() {
                self.touch(t);
                self.exit[t] = self.exit[t].min(cost);
            }
        }
        for &(s, cost) in starts {
            if !weight(s).is_finite() {
                continue;
            }
            self.touch(s);
            if cost < self.g[s] {
                self.g[s] = cost;
                self.heap.push(Reverse(((cost + h(s)).to_bits(), s as u32)));
            }
        }
        let mut best: Option<(f64, usize)> = None;
        while let Some(Reverse((f, i))) = self.heap.pop() {
            let f = f64::from_bits(f);
            if best.is_some_and(|(b, _)| f >= b) {
                break;
            }
            let i = i as usize;
            let gi = self.g[i];
            if f > gi + h(i) || self.done[i] == self.generation {
                continue; // a stale entry
            }
            self.done[i] = self.generation;
            self.expanded += 1;
            let done = gi + self.exit[i];
            if done.is_finite() && best.is_none_or(|(b, _)| done < b) {
                best = Some((done, i));
            }
            let wi = weight(i);
            let (c, r) = (i % cols, i / cols);
            for (dc, dr) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
                let (nc, nr) = (c as isize + dc, r as isize + dr);
                if nc < 0 || nr < 0 || nc >= cols as isize || nr >= rows as isize {
                    continue;
                }
                let j = nr as usize * cols + nc as usize;
                if self.done[j] == self.generation {
                    continue;
                }
                let wj = weight(j);
                if !wj.is_finite() {
                    continue;
                }
                // A diagonal step needs both side cells passable: it must not cut a corner.
                if dc != 0 && dr != 0 {
                    let side_a = r * cols + nc as usize;
                    let side_b = nr as usize * cols + c;
                    if !weight(side_a).is_finite() || !weight(side_b).is_finite() {
                        continue;
                    }
                }
                let len = if dc != 0 && dr != 0 { std::f64::consts::SQRT_2 } else { 1.0 };
                let gj = gi + len * cell * 0.5 * (wi + wj);
                self.touch(j);
                if gj < self.g[j] {
                    self.g[j] = gj;
                    self.parent[j] = i as u32;
                    self.heap.push(Reverse(((gj + h(j)).to_bits(), j as u32)));
                }
            }
        }
        let (cost, end) = best?;
        let mut cells = vec![end];
        let mut at = end;
        while self.parent[at] != NONE {
            at = self.parent[at] as usize;
            cells.push(at);
        }
        cells.reverse();
        Some(CellPath { cells, cost })
    }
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
