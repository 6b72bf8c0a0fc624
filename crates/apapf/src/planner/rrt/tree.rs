//! Search tree (points, parent links, path costs) and the uniform grid used for
//! nearest-neighbour and radius queries, so 5k-node trees stay fast.

use crate::geometry::Vec2;
use crate::world::Bounds;

/// A search tree rooted at node 0. Kept as flat arrays so it can be drawn or handed
/// to Python as numpy arrays without conversion.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tree {
    points: Vec<Vec2>,
    parents: Vec<Option<usize>>,
    costs: Vec<f64>,
}

impl Tree {
    /// A tree holding only `root`.
    pub fn new(root: Vec2) -> Self {
        Tree { points: vec![root], parents: vec![None], costs: vec![0.0] }
    }

    /// Adds `point` as a child of `parent` at path cost `cost`; returns its index.
    pub(crate) fn push(&mut self, point: Vec2, parent: usize, cost: f64) -> usize {
        self.points.push(point);
        self.parents.push(Some(parent));
        self.costs.push(cost);
        self.points.len() - 1
    }

    pub(crate) fn set_parent(&mut self, node: usize, parent: usize, cost: f64) {
        self.parents[node] = Some(parent);
        self.costs[node] = cost;
    }

    pub(crate) fn set_cost(&mut self, node: usize, cost: f64) {
        self.costs[node] = cost;
    }

    /// Number of nodes, root included.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Node positions.
    pub fn points(&self) -> &[Vec2] {
        &self.points
    }

    /// Parent of each node (`None` for the root).
    pub fn parents(&self) -> &[Option<usize>] {
        &self.parents
    }

    /// Path length from the root to each node along the tree.
    pub fn costs(&self) -> &[f64] {
        &self.costs
    }

    /// Edges as `(parent, child)` point pairs, for drawing.
    pub fn edges(&self) -> impl Iterator<Item = (Vec2, Vec2)> + '_ {
        self.parents.iter().enumerate().filter_map(|(i, p)| p.map(|p| (self.points[p], self.points[i])))
    }

    /// Polyline from the root to `node`.
    pub fn path_to(&self, node: usize) -> Vec<Vec2> {
        let mut path = Vec::new();
        let mut cur = Some(node);
        while let Some(i) = cur {
            path.push(self.points[i]);
            cur = self.parents[i];
        }
        path.reverse();
        path
    }
}

/// Uniform grid of node indices over the world bounds. The cell size halves (and the
/// grid is rebuilt) whenever the tree holds more than two nodes per cell, down to
/// `min_cell`, so the cost of a query stays roughly constant as the tree grows.
#[derive(Clone, Debug)]
pub(crate) struct NodeGrid {
    origin: Vec2,
    extent: Vec2,
    cell: f64,
    min_cell: f64,
    nx: usize,
    ny: usize,
    /// Each cell's nodes with their positions, so a query reads one contiguous run
    /// per cell instead of gathering from the tree's arrays.
    cells: Vec<Vec<(Vec2, u32)>>,
    count: usize,
    /// Occupied cell range `[min_x, min_y, max_x, max_y]` (empty when min > max).
    occupied: [usize; 4],
}

impl NodeGrid {
    /// Grid over `bounds`; cells never get smaller than `min_cell` (metres).
    pub(crate) fn new(bounds: &Bounds, min_cell: f64) -> Self {
        let origin = Vec2::new(bounds.min[0], bounds.min[1]);
        let extent = Vec2::new(bounds.width(), bounds.height());
        let min_cell = min_cell.max(1e-6 * extent.max_element());
        let cell = (extent.max_element() / 8.0).max(min_cell);
        let mut g =
            NodeGrid { origin, extent, cell, min_cell, nx: 0, ny: 0, cells: Vec::new(), count: 0, occupied: [0; 4] };
        g.reset_cells(cell);
        g
    }

    fn reset_cells(&mut self, cell: f64) {
        self.cell = cell;
        self.nx = ((self.extent.x / cell).ceil() as usize).max(1);
        self.ny = ((self.extent.y / cell).ceil() as usize).max(1);
        self.cells = vec![Vec::new(); self.nx * self.ny];
        self.count = 0;
        self.occupied = [usize::MAX, usize::MAX, 0, 0];
    }

    fn cell_of(&self, p: Vec2) -> (usize, usize) {
        let fx = ((p.x - self.origin.x) / self.cell).floor();
        let fy = ((p.y - self.origin.y) / self.cell).floor();
        let cx = if fx.is_finite() { fx.clamp(0.0, (self.nx - 1) as f64) as usize } else { 0 };
        let cy = if fy.is_finite() { fy.clamp(0.0, (self.ny - 1) as f64) as usize } else { 0 };
        (cx, cy)
    }

    fn place(&mut self, index: usize, p: Vec2) {
        let (cx, cy) = self.cell_of(p);
        self.cells[cy * self.nx + cx].push((p, index as u32));
        self.count += 1;
        let o = &mut self.occupied;
        if o[0] == usize::MAX {
            *o = [cx, cy, cx, cy];
        } else {
            *o = [o[0].min(cx), o[1].min(cy), o[2].max(cx), o[3].max(cy)];
        }
    }

    /// Adds node `index` at `points[index]`; `points` are all nodes so far (used when the grid is refined).
    pub(crate) fn insert(&mut self, index: usize, points: &[Vec2]) {
        if self.count + 1 > 2 * self.nx * self.ny && self.cell * 0.5 >= self.min_cell {
            self.reset_cells(self.cell * 0.5);
            for (i, p) in points.iter().enumerate() {
                if i != index {
                    self.place(i, *p);
                }
            }
        }
        self.place(index, points[index]);
    }

    /// Index of the node nearest to `p` (None for an empty grid).
    ///
    /// Searches square rings of cells outward from `p`'s cell, from the first ring
    /// that reaches an occupied cell, and stops when every occupied cell not yet
    /// searched is farther than the best node found: such a cell lies beyond a side
    /// of the searched square past which the occupied range extends, so the nearest
    /// of those sides bounds its distance.
    pub(crate) fn nearest(&self, p: Vec2) -> Option<usize> {
        if self.count == 0 {
            return None;
        }
        let (qx, qy) = self.cell_of(p);
        let (qx, qy) = (qx as isize, qy as isize);
        let [ox0, oy0, ox1, oy1] = self.occupied.map(|v| v as isize);
        let mut best = f64::INFINITY;
        let mut best_i = None;
        // Rings nearer than this hold no occupied cell.
        let mut r: isize = (ox0 - qx).max(qx - ox1).max(oy0 - qy).max(qy - oy1).max(0);
        loop {
            if best_i.is_some() {
                let c = self.cell;
                let mut lower_bound = f64::INFINITY;
                if ox0 <= qx - r {
                    lower_bound = lower_bound.min(p.x - (self.origin.x + (qx - r + 1) as f64 * c));
                }
                if ox1 >= qx + r {
                    lower_bound = lower_bound.min(self.origin.x + (qx + r) as f64 * c - p.x);
                }
                if oy0 <= qy - r {
                    lower_bound = lower_bound.min(p.y - (self.origin.y + (qy - r + 1) as f64 * c));
                }
                if oy1 >= qy + r {
                    lower_bound = lower_bound.min(self.origin.y + (qy + r) as f64 * c - p.y);
                }
                if lower_bound == f64::INFINITY || (lower_bound > 0.0 && lower_bound * lower_bound >= best) {
                    break;
                }
            }
            let y0 = (qy - r).max(oy0);
            let y1 = (qy + r).min(oy1);
            let (x0, x1) = ((qx - r).max(ox0), (qx + r).min(ox1));
            let mut visit = |cx: isize, cy: isize| {
                for &(q, i) in &self.cells[cy as usize * self.nx + cx as usize] {
                    let d = (q - p).length_squared();
                    if d < best {
                        best = d;
                        best_i = Some(i as usize);
                    }
                }
            };
            for cy in y0..=y1 {
                if cy == qy - r || cy == qy + r {
                    for cx in x0..=x1 {
                        visit(cx, cy);
                    }
                } else {
                    if qx - r >= ox0 {
                        visit(qx - r, cy);
                    }
                    if r > 0 && qx + r <= ox1 {
                        visit(qx + r, cy);
                    }
                }
            }
            r += 1;
        }
        best_i
    }

    /// Appends to `out` every node within `radius` of `p`.
    pub(crate) fn within(&self, p: Vec2, radius: f64, out: &mut Vec<usize>) {
        if self.count == 0 {
            return;
        }
        let (x0, y0) = self.cell_of(p - Vec2::splat(radius));
        let (x1, y1) = self.cell_of(p + Vec2::splat(radius));
        let [ox0, oy0, ox1, oy1] = self.occupied;
        let r2 = radius * radius;
        for cy in y0.max(oy0)..=y1.min(oy1) {
            for cx in x0.max(ox0)..=x1.min(ox1) {
                for &(q, i) in &self.cells[cy * self.nx + cx] {
                    if (q - p).length_squared() <= r2 {
                        out.push(i as usize);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn grid_nearest_and_within_match_brute_force() {
        let bounds = Bounds::new(-50.0, 0.0, 250.0, 100.0);
        let mut grid = NodeGrid::new(&bounds, 0.5);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let mut points = Vec::new();
        for i in 0..3000 {
            // clustered points, some outside the bounds (the grid clamps them)
            let p = vec2(rng.random_range(-60.0..120.0), rng.random_range(-5.0..60.0));
            points.push(p);
            grid.insert(i, &points);
            if i % 97 == 0 || i > 2900 {
                let q = vec2(rng.random_range(-80.0..300.0), rng.random_range(-20.0..120.0));
                let brute = (0..points.len())
                    .min_by(|&a, &b| (points[a] - q).length_squared().total_cmp(&(points[b] - q).length_squared()))
                    .unwrap();
                let got = grid.nearest(q).unwrap();
                assert_eq!((points[got] - q).length_squared(), (points[brute] - q).length_squared(), "query {q:?}");
                let mut near = Vec::new();
                grid.within(q, 7.5, &mut near);
                near.sort();
                let brute_near: Vec<usize> = (0..points.len()).filter(|&k| (points[k] - q).length() <= 7.5).collect();
                assert_eq!(near, brute_near);
            }
        }
        assert!(grid.cell < 300.0 / 8.0, "grid refined as it filled");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 300, ..Default::default() })]

        /// A tree grown in one corner of the world and asked from anywhere (the first
        /// rings of a far query hold nothing; the search starts where they reach it).
        #[test]
        fn nearest_is_the_brute_force_nearest_for_a_clustered_tree(
            seed in 0u64..1000, n in 1usize..400, cx in 0.0f64..200.0, cy in 0.0f64..100.0, spread in 0.5f64..40.0,
        ) {
            let bounds = Bounds::new(0.0, 0.0, 200.0, 100.0);
            let mut grid = NodeGrid::new(&bounds, 0.5);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut points = Vec::new();
            for i in 0..n {
                points.push(vec2(cx + spread * rng.random_range(-1.0..1.0), cy + spread * rng.random_range(-1.0..1.0)));
                grid.insert(i, &points);
            }
            for _ in 0..20 {
                let q = vec2(rng.random_range(-50.0..250.0), rng.random_range(-50.0..150.0));
                let brute = points.iter().map(|p| (*p - q).length_squared()).fold(f64::INFINITY, f64::min);
                let got = grid.nearest(q).expect("a node");
                proptest::prop_assert_eq!((points[got] - q).length_squared(), brute);
            }
        }
    }

    #[test]
    fn path_to_follows_parents() {
        let mut t = Tree::new(vec2(0.0, 0.0));
        let a = t.push(vec2(1.0, 0.0), 0, 1.0);
        let b = t.push(vec2(1.0, 1.0), a, 2.0);
        t.push(vec2(5.0, 5.0), 0, 7.0);
        assert_eq!(t.path_to(b), vec![vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(1.0, 1.0)]);
        assert_eq!(t.edges().count(), 3);
    }
}
