//! Peak memory of a clearance map on a 1024 x 1024-cell, 2 m/cell occupancy grid
//! (rooms of 32 cells with 4-cell doors), read from the kernel's high-water mark
//! before and after building it.
//!
//! `cargo run --release -p apapf --example clearance_memory` (Linux: reads /proc/self/status)

use apapf::geometry::Pose;
use apapf::io::{grid_world, Cell, GridConversion, OccupancyGrid};
use apapf::vehicle::Vehicle;
use apapf::world::ClearanceMap;
use std::time::Instant;

/// Peak resident memory so far (MB), if the platform reports it.
fn peak_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<f64>().ok()? / 1024.0)
}

fn main() -> apapf::Result<()> {
    const SIDE: usize = 1024;
    let cells = (0..SIDE * SIDE)
        .map(|i| {
            let (c, r) = (i % SIDE, i / SIDE);
            let door = |t: usize| (14..18).contains(&(t % 32));
            if (c % 32 == 0 && !door(r)) || (r % 32 == 0 && !door(c)) {
                Cell::Occupied
            } else {
                Cell::Free
            }
        })
        .collect();
    let grid = OccupancyGrid::new(SIDE, SIDE, 2.0, Pose::new(0.0, 0.0, 0.0), cells)?;
    let world = grid_world(&grid, &GridConversion::default())?;
    let before = peak_mb();
    let t = Instant::now();
    let map = ClearanceMap::for_vehicle(&world, &Vehicle::paper_car())?;
    let took = t.elapsed();
    let after = peak_mb();
    println!(
        "clearance map {} x {} cells of {} m in {:.0} ms; peak RSS {:.0} MB before, {:.0} MB after (+{:.0} MB)",
        map.cols(),
        map.rows(),
        map.cell(),
        took.as_secs_f64() * 1e3,
        before.unwrap_or(f64::NAN),
        after.unwrap_or(f64::NAN),
        after.unwrap_or(f64::NAN) - before.unwrap_or(f64::NAN)
    );
    Ok(())
}
