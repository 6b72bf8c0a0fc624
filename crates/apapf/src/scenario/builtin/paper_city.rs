//! `paper-city`: the 300 x 300 m street map of paper section V, generated from a seed.
//!
//! Construction (all choices from one `ChaCha8Rng` seeded with the scenario seed):
//! 1. 4 or 5 straight streets per axis on a jittered grid (pitch 60 or 75 m,
//!    centres moved by up to 15 % of the pitch), each with its own width.
//! 2. The map is then a grid of cells: blocks (between streets), street segments
//!    (a street between two crossing streets, or between one and the border) and
//!    junctions. Blocks become 1-4 touching buildings.
//! 3. 2-4 segments become dead ends (a building closes part of the segment, so
//!    the open stub ends at a wall), 4-6 segments between junctions and then as
//!    many more as the coverage needs are filled by a building, always keeping
//!    every junction connected to every other and never so many that 12 m streets
//!    could not make up the coverage; open segments that reach the border are dead
//!    ends too.
//! 4. A common offset to all street widths (clamped to 10-14 m) is solved by
//!    bisection so buildings cover exactly 77.5 % of the map.
//!
//! Every building is an axis-aligned rectangle with its own stable id (index in
//! generation order), so each gets its own repulsive weight. Buildings of a block
//! touch without gaps (no sliver a planner could mistake for a street) and never
//! overlap, so `World::coverage` is exact.
//!
//! Streets are 10-14 m wide: at every junction the 5 x 2.5 m paper car can turn
//! left and right at its steering-angle and steering-rate limits (tested), and
//! free space inflated by 2.75 m (half the car's width + 1.5 m) is one connected
//! region (tested with [`super::free_space_connected`]).

use crate::error::{Error, Result};
use crate::geometry::{vec2, Pose, Shape};
use crate::scenario::{GoalRegion, Scenario, Task};
use crate::vehicle::Vehicle;
use crate::world::{Bounds, Obstacle, World};
use rand::seq::SliceRandom;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Side of the square map (m), as in the paper.
pub const CITY_SIZE: f64 = 300.0;
/// Fraction of the map covered by buildings (paper section V).
pub const CITY_COVERAGE: f64 = 0.775;
/// Narrowest street (m): the 2.5 m car turns at a junction of two such streets.
pub const MIN_STREET_WIDTH: f64 = 10.0;
/// Widest street (m).
pub const MAX_STREET_WIDTH: f64 = 14.0;
/// Goal tolerance (m).
pub const CITY_GOAL_TOLERANCE: f64 = 3.0;

/// Streets per axis are drawn from this range (pitch 75 or 60 m).
const STREETS_PER_AXIS: std::ops::RangeInclusive<usize> = 4..=5;
/// Street centres move by up to this fraction of the pitch.
const CENTRE_JITTER: f64 = 0.15;
/// Drawn street widths before the coverage offset (m).
const BASE_WIDTH: std::ops::Range<f64> = 10.5..13.5;
/// Number of dead-end stubs cut into segments between junctions.
const DEAD_ENDS: std::ops::RangeInclusive<usize> = 2..=4;
/// Number of segments between junctions filled by a building whatever the coverage,
/// so even a sparse map is no perfect grid.
const INTERIOR_BLOCKS: std::ops::RangeInclusive<usize> = 4..=6;
/// Fraction of a dead-end segment left open as a stub.
const STUB_FRACTION: std::ops::Range<f64> = 0.35..0.6;
/// Distance of the start from the edge of its junction, along the street (m).
const START_AFTER_JUNCTION: f64 = 6.0;

/// What occupies one street segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum SegmentState {
    Open,
    /// Filled by one building: the two junctions it joined are no longer adjacent.
    Blocked,
    /// A building fills the segment except a stub of `open_fraction` of its length
    /// at the low-coordinate end (`open_at_low_end`) or the high one.
    DeadEnd {
        open_at_low_end: bool,
        open_fraction: f64,
    },
}

/// How a block is divided into touching buildings (fractions of its extent).
#[derive(Clone, Copy, Debug)]
enum BlockSplit {
    Whole,
    Halves { along_x: bool, at: f64 },
    Thirds { along_x: bool, at: f64, second_at: f64, split_high_part: bool },
    Quarters { at_x: f64, at_y: f64 },
}

#[derive(Clone, Debug)]
pub(crate) struct Street {
    pub center: f64,
    pub base_width: f64,
    /// One entry per interval between crossing streets, from the low border to the high.
    pub segments: Vec<SegmentState>,
}

/// The generated street plan; `streets[0]` run north-south (located by x),
/// `streets[1]` east-west (located by y).
#[derive(Clone, Debug)]
pub(crate) struct CityLayout {
    pub streets: [Vec<Street>; 2],
    splits: Vec<BlockSplit>,
    /// Offset added to every base width (then clamped to 10-14 m).
    pub width_offset: f64,
}

#[derive(Clone, Copy, Debug)]
struct Rect {
    min: [f64; 2],
    max: [f64; 2],
}

impl Rect {
    fn area(&self) -> f64 {
        (self.max[0] - self.min[0]) * (self.max[1] - self.min[1])
    }

    /// Rectangle spanning `along` on `axis` and `across` on the other axis.
    fn on_axes(axis: usize, along: (f64, f64), across: (f64, f64)) -> Rect {
        if axis == 0 {
            Rect { min: [along.0, across.0], max: [along.1, across.1] }
        } else {
            Rect { min: [across.0, along.0], max: [across.1, along.1] }
        }
    }
}

impl CityLayout {
    /// Width of street `i` of `axis` (m) at the current offset.
    #[cfg(test)]
    pub fn width(&self, axis: usize, i: usize) -> f64 {
        Self::width_at(&self.streets[axis][i], self.width_offset)
    }

    fn width_at(street: &Street, offset: f64) -> f64 {
        (street.base_width + offset).clamp(MIN_STREET_WIDTH, MAX_STREET_WIDTH)
    }

    /// Extent of street `i` of `axis` on that axis.
    pub fn street_interval(&self, axis: usize, i: usize, offset: f64) -> (f64, f64) {
        let s = &self.streets[axis][i];
        let w = Self::width_at(s, offset);
        (s.center - 0.5 * w, s.center + 0.5 * w)
    }

    /// Extent on `axis` of the `k`-th gap between streets of that axis (0: from the border).
    pub fn block_interval(&self, axis: usize, k: usize, offset: f64) -> (f64, f64) {
        let n = self.streets[axis].len();
        let lo = if k == 0 { 0.0 } else { self.street_interval(axis, k - 1, offset).1 };
        let hi = if k == n { CITY_SIZE } else { self.street_interval(axis, k, offset).0 };
        (lo, hi)
    }

    /// Centre of the junction of north-south street `i` and east-west street `j`.
    pub fn junction(&self, i: usize, j: usize) -> [f64; 2] {
        [self.streets[0][i].center, self.streets[1][j].center]
    }

    /// Building rectangles in id order: blocks (split), then filled parts of segments.
    fn buildings(&self, offset: f64) -> Vec<Rect> {
        let (nx, ny) = (self.streets[0].len(), self.streets[1].len());
        let mut out = Vec::with_capacity(4 * (nx + 1) * (ny + 1) + 2 * nx * ny);
        for bx in 0..=nx {
            for by in 0..=ny {
                let (x0, x1) = self.block_interval(0, bx, offset);
                let (y0, y1) = self.block_interval(1, by, offset);
                split_block(Rect { min: [x0, y0], max: [x1, y1] }, self.splits[bx * (ny + 1) + by], &mut out);
            }
        }
        for axis in 0..2 {
            let other = 1 - axis;
            for (i, street) in self.streets[axis].iter().enumerate() {
                let across = self.street_interval(axis, i, offset);
                for (k, state) in street.segments.iter().enumerate() {
                    let (lo, hi) = self.block_interval(other, k, offset);
                    let along = match *state {
                        SegmentState::Open => continue,
                        SegmentState::Blocked => (lo, hi),
                        SegmentState::DeadEnd { open_at_low_end: true, open_fraction } => {
                            (lo + open_fraction * (hi - lo), hi)
                        }
                        SegmentState::DeadEnd { open_at_low_end: false, open_fraction } => {
                            (lo, hi - open_fraction * (hi - lo))
                        }
                    };
                    out.push(Rect::on_axes(other, along, across));
                }
            }
        }
        out
    }

    fn covered_area(&self, offset: f64) -> f64 {
        self.buildings(offset).iter().map(Rect::area).sum()
    }

    /// True if every junction is reachable from every other through open segments
    /// (dead ends and blocked segments do not connect).
    pub fn junctions_connected(&self) -> bool {
        let (nx, ny) = (self.streets[0].len(), self.streets[1].len());
        let node = |i: usize, j: usize| i * ny + j;
        let mut parent: Vec<usize> = (0..nx * ny).collect();
        fn find(p: &mut [usize], mut a: usize) -> usize {
            while p[a] != a {
                p[a] = p[p[a]];
                a = p[a];
            }
            a
        }
        fn union(p: &mut [usize], a: usize, b: usize) {
            let (ra, rb) = (find(p, a), find(p, b));
            p[ra] = rb;
        }
        for (i, street) in self.streets[0].iter().enumerate() {
            for k in 1..ny {
                if street.segments[k] == SegmentState::Open {
                    union(&mut parent, node(i, k - 1), node(i, k));
                }
            }
        }
        for (j, street) in self.streets[1].iter().enumerate() {
            for k in 1..nx {
                if street.segments[k] == SegmentState::Open {
                    union(&mut parent, node(k - 1, j), node(k, j));
                }
            }
        }
        let root = find(&mut parent, 0);
        (0..nx * ny).all(|a| find(&mut parent, a) == root)
    }

    /// Draws the street plan for `seed` and solves the width offset for 77.5 % coverage.
    pub fn generate(seed: u64) -> Result<CityLayout> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let counts = [rng.random_range(STREETS_PER_AXIS), rng.random_range(STREETS_PER_AXIS)];
        let mut streets: [Vec<Street>; 2] = [Vec::new(), Vec::new()];
        for axis in 0..2 {
            let pitch = CITY_SIZE / counts[axis] as f64;
            for k in 0..counts[axis] {
                let jitter = rng.random_range(-CENTRE_JITTER..CENTRE_JITTER) * pitch;
                streets[axis].push(Street {
                    center: pitch * (k as f64 + 0.5) + jitter,
                    base_width: rng.random_range(BASE_WIDTH),
                    segments: vec![SegmentState::Open; counts[1 - axis] + 1],
                });
            }
        }
        let splits = (0..(counts[0] + 1) * (counts[1] + 1)).map(|_| draw_split(&mut rng)).collect();
        let mut city = CityLayout { streets, splits, width_offset: 0.0 };

        let mut candidates: Vec<(usize, usize, usize)> = Vec::new();
        for axis in 0..2 {
            for i in 0..counts[axis] {
                for k in 0..=counts[1 - axis] {
                    candidates.push((axis, i, k));
                }
            }
        }
        candidates.shuffle(&mut rng);

        // Dead ends only between two junctions: a border segment already ends at a wall.
        let wanted_dead_ends = rng.random_range(DEAD_ENDS);
        let mut dead_ends = 0;
        for &(axis, i, k) in &candidates {
            if dead_ends == wanted_dead_ends {
                break;
            }
            let state = SegmentState::DeadEnd {
                open_at_low_end: rng.random_bool(0.5),
                open_fraction: rng.random_range(STUB_FRACTION),
            };
            if k == 0 || k == counts[1 - axis] {
                continue;
            }
            if city.try_set(axis, i, k, state) {
                dead_ends += 1;
            }
        }

        let wanted_blocks = rng.random_range(INTERIOR_BLOCKS);
        let mut blocks = 0;
        for &(axis, i, k) in &candidates {
            if blocks == wanted_blocks {
                break;
            }
            let interior = k != 0 && k != counts[1 - axis];
            if interior
                && city.streets[axis][i].segments[k] == SegmentState::Open
                && city.try_set(axis, i, k, SegmentState::Blocked)
            {
                blocks += 1;
            }
        }

        // Fill more segments until the drawn widths leave no more street than the
        // target; the width offset below then makes up the difference exactly.
        let total = CITY_SIZE * CITY_SIZE;
        let target = CITY_COVERAGE * total;
        for &(axis, i, k) in &candidates {
            if city.covered_area(0.0) >= target {
                break;
            }
            if city.streets[axis][i].segments[k] == SegmentState::Open {
                city.try_set(axis, i, k, SegmentState::Blocked);
            }
        }

        // Covered area falls as the streets widen: bisect the common width offset.
        let (mut narrow, mut wide) = (MIN_STREET_WIDTH - BASE_WIDTH.end, MAX_STREET_WIDTH - BASE_WIDTH.start);
        if city.covered_area(narrow) < target || city.covered_area(wide) > target {
            return Err(Error::Internal(format!(
                "paper-city seed {seed}: coverage {:.4}..{:.4} cannot reach {CITY_COVERAGE}",
                city.covered_area(wide) / total,
                city.covered_area(narrow) / total
            )));
        }
        for _ in 0..60 {
            let mid = 0.5 * (narrow + wide);
            if city.covered_area(mid) > target {
                narrow = mid;
            } else {
                wide = mid;
            }
        }
        city.width_offset = 0.5 * (narrow + wide);
        Ok(city)
    }

    /// Sets a segment's state if the junctions stay connected and the widest streets
    /// can still bring the coverage down to the target; returns whether it did.
    fn try_set(&mut self, axis: usize, i: usize, k: usize, state: SegmentState) -> bool {
        let before = self.streets[axis][i].segments[k];
        self.streets[axis][i].segments[k] = state;
        let widest = MAX_STREET_WIDTH - BASE_WIDTH.start;
        if self.junctions_connected() && self.covered_area(widest) <= CITY_COVERAGE * CITY_SIZE * CITY_SIZE {
            true
        } else {
            self.streets[axis][i].segments[k] = before;
            false
        }
    }

    /// Start pose: on an open street leaving the junction nearest the (0, 0) corner,
    /// heading away from it (east if that street is open, else north).
    fn start_pose(&self) -> Pose {
        let east_open = self.streets[1][0].segments[1] == SegmentState::Open;
        let [cx, cy] = self.junction(0, 0);
        if east_open {
            let edge = self.street_interval(0, 0, self.width_offset).1;
            Pose::new(edge + START_AFTER_JUNCTION, cy, 0.0)
        } else {
            let edge = self.street_interval(1, 0, self.width_offset).1;
            Pose::new(cx, edge + START_AFTER_JUNCTION, std::f64::consts::FRAC_PI_2)
        }
    }

    /// The world: bounds and one obstacle per building.
    pub fn world(&self) -> Result<World> {
        let obstacles = self
            .buildings(self.width_offset)
            .into_iter()
            .enumerate()
            .map(|(id, r)| {
                Obstacle::new(id as u64, Shape::aabb_rect(vec2(r.min[0], r.min[1]), vec2(r.max[0], r.max[1])))
            })
            .collect();
        World::new(Bounds::new(0.0, 0.0, CITY_SIZE, CITY_SIZE), obstacles)
    }
}

fn draw_split(rng: &mut ChaCha8Rng) -> BlockSplit {
    let along_x = rng.random_bool(0.5);
    let at = rng.random_range(0.3..0.7);
    let second_at = rng.random_range(0.3..0.7);
    let split_high_part = rng.random_bool(0.5);
    match rng.random_range(0..10) {
        0..=1 => BlockSplit::Whole,
        2..=4 => BlockSplit::Halves { along_x, at },
        5..=7 => BlockSplit::Thirds { along_x, at, second_at, split_high_part },
        _ => BlockSplit::Quarters { at_x: at, at_y: second_at },
    }
}

/// Divides `r` into touching, non-overlapping rectangles.
fn split_block(r: Rect, split: BlockSplit, out: &mut Vec<Rect>) {
    let cut = |r: Rect, along_x: bool, at: f64| -> (Rect, Rect) {
        let a = if along_x { 0 } else { 1 };
        let c = r.min[a] + at * (r.max[a] - r.min[a]);
        let (mut lo, mut hi) = (r, r);
        lo.max[a] = c;
        hi.min[a] = c;
        (lo, hi)
    };
    match split {
        BlockSplit::Whole => out.push(r),
        BlockSplit::Halves { along_x, at } => {
            let (a, b) = cut(r, along_x, at);
            out.extend([a, b]);
        }
        BlockSplit::Thirds { along_x, at, second_at, split_high_part } => {
            let (a, b) = cut(r, along_x, at);
            let (keep, part) = if split_high_part { (a, b) } else { (b, a) };
            let (c, d) = cut(part, !along_x, second_at);
            out.extend([keep, c, d]);
        }
        BlockSplit::Quarters { at_x, at_y } => {
            let (left, right) = cut(r, true, at_x);
            let (a, b) = cut(left, false, at_y);
            let (c, d) = cut(right, false, at_y);
            out.extend([a, b, c, d]);
        }
    }
}

/// The paper-city scenario for `seed` (paper section V): 300 x 300 m, 77.5 % of it
/// covered by buildings, streets 10-14 m wide with junctions the 2.5 x 5 m paper car
/// can turn in, dead ends, and blocks of different sizes so the prior path matters.
///
/// The start is on a street next to the junction nearest (0, 0), heading along
/// it; the goal (tolerance 3 m) is the junction nearest (300, 300), at least
/// 280 m away. The same seed always gives the same map (`ChaCha8Rng`).
///
/// # Errors
/// Only on an internal bug (the generator checks its own output).
pub fn paper_city(seed: u64) -> Result<Scenario> {
    let city = CityLayout::generate(seed)?;
    let world = city.world()?;
    let (nx, ny) = (city.streets[0].len(), city.streets[1].len());
    let [gx, gy] = city.junction(nx - 1, ny - 1);
    let task = Task { start: city.start_pose(), goal: GoalRegion::point(gx, gy, CITY_GOAL_TOLERANCE) };
    Scenario::new(format!("paper-city:seed={seed}"), world, Vehicle::paper_car(), task)
        .map_err(|e| Error::Internal(format!("paper-city seed {seed}: generated task is invalid: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::drive_arc;

    /// Is the street arm of junction (i, j) in direction `dir` (0 east, 1 north,
    /// 2 west, 3 south) open next to the junction?
    fn arm_open(city: &CityLayout, i: usize, j: usize, dir: usize) -> bool {
        // East/west arms are segments of east-west street j, indexed by x gaps.
        let (street, k, toward_high) = match dir {
            0 => (&city.streets[1][j], i + 1, true),
            1 => (&city.streets[0][i], j + 1, true),
            2 => (&city.streets[1][j], i, false),
            _ => (&city.streets[0][i], j, false),
        };
        match street.segments[k] {
            SegmentState::Open => true,
            SegmentState::Blocked => false,
            // A stub open at its low end touches the junction below/left of it.
            SegmentState::DeadEnd { open_at_low_end, .. } => open_at_low_end == toward_high,
        }
    }

    /// A 90 degree left turn at the vehicle's limits, from (0, 0) heading +x:
    /// steering ramps to the maximum at the steering-rate limit, holds, and ramps
    /// back, so it ends heading +y. Returns the poses every 5 cm (rear axle).
    fn limit_left_turn(car: &Vehicle) -> Vec<Pose> {
        let ds = 0.05;
        let steer_per_metre = car.max_steer_rate / car.speed;
        let heading_of =
            |steer_profile: &[f64]| -> f64 { steer_profile.iter().map(|d| d.tan() / car.wheelbase * ds).sum() };
        let mut ramp = vec![];
        let mut steer = 0.0f64;
        while steer < car.max_steer {
            steer = (steer + steer_per_metre * ds).min(car.max_steer);
            ramp.push(steer);
        }
        let ramp_heading = heading_of(&ramp);
        let hold_heading = std::f64::consts::FRAC_PI_2 - 2.0 * ramp_heading;
        assert!(hold_heading > 0.0);
        let hold_steps = (hold_heading / (car.max_curvature() * ds)).round() as usize;
        let mut profile = ramp.clone();
        profile.extend(std::iter::repeat_n(car.max_steer, hold_steps));
        profile.extend(ramp.iter().rev());
        let mut pose = Pose::new(0.0, 0.0, 0.0);
        let mut poses = vec![pose];
        for d in profile {
            pose = drive_arc(&pose, d.tan() / car.wheelbase, ds);
            poses.push(pose);
        }
        assert!((pose.theta - std::f64::consts::FRAC_PI_2).abs() < 0.01, "{pose:?}");
        poses
    }

    #[test]
    fn the_car_can_turn_left_and_right_at_every_junction() {
        let car = Vehicle::paper_car();
        let fp = car.footprint();
        let turn = limit_left_turn(&car);
        let end = *turn.last().unwrap();
        for seed in 0..6 {
            let city = CityLayout::generate(seed).unwrap();
            let world = city.world().unwrap();
            let (nx, ny) = (city.streets[0].len(), city.streets[1].len());
            let mut turns = 0;
            for i in 0..nx {
                for j in 0..ny {
                    let c = vec2(city.junction(i, j)[0], city.junction(i, j)[1]);
                    for from in 0..4 {
                        for side in [-1.0f64, 1.0] {
                            let heading_index = (from + 2) % 4;
                            let to = (heading_index as i32 + side as i32).rem_euclid(4) as usize;
                            if !arm_open(&city, i, j, from) || !arm_open(&city, i, j, to) {
                                continue;
                            }
                            // Local frame: x' along the entry heading, y' to the turn side.
                            // Enter on the entry centre line (y' = 0), start turning so the
                            // manoeuvre ends on the exit centre line (x' = 0), drive 3 m
                            // straight before and after.
                            let theta = heading_index as f64 * std::f64::consts::FRAC_PI_2;
                            let (fwd, lat) = (vec2(theta.cos(), theta.sin()), vec2(-theta.sin(), theta.cos()) * side);
                            let to_world = |p: &Pose| {
                                let q = c + fwd * (p.x - end.x) + lat * p.y;
                                Pose::new(q.x, q.y, theta + side * p.theta)
                            };
                            let mut poses: Vec<Pose> =
                                (0..=60).map(|k| to_world(&Pose::new(-3.0 + 0.05 * k as f64, 0.0, 0.0))).collect();
                            poses.extend(turn.iter().map(to_world));
                            poses.extend(
                                (0..=60).map(|k| to_world(&Pose::new(end.x, end.y + 0.05 * k as f64, end.theta))),
                            );
                            for p in &poses {
                                assert!(
                                    !world.collides(&fp, p),
                                    "seed {seed} junction ({i}, {j}) arm {from} -> arm {to} collides at {p:?}"
                                );
                            }
                            turns += 1;
                        }
                    }
                }
            }
            assert!(turns >= 2 * nx * ny, "seed {seed}: only {turns} turns checked");
        }
    }

    #[test]
    fn street_widths_stay_within_the_limits_and_coverage_is_solved() {
        for seed in 0..8 {
            let city = CityLayout::generate(seed).unwrap();
            for axis in 0..2 {
                for i in 0..city.streets[axis].len() {
                    let w = city.width(axis, i);
                    assert!((MIN_STREET_WIDTH..=MAX_STREET_WIDTH).contains(&w), "{w}");
                }
            }
            let cov = city.covered_area(city.width_offset) / (CITY_SIZE * CITY_SIZE);
            assert!((cov - CITY_COVERAGE).abs() < 1e-6, "seed {seed}: {cov}");
            assert!(city.junctions_connected());
        }
    }

    #[test]
    fn every_map_has_dead_ends_and_filled_segments() {
        for seed in 0..8 {
            let city = CityLayout::generate(seed).unwrap();
            let all = || city.streets.iter().flatten().flat_map(|s| s.segments.iter());
            assert!(all().filter(|s| matches!(s, SegmentState::DeadEnd { .. })).count() >= *DEAD_ENDS.start());
            let (nx, ny) = (city.streets[0].len(), city.streets[1].len());
            let interior_blocked = (0..2)
                .flat_map(|a| city.streets[a].iter().map(move |s| (a, s)))
                .flat_map(|(a, s)| {
                    let n = if a == 0 { ny } else { nx };
                    s.segments[1..n].iter()
                })
                .filter(|s| **s == SegmentState::Blocked)
                .count();
            assert!(interior_blocked >= *INTERIOR_BLOCKS.start(), "seed {seed}: a perfect grid");
        }
    }
}
