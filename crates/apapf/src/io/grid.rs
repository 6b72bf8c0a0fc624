//! Occupancy grids (from MovingAI or ROS maps) and their conversion into obstacles.
//!
//! Frame: cell `(col, row)` with row 0 at the *bottom* covers the grid-local square
//! `[col*res, (col+1)*res) x [row*res, (row+1)*res)`; the grid-local frame is placed in
//! the world by `origin` (x, y, yaw), the pose of the outer corner of cell (0, 0), as
//! in ROS map_server.
//!
//! Conversion: each 8-connected component of blocked cells becomes ONE obstacle with
//! its own id (so each building keeps its own repulsive weight in the genetic
//! algorithm), represented exactly at cell resolution as a compound of axis-aligned
//! (in the grid frame) rectangles: runs of blocked cells in a row, merged with the
//! identical run of the row below. 8-connectivity is chosen so a diagonal wall
//! (a staircase of cells touching at corners, common in MovingAI maps) stays one
//! obstacle instead of dozens; the car cannot pass between corner-touching cells
//! anyway.

use crate::error::{require_finite, require_positive, Error, Result};
use crate::geometry::{polygon_area, vec2, Pose, Shape, Vec2};
use crate::world::{Bounds, Obstacle, ObstacleId, World};

/// State of one grid cell.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Cell {
    Free = 0,
    Occupied = 1,
    /// Not observed (ROS maps); blocked unless [`UnknownCells::Free`] is chosen.
    Unknown = 2,
}

/// How unknown cells are treated when a grid becomes obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum UnknownCells {
    /// Unknown space is an obstacle (safe default: never plan through unseen space).
    #[default]
    Blocked,
    /// Unknown space is free.
    Free,
}

/// Which neighbours join blocked cells into one component.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Connectivity {
    /// Edge neighbours only.
    Four,
    /// Edge and corner neighbours (default, see the module docs).
    #[default]
    Eight,
}

/// Default largest grid accepted: 50 million cells (e.g. 7000 x 7000). A header
/// asking for more is rejected before anything is allocated.
pub const DEFAULT_MAX_GRID_CELLS: u64 = 50_000_000;

/// Size limits checked against a map header before allocating its cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridLimits {
    pub max_cells: u64,
}

impl Default for GridLimits {
    fn default() -> Self {
        GridLimits { max_cells: DEFAULT_MAX_GRID_CELLS }
    }
}

impl GridLimits {
    /// Checks a `width x height` header; returns the cell count.
    ///
    /// # Errors
    /// [`Error::Invalid`] (field `width`/`height`, no origin) when either is zero or the
    /// product exceeds [`GridLimits::max_cells`].
    pub fn check(&self, width: u64, height: u64) -> Result<usize> {
        if width == 0 {
            return Err(Error::argument("width", "must be at least 1 cell"));
        }
        if height == 0 {
            return Err(Error::argument("height", "must be at least 1 cell"));
        }
        let cells = width.saturating_mul(height);
        if cells > self.max_cells {
            return Err(Error::argument(
                "width x height",
                format!(
                    "a {width} x {height} map has {cells} cells, more than the limit of {} (raise GridLimits::max_cells to load it)",
                    self.max_cells
                ),
            ));
        }
        usize::try_from(cells).map_err(|_| Error::argument("width x height", "map too large for this platform"))
    }
}

/// A rectangle of cells, half-open: columns `col0..col1`, rows `row0..row1`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CellRect {
    pub col0: usize,
    pub row0: usize,
    pub col1: usize,
    pub row1: usize,
}

impl CellRect {
    pub fn cells(&self) -> usize {
        (self.col1 - self.col0) * (self.row1 - self.row0)
    }
}

/// A 2-D occupancy grid with its metric placement.
#[derive(Clone, Debug, PartialEq)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    resolution: f64,
    origin: Pose,
    cells: Vec<Cell>,
}

impl OccupancyGrid {
    /// Builds a grid from row-major cells, row 0 at the bottom.
    ///
    /// # Arguments
    /// * `resolution` - metres per cell side.
    /// * `origin` - world pose of the grid's bottom-left corner (yaw rotates the grid about it).
    ///
    /// # Errors
    /// When `cells.len() != width * height`, a size is zero, the resolution is not a
    /// positive finite number or the origin is not finite.
    pub fn new(width: usize, height: usize, resolution: f64, origin: Pose, cells: Vec<Cell>) -> Result<Self> {
        if width == 0 || height == 0 {
            return Err(Error::argument(
                "width x height",
                format!("grid must be at least 1 x 1, got {width} x {height}"),
            ));
        }
        if width.checked_mul(height) != Some(cells.len()) {
            return Err(Error::argument(
                "cells",
                format!("a {width} x {height} grid needs {} cells, got {}", width * height, cells.len()),
            ));
        }
        require_positive("resolution", resolution)?;
        require_finite("origin.x", origin.x)?;
        require_finite("origin.y", origin.y)?;
        require_finite("origin.yaw", origin.theta)?;
        Ok(OccupancyGrid { width, height, resolution, origin, cells })
    }

    /// A grid from text rows as map files draw them (first line = top row): `#`
    /// occupied, `?` unknown, anything else free. For tests, examples and small
    /// hand-made maps.
    ///
    /// # Errors
    /// When the rows are empty or of different lengths, or as [`Self::new`].
    pub fn from_text(rows: &[&str], resolution: f64, origin: Pose) -> Result<Self> {
        let (h, w) = (rows.len(), rows.first().map_or(0, |r| r.chars().count()));
        let mut cells = vec![Cell::Free; w * h];
        for (i, line) in rows.iter().enumerate() {
            if line.chars().count() != w {
                return Err(Error::argument(
                    format!("rows[{i}]"),
                    format!("has {} cells, row 0 has {w}", line.chars().count()),
                ));
            }
            for (c, ch) in line.chars().enumerate() {
                cells[(h - 1 - i) * w + c] = match ch {
                    '#' => Cell::Occupied,
                    '?' => Cell::Unknown,
                    _ => Cell::Free,
                };
            }
        }
        Self::new(w, h, resolution, origin, cells)
    }

    pub fn width(&self) -> usize {
        self.width
    }

    pub fn height(&self) -> usize {
        self.height
    }

    /// Metres per cell side.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// World pose of the outer corner of cell (0, 0).
    pub fn origin(&self) -> Pose {
        self.origin
    }

    /// Row-major cells, row 0 at the bottom.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// The cell at column `col`, row `row` (row 0 at the bottom). Panics out of range.
    pub fn get(&self, col: usize, row: usize) -> Cell {
        self.cells[row * self.width + col]
    }

    /// True if the cell counts as an obstacle under `unknown`.
    pub fn is_blocked(&self, col: usize, row: usize, unknown: UnknownCells) -> bool {
        blocked(self.get(col, row), unknown)
    }

    /// Number of cells in state `state`.
    pub fn count(&self, state: Cell) -> usize {
        self.cells.iter().filter(|&&c| c == state).count()
    }

    /// Grid-local point (metres, along the grid axes) in world coordinates.
    pub fn to_world(&self, local: Vec2) -> Vec2 {
        let (s, c) = self.origin.theta.sin_cos();
        vec2(self.origin.x + c * local.x - s * local.y, self.origin.y + s * local.x + c * local.y)
    }

    /// World point in grid-local coordinates.
    pub fn to_local(&self, p: Vec2) -> Vec2 {
        let (s, c) = self.origin.theta.sin_cos();
        let d = vec2(p.x - self.origin.x, p.y - self.origin.y);
        vec2(c * d.x + s * d.y, -s * d.x + c * d.y)
    }

    /// World coordinates of the centre of cell `(col, row)`.
    pub fn cell_center(&self, col: usize, row: usize) -> Vec2 {
        self.to_world(vec2((col as f64 + 0.5) * self.resolution, (row as f64 + 0.5) * self.resolution))
    }

    /// The cell containing world point `p`, if inside the grid.
    pub fn cell_at(&self, p: Vec2) -> Option<(usize, usize)> {
        let l = self.to_local(p) / self.resolution;
        if !(l.x >= 0.0 && l.y >= 0.0) {
            return None;
        }
        let (c, r) = (l.x.floor() as usize, l.y.floor() as usize);
        (c < self.width && r < self.height).then_some((c, r))
    }

    /// The grid's four corners in the world, counter-clockwise from the origin.
    pub fn corners(&self) -> [Vec2; 4] {
        let w = self.width as f64 * self.resolution;
        let h = self.height as f64 * self.resolution;
        [
            self.to_world(vec2(0.0, 0.0)),
            self.to_world(vec2(w, 0.0)),
            self.to_world(vec2(w, h)),
            self.to_world(vec2(0.0, h)),
        ]
    }

    /// World bounds: the axis-aligned box around the grid (equal to it when yaw is a
    /// multiple of 90 degrees).
    pub fn bounds(&self) -> Bounds {
        let c = self.corners();
        let (mut lo, mut hi) = (c[0], c[0]);
        for p in &c[1..] {
            lo = lo.min(*p);
            hi = hi.max(*p);
        }
        Bounds::new(lo.x, lo.y, hi.x, hi.y)
    }

    /// World shape of a rectangle of cells.
    pub fn rect_shape(&self, r: &CellRect) -> Shape {
        let res = self.resolution;
        let centre = self.to_world(vec2((r.col0 + r.col1) as f64 * 0.5 * res, (r.row0 + r.row1) as f64 * 0.5 * res));
        Shape::Rectangle {
            center: [centre.x, centre.y],
            size: [(r.col1 - r.col0) as f64 * res, (r.row1 - r.row0) as f64 * res],
            angle: self.origin.theta,
        }
    }
}

fn blocked(c: Cell, unknown: UnknownCells) -> bool {
    match c {
        Cell::Free => false,
        Cell::Occupied => true,
        Cell::Unknown => unknown == UnknownCells::Blocked,
    }
}

/// How a grid becomes obstacles.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GridConversion {
    pub unknown: UnknownCells,
    pub connectivity: Connectivity,
    /// Id of the first component; the others follow sequentially.
    pub first_id: u64,
}

impl Default for GridConversion {
    fn default() -> Self {
        GridConversion { unknown: UnknownCells::Blocked, connectivity: Connectivity::Eight, first_id: 1 }
    }
}

/// One connected component of blocked cells: one future obstacle.
#[derive(Clone, Debug, PartialEq)]
pub struct GridComponent {
    pub id: ObstacleId,
    /// Disjoint cell rectangles that exactly cover the component.
    pub rects: Vec<CellRect>,
    /// Number of blocked cells.
    pub cells: usize,
}

impl GridComponent {
    /// Area in square metres.
    pub fn area(&self, grid: &OccupancyGrid) -> f64 {
        self.cells as f64 * grid.resolution * grid.resolution
    }

    /// The obstacle's shape: one rectangle, or a compound of rectangles.
    pub fn to_shape(&self, grid: &OccupancyGrid) -> Shape {
        if self.rects.len() == 1 {
            grid.rect_shape(&self.rects[0])
        } else {
            Shape::Compound { parts: self.rects.iter().map(|r| grid.rect_shape(r)).collect() }
        }
    }

    pub fn to_obstacle(&self, grid: &OccupancyGrid) -> Obstacle {
        Obstacle { id: self.id, shape: self.to_shape(grid) }
    }
}

#[derive(Clone, Copy)]
struct Run {
    c0: u32,
    c1: u32,
    rect: u32,
}

fn find(parent: &mut [u32], mut i: u32) -> u32 {
    while parent[i as usize] != i {
        let p = parent[i as usize];
        parent[i as usize] = parent[p as usize];
        i = p;
    }
    i
}

/// Connected components of blocked cells, each as disjoint rectangles.
///
/// Runs of blocked cells are found row by row (bottom row first) and joined with a
/// union-find; a run with exactly the span of a run in the row below extends that
/// run's rectangle. Cost is linear in the number of cells. Ids are assigned in the
/// order components are first met (bottom row first, left to right).
pub fn grid_components(grid: &OccupancyGrid, conv: &GridConversion) -> Vec<GridComponent> {
    let (w, h) = (grid.width, grid.height);
    // 8-connectivity lets runs touching only at a corner join: widen by one cell.
    let touch = u32::from(conv.connectivity == Connectivity::Eight);
    let mut runs: Vec<Run> = Vec::new();
    let mut rects: Vec<CellRect> = Vec::new();
    let mut parent: Vec<u32> = Vec::new();
    let mut prev_start = 0usize;
    for row in 0..h {
        let cur_start = runs.len();
        let cells = &grid.cells[row * w..(row + 1) * w];
        let mut c = 0usize;
        while c < w {
            if !blocked(cells[c], conv.unknown) {
                c += 1;
                continue;
            }
            let c0 = c;
            while c < w && blocked(cells[c], conv.unknown) {
                c += 1;
            }
            let id = runs.len() as u32;
            runs.push(Run { c0: c0 as u32, c1: c as u32, rect: u32::MAX });
            parent.push(id);
        }
        // Join with the previous row's runs (both lists sorted, disjoint).
        let mut k = prev_start;
        for j in cur_start..runs.len() {
            let cur = runs[j];
            while k < cur_start && runs[k].c1 + touch <= cur.c0 {
                k += 1;
            }
            let mut m = k;
            while m < cur_start && runs[m].c0 < cur.c1 + touch {
                let (a, b) = (find(&mut parent, j as u32), find(&mut parent, m as u32));
                if a != b {
                    parent[a.max(b) as usize] = a.min(b);
                }
                if runs[m].c0 == cur.c0 && runs[m].c1 == cur.c1 && runs[j].rect == u32::MAX {
                    let r = runs[m].rect;
                    rects[r as usize].row1 = row + 1;
                    runs[j].rect = r;
                }
                m += 1;
            }
            if runs[j].rect == u32::MAX {
                runs[j].rect = rects.len() as u32;
                rects.push(CellRect { col0: cur.c0 as usize, row0: row, col1: cur.c1 as usize, row1: row + 1 });
            }
        }
        prev_start = cur_start;
    }
    // Components in order of first appearance.
    let mut component_of_root: Vec<u32> = vec![u32::MAX; runs.len()];
    let mut components: Vec<GridComponent> = Vec::new();
    let mut rect_seen = vec![false; rects.len()];
    for (i, run) in runs.iter().enumerate() {
        let root = find(&mut parent, i as u32) as usize;
        if component_of_root[root] == u32::MAX {
            component_of_root[root] = components.len() as u32;
            components.push(GridComponent {
                id: ObstacleId(conv.first_id + components.len() as u64),
                rects: Vec::new(),
                cells: 0,
            });
        }
        let comp = &mut components[component_of_root[root] as usize];
        comp.cells += (run.c1 - run.c0) as usize;
        let r = run.rect as usize;
        if !rect_seen[r] {
            rect_seen[r] = true;
            comp.rects.push(rects[r]);
        }
    }
    components
}

/// For each cell (row-major, row 0 at the bottom), the position in
/// [`grid_components`]'s list of the component it belongs to; `None` for a free cell.
///
/// Components are numbered in the order they are first met, bottom row first, left
/// to right (so labels follow the row-major order of each component's first cell).
pub fn grid_component_labels(grid: &OccupancyGrid, conv: &GridConversion) -> Vec<Option<u32>> {
    let mut labels = vec![None; grid.width * grid.height];
    for (k, comp) in grid_components(grid, conv).iter().enumerate() {
        for r in &comp.rects {
            for row in r.row0..r.row1 {
                labels[row * grid.width + r.col0..row * grid.width + r.col1].fill(Some(k as u32));
            }
        }
    }
    labels
}

/// Every component of blocked cells as one obstacle (see [`grid_components`]).
pub fn grid_to_obstacles(grid: &OccupancyGrid, conv: &GridConversion) -> Vec<Obstacle> {
    grid_components(grid, conv).iter().map(|c| c.to_obstacle(grid)).collect()
}

/// The parts of the world bounds that lie outside a rotated grid (space beyond the
/// map counts as blocked): up to four right triangles. Empty when the yaw is a
/// multiple of 90 degrees.
pub fn outside_grid_shapes(grid: &OccupancyGrid) -> Vec<Shape> {
    let c = grid.corners();
    let b = grid.bounds();
    let scale = b.width().max(b.height());
    let mut out = Vec::new();
    for i in 0..4 {
        let (p, q) = (c[i], c[(i + 1) % 4]);
        // The box corner cut off by edge p-q lies to its right (the grid is CCW).
        for corner in [vec2(p.x, q.y), vec2(q.x, p.y)] {
            let tri = [p, q, corner];
            let area = polygon_area(&tri);
            if area < -1e-9 * scale * scale {
                // Snap the box corner onto the exact bounds to avoid slivers outside them.
                let snap = vec2(
                    if (corner.x - b.min[0]).abs() < (corner.x - b.max[0]).abs() { b.min[0] } else { b.max[0] },
                    if (corner.y - b.min[1]).abs() < (corner.y - b.max[1]).abs() { b.min[1] } else { b.max[1] },
                );
                out.push(Shape::Polygon { points: vec![[p.x, p.y], [snap.x, snap.y], [q.x, q.y]] });
                break;
            }
        }
    }
    out
}

/// A world whose bounds are the grid's extent and whose obstacles are the grid's
/// components (ids from `conv.first_id`), plus, for a rotated grid, one more
/// obstacle (next id) covering the bounds outside the grid.
///
/// # Errors
/// Only if a shape fails validation, which would be a bug.
pub fn grid_world(grid: &OccupancyGrid, conv: &GridConversion) -> Result<World> {
    let mut obstacles = grid_to_obstacles(grid, conv);
    let outside = outside_grid_shapes(grid);
    if !outside.is_empty() {
        let id = conv.first_id + obstacles.len() as u64;
        obstacles.push(Obstacle::new(id, Shape::Compound { parts: outside }));
    }
    World::new(grid.bounds(), obstacles)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Grid from text rows, first line = top row (as in map files); `#` blocked, `?` unknown.
    fn grid(rows: &[&str], res: f64, origin: Pose) -> OccupancyGrid {
        OccupancyGrid::from_text(rows, res, origin).unwrap()
    }

    #[test]
    fn components_cover_exactly_the_blocked_cells() {
        let g = grid(&["##..#", "##..#", "....#", "#....", ".#..."], 2.0, Pose::new(0.0, 0.0, 0.0));
        let comps = grid_components(&g, &GridConversion::default());
        // 2x2 block, vertical bar on the right, diagonal pair bottom-left (8-connected).
        assert_eq!(comps.len(), 3);
        let total: usize = comps.iter().map(|c| c.cells).sum();
        assert_eq!(total, g.count(Cell::Occupied));
        for comp in &comps {
            let sum: usize = comp.rects.iter().map(CellRect::cells).sum();
            assert_eq!(sum, comp.cells);
        }
        let four = grid_components(&g, &GridConversion { connectivity: Connectivity::Four, ..Default::default() });
        assert_eq!(four.len(), 4);
        // The 2x2 block merges into one rectangle.
        let block = comps.iter().find(|c| c.cells == 4 && c.rects.len() == 1).expect("2x2 block is one rect");
        assert_eq!(block.rects[0], CellRect { col0: 0, row0: 3, col1: 2, row1: 5 });
        assert_eq!(block.to_shape(&g), Shape::Rectangle { center: [2.0, 8.0], size: [4.0, 4.0], angle: 0.0 });
    }

    #[test]
    fn component_labels_follow_the_first_cell_order() {
        // Rows as in a map file (top first): the bottom row is met first.
        let g = grid(&["#..#", "#.##", "..#.", "#..."], 1.0, Pose::new(0.0, 0.0, 0.0));
        let four = GridConversion { connectivity: Connectivity::Four, ..Default::default() };
        let labels = grid_component_labels(&g, &four);
        let at = |col: usize, row: usize| labels[row * 4 + col];
        assert_eq!(at(0, 0), Some(0), "bottom-left cell");
        assert_eq!((at(2, 1), at(2, 2), at(3, 2), at(3, 3)), (Some(1), Some(1), Some(1), Some(1)));
        assert_eq!((at(0, 2), at(0, 3)), (Some(2), Some(2)));
        assert_eq!(at(1, 0), None);
        assert_eq!(labels.iter().flatten().count(), g.count(Cell::Occupied));
        // 8-connectivity joins the bottom-left cell with nothing else here, but joins
        // the diagonal pair in a staircase.
        let stairs = grid(&[".#", "#."], 1.0, Pose::new(0.0, 0.0, 0.0));
        assert_eq!(grid_component_labels(&stairs, &GridConversion::default()), vec![Some(0), None, None, Some(0)]);
        assert_eq!(grid_component_labels(&stairs, &four), vec![Some(0), None, None, Some(1)]);
    }

    #[test]
    fn world_collides_exactly_at_cells() {
        let g = grid(&["....", ".#..", "...."], 1.0, Pose::new(10.0, 20.0, 0.0));
        let w = grid_world(&g, &GridConversion::default()).unwrap();
        assert_eq!(w.bounds(), &Bounds::new(10.0, 20.0, 14.0, 23.0));
        // World::point_clearance reports 0 (not the depth) inside solid obstacles.
        assert!(w.point_clearance(vec2(11.5, 21.5), 5.0) <= 0.0, "inside the blocked cell");
        assert!(w.point_clearance(vec2(12.6, 21.5), 5.0) > 0.5);
        assert!((w.point_clearance(vec2(12.5, 21.5), 5.0) - 0.5).abs() < 1e-9);
    }

    #[test]
    fn unknown_cells_follow_the_option() {
        let g = grid(&["??", ".."], 1.0, Pose::new(0.0, 0.0, 0.0));
        assert_eq!(grid_to_obstacles(&g, &GridConversion::default()).len(), 1);
        let free = GridConversion { unknown: UnknownCells::Free, ..Default::default() };
        assert!(grid_to_obstacles(&g, &free).is_empty());
    }

    #[test]
    fn rotated_grid_blocks_the_space_outside_it() {
        let g = grid(&["...", "...", "..."], 1.0, Pose::new(0.0, 0.0, 0.4));
        let w = grid_world(&g, &GridConversion::default()).unwrap();
        assert_eq!(w.obstacles().len(), 1, "only the outside triangles");
        let b = *w.bounds();
        let inside = g.cell_center(1, 1);
        assert!(w.point_clearance(inside, 5.0) > 0.0);
        // Bounds corners are outside the rotated grid, hence inside the obstacle.
        assert!(w.point_clearance(vec2(b.max[0] - 1e-3, b.min[1] + 1e-3), 5.0) <= 0.0);
        assert!(w.point_clearance(vec2(b.min[0] + 1e-3, b.min[1] + 1e-3), 5.0) <= 0.0);
        let covered: f64 = w.obstacles()[0].shape.area() + 9.0;
        assert!((covered - b.width() * b.height()).abs() < 1e-9, "triangles + grid = bounds");
        assert_eq!(g.cell_at(inside), Some((1, 1)));
        let straight = grid(&["..", ".."], 1.0, Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        assert!(outside_grid_shapes(&straight).is_empty());
    }

    #[test]
    fn limits_reject_huge_headers() {
        let e = GridLimits::default().check(100_000, 100_000).unwrap_err().to_string();
        assert!(e.contains("10000000000 cells") && e.contains("limit"), "{e}");
        assert!(GridLimits::default().check(u64::MAX, u64::MAX).is_err());
        assert_eq!(GridLimits::default().check(256, 256).unwrap(), 65536);
        assert!(GridLimits::default().check(0, 5).is_err());
    }
}
