//! Saying before planning that planning cannot succeed: the goal lies in another
//! free-space component than the start (proven on the clearance map), or the car
//! cannot drive forward out of its start pose at all.

use crate::error::Result;
use crate::geometry::{Pose, Vec2};
use crate::planner::Status;
use crate::scenario::Scenario;
use crate::vehicle::drive_arc;
use crate::world::ClearanceMap;

/// Why a scenario cannot be solved.
#[derive(Clone, Debug, PartialEq)]
pub enum Diagnosis {
    /// No continuous motion of the car joins the start to the goal region: the
    /// clearance-map cells a car centre can pass lie in different components.
    /// Sizes are in cells of the map (`cell` m square).
    Unreachable { start_component_cells: usize, goal_component_cells: usize, cell: f64 },
    /// Every constant-steering forward arc (full left to full right) collides
    /// within one car length; `free_distance` is the farthest any of them got (m).
    BlockedStart { free_distance: f64, arcs: usize },
}

impl Diagnosis {
    /// The planner status that says it.
    pub fn status(&self) -> Status {
        match self {
            Diagnosis::Unreachable { .. } => Status::Unreachable,
            Diagnosis::BlockedStart { .. } => Status::BlockedStart,
        }
    }

    /// One line for users, naming the component sizes or the free distance.
    pub fn message(&self) -> String {
        match self {
            Diagnosis::Unreachable { start_component_cells, goal_component_cells, cell } => {
                let area = |n: usize| n as f64 * cell * cell;
                format!(
                    "the goal is unreachable: the start's free region ({start_component_cells} cells, {:.0} m^2) does not \
                     connect to the goal's ({goal_component_cells} cells, {:.0} m^2) for a car this wide",
                    area(*start_component_cells),
                    area(*goal_component_cells)
                )
            }
            Diagnosis::BlockedStart { free_distance, arcs } => format!(
                "the start is blocked: each of {arcs} forward arcs within the steering limit collides after at most \
                 {free_distance:.2} m, less than a car length"
            ),
        }
    }
}

/// Forward arcs tried by the blocked-start check, evenly spread over the steering range.
pub const START_ARCS: usize = 9;

/// Cells per vehicle width of the `unreachable` proof's map: finer than the route
/// map's ([`crate::world::clearance::CELLS_PER_VEHICLE_WIDTH`]), since the proof
/// loses half a cell diagonal (and, off the grid, a cell diagonal more) against the
/// car's half-width; its values are capped low, so its transform stays cheap.
pub const PROOF_CELLS_PER_VEHICLE_WIDTH: f64 = 8.0;

/// The cell size of the proof's map for `vehicle` in `world`.
pub fn proof_cell_size(world: &crate::world::World, vehicle: &crate::vehicle::Vehicle) -> f64 {
    ClearanceMap::cell_size_with(world, vehicle, PROOF_CELLS_PER_VEHICLE_WIDTH)
}

/// [`diagnose_with`] on the proof's clearance map ([`proof_map`]).
///
/// # Errors
/// As [`ClearanceMap::for_vehicle`].
pub fn diagnose(scenario: &Scenario) -> Result<Option<Diagnosis>> {
    if let Some(d) = blocked_start(scenario) {
        return Ok(Some(d));
    }
    if !map_can_prove(&scenario.world, &scenario.problem.vehicle) {
        return Ok(None);
    }
    let map = proof_map(&scenario.world, &scenario.problem.vehicle)?;
    Ok(unreachable(scenario, &map))
}

/// The clearance map [`unreachable`] needs for `vehicle`: cells of
/// [`proof_cell_size`], with values capped just above the proof's threshold. A cell
/// is free for the proof on this map exactly when it is on a full map of those cells
/// (values up to the cap are the same, and the cap is above any threshold), and the
/// transform is far cheaper with the lower cap.
///
/// # Errors
/// As [`ClearanceMap::for_vehicle`].
pub fn proof_map(world: &crate::world::World, vehicle: &crate::vehicle::Vehicle) -> Result<ClearanceMap> {
    let cell = proof_cell_size(world, vehicle);
    let (r, h) = (0.5 * vehicle.length.min(vehicle.width), 0.5 * std::f64::consts::SQRT_2 * cell);
    // At least the threshold of `unreachable` (r - h less a non-negative error),
    // with a cell to spare so that f32 rounding at the cap cannot matter.
    let cap = (r - h).max(0.0) + cell;
    ClearanceMap::with_block(world, cell, cap, ClearanceMap::block_for(vehicle, cell))
}

/// Seconds the clearance-map proof is expected to take for this world and vehicle:
/// the map's cells times a per-cell cost (distance transform and raster measured at
/// 45 ns per cell on the 2-core bench machine, docs/benchmarks.md; 60 ns assumed).
/// Callers spend a proof only where it fits the time budget.
pub fn estimated_proof_s(world: &crate::world::World, vehicle: &crate::vehicle::Vehicle) -> f64 {
    let cell = proof_cell_size(world, vehicle);
    let b = world.bounds();
    ((b.width() / cell).ceil() * (b.height() / cell).ceil()) * 60e-9
}

/// Whether the proof's map ([`proof_cell_size`]) has cells fine enough for [`unreachable`] to
/// prove anything: its threshold `r - h` is positive only when half a cell diagonal
/// is below half the car's smaller side. A world too large for such cells within
/// the map's memory budget is left undiagnosed (and no map is built for it).
pub fn map_can_prove(world: &crate::world::World, vehicle: &crate::vehicle::Vehicle) -> bool {
    let cell = proof_cell_size(world, vehicle);
    cell.is_finite() && 0.5 * std::f64::consts::SQRT_2 * cell < 0.5 * vehicle.length.min(vehicle.width)
}

/// `BlockedStart` if [`blocked_start`] finds no arc out; else `Unreachable` if
/// [`unreachable`] proves it; else `None` (the scenario may still be unsolvable).
pub fn diagnose_with(scenario: &Scenario, map: &ClearanceMap) -> Option<Diagnosis> {
    blocked_start(scenario).or_else(|| unreachable(scenario, map))
}

/// Drives each of [`START_ARCS`] constant-curvature arcs (steering from `-max_steer`
/// to `max_steer`) forward from the start pose, checking the footprint every
/// quarter width; `BlockedStart` if every arc collides within one car length.
/// This is a claim about those arcs, not about every steering sequence.
pub fn blocked_start(scenario: &Scenario) -> Option<Diagnosis> {
    let v = &scenario.problem.vehicle;
    let fp = v.footprint();
    let start: Pose = scenario.problem.task.start;
    let step = (0.25 * v.width).min(v.step_length()).max(1e-3);
    let mut farthest: f64 = 0.0;
    for k in 0..START_ARCS {
        let steer = -v.max_steer + 2.0 * v.max_steer * k as f64 / (START_ARCS - 1) as f64;
        let kappa = steer.tan() / v.wheelbase;
        let mut d = 0.0;
        loop {
            let next = (d + step).min(v.length);
            if scenario.world.collides(&fp, &drive_arc(&start, kappa, next)) {
                break;
            }
            d = next;
            if d >= v.length {
                return None;
            }
        }
        farthest = farthest.max(d);
    }
    Some(Diagnosis::BlockedStart { free_distance: farthest, arcs: START_ARCS })
}

/// `Unreachable` when the goal region lies in no free-space component of the start.
///
/// Proof: the car contains the disc of radius `min(length, width) / 2` about its
/// footprint centre, so along any motion that centre keeps a true clearance of at
/// least that radius `r`. Each point is within half a cell diagonal `h` of its
/// cell's centre, and a cell's value understates its centre's true clearance by at
/// most [`ClearanceMap::overstatement`] `e` (`2 h`, or 0 on grid-aligned worlds), so
/// every cell the centre passes has a value of at least `r - h - e`. A continuous curve moves between 4-neighbours (at a corner point all
/// four cells qualify), so the centre stays in one 4-connected component of those
/// cells. At the goal the centre is within `tolerance + |centre - rear axle|` of the
/// goal point; if no cell that close is in the start's component, no motion exists.
pub fn unreachable(scenario: &Scenario, map: &ClearanceMap) -> Option<Diagnosis> {
    let v = &scenario.problem.vehicle;
    let fp = v.footprint();
    let s = map.cell();
    let h = 0.5 * std::f64::consts::SQRT_2 * s;
    let r = 0.5 * v.length.min(v.width);
    // Slightly below the proven threshold: f32 rounding of the values.
    let threshold = r - h - map.overstatement() - 1e-4;
    let start = fp.center(&scenario.problem.task.start);
    let (sc, sr) = map.cell_of(start)?;
    let goal = scenario.problem.task.goal.position();
    let offset = (fp.center(&Pose::new(0.0, 0.0, 0.0)) - Vec2::ZERO).length();
    let reach = scenario.problem.task.goal.tolerance + offset + h;
    let lo = map.nearest_cell(goal - Vec2::splat(reach));
    let hi = map.nearest_cell(goal + Vec2::splat(reach));
    let mut goal_cells = Vec::new();
    for row in lo.1..=hi.1 {
        for col in lo.0..=hi.0 {
            if (map.cell_center(col, row) - goal).length() <= reach {
                goal_cells.push(row * map.cols() + col);
            }
        }
    }
    let mut fill = FloodFill::new(map, threshold);
    // Only the start's component and the goal's are needed, not a labelling of the
    // whole map; the start's fill stops as soon as it meets a goal cell.
    let start_component_cells = match fill.run(sr * map.cols() + sc, &goal_cells) {
        Fill::Blocked => return None,
        Fill::Met => return None,
        Fill::Size(n) => n,
    };
    let mut goal_component_cells = 0;
    for &g in &goal_cells {
        if let Fill::Size(n) = fill.run(g, &[]) {
            goal_component_cells = goal_component_cells.max(n);
        }
    }
    Some(Diagnosis::Unreachable { start_component_cells, goal_component_cells, cell: s })
}

/// What one flood fill found.
enum Fill {
    /// The seed is not free, or already filled.
    Blocked,
    /// The fill reached one of the cells it was told to stop at.
    Met,
    /// The seed's 4-connected component has this many free cells.
    Size(usize),
}

/// Span flood fills over the free cells of a map (value at least `threshold`),
/// each cell filled at most once over all fills.
struct FloodFill {
    cols: usize,
    /// Free and not filled yet (one pass over the values up front, so each test
    /// during the fill reads one byte).
    open: Vec<bool>,
    /// Seeds of spans still to fill.
    stack: Vec<usize>,
}

impl FloodFill {
    fn new(map: &ClearanceMap, threshold: f64) -> Self {
        let open = map.values().iter().map(|&v| f64::from(v) >= threshold).collect();
        FloodFill { cols: map.cols(), open, stack: Vec::new() }
    }

    fn open(&self, i: usize) -> bool {
        self.open[i]
    }

    /// Fills the component of `seed`; [`Fill::Met`] as soon as it fills one of `stop`.
    fn run(&mut self, seed: usize, stop: &[usize]) -> Fill {
        if !self.open(seed) {
            return Fill::Blocked;
        }
        let (cols, rows) = (self.cols, self.open.len() / self.cols);
        // Rows and columns holding `stop` cells, so most spans skip the list.
        let (mut rows_lo, mut rows_hi, mut cols_lo, mut cols_hi) = (usize::MAX, 0, usize::MAX, 0);
        for &t in stop {
            (rows_lo, rows_hi) = (rows_lo.min(t / cols), rows_hi.max(t / cols));
            (cols_lo, cols_hi) = (cols_lo.min(t % cols), cols_hi.max(t % cols));
        }
        let mut size = 0;
        self.stack.clear();
        self.stack.push(seed);
        while let Some(i) = self.stack.pop() {
            if !self.open(i) {
                continue;
            }
            // The maximal run of open cells through `i` in its row.
            let (row, base) = (i / cols, i / cols * cols);
            let (mut a, mut b) = (i, i);
            while a > base && self.open(a - 1) {
                a -= 1;
            }
            while b + 1 < base + cols && self.open(b + 1) {
                b += 1;
            }
            self.open[a..=b].fill(false);
            size += b - a + 1;
            let near = (rows_lo..=rows_hi).contains(&row) && a - base <= cols_hi && b - base >= cols_lo;
            if near && stop.iter().any(|&t| (a..=b).contains(&t)) {
                return Fill::Met;
            }
            // One seed per run of open cells in the rows below and above.
            for next in [row.checked_sub(1), (row + 1 < rows).then_some(row + 1)].into_iter().flatten() {
                let mut inside = false;
                for j in (a..=b).map(|k| k - base + next * cols) {
                    let open = self.open(j);
                    if open && !inside {
                        self.stack.push(j);
                    }
                    inside = open;
                }
            }
        }
        Fill::Size(size)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::scenario::{GoalRegion, Task};
    use crate::vehicle::Vehicle;
    use crate::world::{Bounds, Obstacle, World};

    fn scenario(obstacles: Vec<Obstacle>, start: Pose, goal: Vec2) -> Scenario {
        let w = World::new(Bounds::new(0.0, 0.0, 100.0, 60.0), obstacles).unwrap();
        let task = Task { start, goal: GoalRegion::point(goal.x, goal.y, 2.0) };
        Scenario::new("t", w, Vehicle::paper_car(), task).unwrap()
    }

    fn wall(gap: f64) -> Vec<Obstacle> {
        let part = |y0, y1| Shape::aabb_rect(vec2(48.0, y0), vec2(52.0, y1));
        vec![Obstacle::new(0, part(0.0, 30.0 - 0.5 * gap)), Obstacle::new(1, part(30.0 + 0.5 * gap, 60.0))]
    }

    #[test]
    fn a_walled_off_goal_is_unreachable_and_a_door_the_car_fits_is_not() {
        let s = scenario(wall(0.0), Pose::new(10.0, 30.0, 0.0), vec2(90.0, 30.0));
        let d = diagnose(&s).unwrap().expect("walled off");
        let Diagnosis::Unreachable { start_component_cells, goal_component_cells, .. } = d.clone() else {
            panic!("{d:?}")
        };
        assert!(start_component_cells > 1000 && goal_component_cells > 1000, "{d:?}");
        assert!(d.message().contains(&start_component_cells.to_string()), "{}", d.message());
        // A 2.6 m door: the 2.5 m car fits, so no proof of unreachability may exist.
        assert_eq!(diagnose(&scenario(wall(2.6), Pose::new(10.0, 30.0, 0.0), vec2(90.0, 30.0))).unwrap(), None);
        // A 1 m slit in a wall off the cell edges: provably too narrow (the proof
        // allows for the map's cell diagonal of error).
        let slit = diagnose(&scenario(wall(1.0), Pose::new(10.0, 30.0, 0.0), vec2(90.0, 30.0))).unwrap();
        assert!(matches!(slit, Some(Diagnosis::Unreachable { .. })), "{slit:?}");
    }

    /// The proof by labelling every component of a full map of the proof's cells.
    fn labelled(scenario: &Scenario) -> Option<Diagnosis> {
        use crate::scenario::builtin::FreeSpaceRaster;
        let v = &scenario.problem.vehicle;
        let cell = proof_cell_size(&scenario.world, v);
        let map = ClearanceMap::new(&scenario.world, cell, ClearanceMap::max_distance_for(v)).unwrap();
        let fp = v.footprint();
        let s = map.cell();
        let h = 0.5 * std::f64::consts::SQRT_2 * s;
        let threshold = 0.5 * v.length.min(v.width) - h - map.overstatement() - 1e-4;
        let raster = FreeSpaceRaster::from_clearance(&map, threshold);
        let (sc, sr) = map.cell_of(fp.center(&scenario.problem.task.start))?;
        let start_label = raster.component_of_cell(sc, sr)?;
        let goal = scenario.problem.task.goal.position();
        let offset = (fp.center(&Pose::new(0.0, 0.0, 0.0)) - Vec2::ZERO).length();
        let reach = scenario.problem.task.goal.tolerance + offset + h;
        let (lo, hi) = (map.nearest_cell(goal - Vec2::splat(reach)), map.nearest_cell(goal + Vec2::splat(reach)));
        let mut goal_labels = Vec::new();
        for row in lo.1..=hi.1 {
            for col in lo.0..=hi.0 {
                if (map.cell_center(col, row) - goal).length() > reach {
                    continue;
                }
                if let Some(label) = raster.component_of_cell(col, row) {
                    if label == start_label {
                        return None;
                    }
                    goal_labels.push(label);
                }
            }
        }
        let sizes = raster.component_sizes();
        let goal_component_cells = goal_labels.iter().map(|&l| sizes[l as usize]).max().unwrap_or(0);
        Some(Diagnosis::Unreachable {
            start_component_cells: sizes[start_label as usize],
            goal_component_cells,
            cell: s,
        })
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(40))]
        /// Flood fills from the start and the goal on the capped proof map give what
        /// labelling the whole full map gives.
        #[test]
        fn flood_fills_on_the_proof_map_equal_labelling_the_full_map(
            posts in proptest::collection::vec((0.0f64..100.0, 0.0f64..60.0, 0.5f64..9.0, proptest::bool::ANY), 0..40),
            start in (2.0f64..98.0, 2.0f64..58.0),
            goal in (2.0f64..98.0, 2.0f64..58.0),
            gap in 0.0f64..4.0,
        ) {
            // A wall across the middle with a door that may or may not let the car through.
            let mut obstacles = wall(gap);
            obstacles.extend(posts
                .iter()
                .enumerate()
                .map(|(k, &(x, y, size, round))| {
                    let shape = if round {
                        Shape::Circle { center: [x, y], radius: 0.5 * size }
                    } else {
                        Shape::aabb_rect(vec2(x, y), vec2(x + size, y + 0.3 * size))
                    };
                    Obstacle::new(k as u64 + 2, shape)
                }));
            let w = World::new(Bounds::new(0.0, 0.0, 100.0, 60.0), obstacles).unwrap();
            let task = Task { start: Pose::new(start.0, start.1, 0.0), goal: GoalRegion::point(goal.0, goal.1, 2.0) };
            // Starts and goals inside an obstacle are not scenarios.
            let Ok(s) = Scenario::new("t", w, Vehicle::paper_car(), task) else { return Ok(()) };
            let map = proof_map(&s.world, &s.problem.vehicle).unwrap();
            proptest::prop_assert_eq!(unreachable(&s, &map), labelled(&s));
        }
    }

    #[test]
    fn the_walled_off_goal_gives_the_labelled_sizes() {
        let s = scenario(wall(0.0), Pose::new(10.0, 30.0, 0.0), vec2(90.0, 30.0));
        let d = diagnose(&s).unwrap();
        assert!(d.is_some());
        assert_eq!(d, labelled(&s));
    }

    #[test]
    fn a_car_nosed_into_a_pocket_is_blocked_and_one_facing_out_is_not() {
        // A pocket 3 m wide, 6 m deep, open to the west; the car is in it facing east.
        let rect = |x0, y0, x1, y1| Obstacle::new(0, Shape::aabb_rect(vec2(x0, y0), vec2(x1, y1)));
        let pocket = vec![
            rect(20.0, 25.0, 28.0, 26.0),
            Obstacle { id: crate::world::ObstacleId(1), ..rect(20.0, 29.0, 28.0, 30.0) },
            Obstacle { id: crate::world::ObstacleId(2), ..rect(27.0, 25.0, 28.0, 30.0) },
        ];
        let s = scenario(pocket.clone(), Pose::new(21.5, 27.5, 0.0), vec2(90.0, 30.0));
        let d = blocked_start(&s).expect("nose against the wall");
        assert!(d.message().contains("blocked"), "{}", d.message());
        assert!(matches!(diagnose(&s).unwrap(), Some(Diagnosis::BlockedStart { .. })));
        let out = scenario(pocket, Pose::new(24.0, 27.5, std::f64::consts::PI), vec2(90.0, 30.0));
        assert_eq!(blocked_start(&out), None);
    }
}
