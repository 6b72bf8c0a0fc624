//! Free-space connectivity on a raster: is every place a vehicle of a given
//! half-width (plus margin) can stand reachable from every other?
//!
//! Used to check the built-in maps (a street network with an unreachable pocket
//! would let a start or goal land where no planner can go) and useful for any
//! world a user loads.

use crate::error::{require_positive, Error, Result};
use crate::geometry::vec2;
use crate::world::{ClearanceMap, World};

/// Largest raster the check builds (cells), so a tiny `cell` cannot exhaust memory.
pub const MAX_RASTER_CELLS: usize = 16_000_000;

/// Free cells of a world rasterised at `cell` metres, and their 4-connected
/// components.
///
/// A cell is free when its centre is more than `clearance` metres from every
/// obstacle and from the world boundary, i.e. the obstacles are inflated by
/// `clearance` (`World::point_clearance`).
#[derive(Clone, Debug)]
pub struct FreeSpaceRaster {
    origin: [f64; 2],
    cell: f64,
    columns: usize,
    rows: usize,
    /// Component label of each cell (row-major, row 0 at the bottom); `NONE` if blocked.
    labels: Vec<u32>,
    /// Number of cells in each component, indexed by label.
    component_sizes: Vec<usize>,
}

const NONE: u32 = u32::MAX;

impl FreeSpaceRaster {
    /// Rasterises `world` and labels the connected components of free space.
    ///
    /// # Errors
    /// `clearance` must be finite and >= 0, `cell` positive, and the raster at most
    /// [`MAX_RASTER_CELLS`] cells.
    pub fn new(world: &World, clearance: f64, cell: f64) -> Result<Self> {
        crate::error::require_finite("clearance", clearance)?;
        if clearance < 0.0 {
            return Err(Error::argument("clearance", format!("must be >= 0, got {}", crate::error::Num(clearance))));
        }
        require_positive("cell", cell)?;
        let b = world.bounds();
        let columns = (b.width() / cell).ceil() as usize;
        let rows = (b.height() / cell).ceil() as usize;
        if columns.saturating_mul(rows) > MAX_RASTER_CELLS {
            return Err(Error::argument(
                "cell",
                format!("a {cell} m raster of this world has {columns} x {rows} cells, more than {MAX_RASTER_CELLS}"),
            ));
        }
        let origin = b.min;
        let mut free = vec![false; columns * rows];
        for r in 0..rows {
            for c in 0..columns {
                let p = vec2(origin[0] + (c as f64 + 0.5) * cell, origin[1] + (r as f64 + 0.5) * cell);
                // Capped query: only obstacles within reach of the inflated margin matter.
                free[r * columns + c] = b.contains(p) && world.point_clearance(p, clearance + cell) > clearance;
            }
        }
        Ok(Self::label(origin, cell, columns, rows, &free))
    }

    /// The free cells of a clearance map, those of value at least `threshold` (m).
    pub fn from_clearance(map: &ClearanceMap, threshold: f64) -> Self {
        let free: Vec<bool> = map.values().iter().map(|&v| f64::from(v) >= threshold).collect();
        let b = map.bounds();
        Self::label(b.min, map.cell(), map.cols(), map.rows(), &free)
    }

    /// Labels the 4-connected components of `free` (row-major, row 0 at the bottom).
    fn label(origin: [f64; 2], cell: f64, columns: usize, rows: usize, free: &[bool]) -> Self {
        let mut labels = vec![NONE; columns * rows];
        let mut component_sizes = Vec::new();
        let mut stack = Vec::new();
        for start in 0..free.len() {
            if !free[start] || labels[start] != NONE {
                continue;
            }
            let label = component_sizes.len() as u32;
            let mut size = 0usize;
            labels[start] = label;
            stack.push(start);
            while let Some(i) = stack.pop() {
                size += 1;
                let (r, c) = (i / columns, i % columns);
                let mut visit = |j: usize| {
                    if free[j] && labels[j] == NONE {
                        labels[j] = label;
                        stack.push(j);
                    }
                };
                if c > 0 {
                    visit(i - 1);
                }
                if c + 1 < columns {
                    visit(i + 1);
                }
                if r > 0 {
                    visit(i - columns);
                }
                if r + 1 < rows {
                    visit(i + columns);
                }
            }
            component_sizes.push(size);
        }
        FreeSpaceRaster { origin, cell, columns, rows, labels, component_sizes }
    }

    /// Number of cells in each connected component of free space.
    pub fn component_sizes(&self) -> &[usize] {
        &self.component_sizes
    }

    /// Number of free cells.
    pub fn free_cells(&self) -> usize {
        self.component_sizes.iter().sum()
    }

    /// Component of the cell containing `(x, y)`, or `None` if it is blocked or
    /// outside the raster.
    pub fn component_at(&self, x: f64, y: f64) -> Option<u32> {
        let c = ((x - self.origin[0]) / self.cell).floor();
        let r = ((y - self.origin[1]) / self.cell).floor();
        if !(c >= 0.0 && r >= 0.0) {
            return None;
        }
        self.component_of_cell(c as usize, r as usize)
    }

    /// Component of cell `(col, row)`, or `None` if it is blocked or out of range.
    pub fn component_of_cell(&self, col: usize, row: usize) -> Option<u32> {
        if col >= self.columns || row >= self.rows {
            return None;
        }
        let label = self.labels[row * self.columns + col];
        (label != NONE).then_some(label)
    }

    /// True if both points lie in free cells of the same component.
    pub fn connects(&self, a: [f64; 2], b: [f64; 2]) -> bool {
        matches!((self.component_at(a[0], a[1]), self.component_at(b[0], b[1])), (Some(p), Some(q)) if p == q)
    }
}

/// True if the free space of `world`, with obstacles inflated by `clearance`
/// metres and rasterised at `cell` metres, is one non-empty 4-connected region.
///
/// For a car, `clearance` is its half-width plus a safety margin (for the paper's
/// 2.5 m wide car: 1.25 + 1.5 m): then every street cell is reachable from every
/// other, so a street map has no unreachable pocket.
///
/// # Errors
/// As [`FreeSpaceRaster::new`].
pub fn free_space_connected(world: &World, clearance: f64, cell: f64) -> Result<bool> {
    Ok(FreeSpaceRaster::new(world, clearance, cell)?.component_sizes().len() == 1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::world::{Bounds, Obstacle};

    fn wall_world(gap: f64) -> World {
        // A wall across x = 50 with a gap of `gap` metres centred at y = 50.
        let lower = Shape::aabb_rect(vec2(49.0, 0.0), vec2(51.0, 50.0 - 0.5 * gap));
        let upper = Shape::aabb_rect(vec2(49.0, 50.0 + 0.5 * gap), vec2(51.0, 100.0));
        World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![Obstacle::new(0, lower), Obstacle::new(1, upper)]).unwrap()
    }

    #[test]
    fn a_gap_wider_than_the_inflated_car_connects_both_sides() {
        let w = wall_world(8.0);
        assert!(free_space_connected(&w, 2.75, 0.5).unwrap());
        let r = FreeSpaceRaster::new(&w, 2.75, 0.5).unwrap();
        assert!(r.connects([10.0, 10.0], [90.0, 90.0]));
    }

    #[test]
    fn a_gap_narrower_than_the_inflated_car_splits_free_space() {
        let w = wall_world(5.0);
        let r = FreeSpaceRaster::new(&w, 2.75, 0.5).unwrap();
        assert_eq!(r.component_sizes().len(), 2);
        assert!(!r.connects([10.0, 10.0], [90.0, 90.0]));
        assert!(r.connects([10.0, 10.0], [10.0, 90.0]));
        assert_eq!(r.component_at(50.0, 10.0), None, "inside the wall");
        assert!(!free_space_connected(&w, 2.75, 0.5).unwrap());
    }

    #[test]
    fn bad_arguments_are_errors() {
        let w = wall_world(8.0);
        assert!(free_space_connected(&w, -1.0, 0.5).is_err());
        assert!(free_space_connected(&w, 1.0, 0.0).is_err());
        assert!(free_space_connected(&w, 1.0, 1e-4).unwrap_err().to_string().contains("cells"));
    }
}
