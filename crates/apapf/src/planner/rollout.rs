//! One APF rollout (paper section II): from the start, compute the force, let the
//! transfer function pick the next drivable state, and repeat until the goal region,
//! a collision, a local minimum or the step limit.

use super::Status;
use crate::field::{DirectiveForce, FieldConfig, ForceField, Weights};
use crate::geometry::{Pose, Vec2};
use crate::problem::Problem;
use crate::scenario::Scenario;
use crate::vehicle::{TransferFunction, VehicleState, HEADING_RESYNC};
use crate::world::World;
use std::cell::RefCell;
use std::rc::Rc;

/// Cap of the default step limit, so a huge world or a tiny vehicle step cannot make
/// one rollout run (practically) forever; an explicit `max_steps` is not capped.
pub const MAX_ROLLOUT_STEPS: usize = 1_000_000;

/// Limits and local-minimum detection of a rollout.
#[derive(Clone, Debug, PartialEq)]
pub struct RolloutConfig {
    pub field: FieldConfig,
    /// Hard cap on steps; `None` = `3 * (prior path length + 50 m) / step`.
    pub max_steps: Option<usize>,
    /// Oscillation test: over the last `oscillation_window` metres travelled, no
    /// progress and a net displacement below `oscillation_ratio` of it mean the
    /// vehicle circles or oscillates in place.
    pub oscillation_window: f64,
    pub oscillation_ratio: f64,
    /// Stall test: no progress (toward the goal, or along the prior path) of at
    /// least 0.5 m within the last `stall_window` metres travelled.
    pub stall_window: f64,
}

impl Default for RolloutConfig {
    fn default() -> Self {
        RolloutConfig {
            field: FieldConfig::default(),
            max_steps: None,
            oscillation_window: 30.0,
            oscillation_ratio: 0.2,
            stall_window: 60.0,
        }
    }
}

impl RolloutConfig {
    /// The defaults with every length scaled to `vehicle` ([`FieldConfig::for_vehicle`]);
    /// the paper car gets the defaults.
    pub fn for_vehicle(vehicle: &crate::vehicle::Vehicle) -> Self {
        let field = FieldConfig::for_vehicle(vehicle);
        let k = field.length_scale;
        let d = RolloutConfig::default();
        RolloutConfig { field, oscillation_window: d.oscillation_window * k, stall_window: d.stall_window * k, ..d }
    }
}

/// Result of one rollout: the poses driven (all collision-free) and why it ended.
#[derive(Clone, Debug, PartialEq)]
pub struct Rollout {
    pub poses: Vec<Pose>,
    pub status: Status,
    /// Smallest footprint clearance seen along the poses (capped at the cutoff).
    pub min_clearance: f64,
    /// The footprint clearance at each pose as the field measured it: exact below the
    /// field's cutoff (`config.field.cutoff`), the cutoff where nothing is nearer, NaN
    /// for the poses of a prefix. The evaluator takes them instead of measuring again
    /// ([`crate::optimize::KnownClearances`]).
    pub clearances: Vec<f64>,
    /// Number of footprint queries made (each is one collision/clearance check).
    pub checks: u64,
}

/// Arc-length position of the point of `path` nearest to `p` (the first segment
/// wins a tie): the reference [`Progress::arc_position`] must agree with.
#[cfg(test)]
fn arc_position(path: &[Vec2], cum: &[f64], p: Vec2) -> f64 {
    let mut best = (f64::INFINITY, 0.0);
    for i in 0..path.len().saturating_sub(1) {
        let (d, q) = crate::geometry::point_segment_distance(p, path[i], path[i + 1]);
        if d < best.0 {
            best = (d, cum[i] + (q - path[i]).length());
        }
    }
    best.1
}

/// The progress reference of a rollout (a polyline) and the arc position of the
/// point of it nearest to the car, found incrementally along the rollout.
///
/// The distance to a segment is 1-Lipschitz in the point, so after a step of length
/// `delta` the distance to segment `i` is at least its last computed value less
/// `delta`. Each segment keeps that lower bound; only segments whose bound does not
/// exceed the distance to the last nearest segment are measured again. A segment
/// that is skipped is strictly farther than that one, so the result is the full
/// scan's (nearest segment, first of equals), bit for bit; a margin of 1e-9
/// (relative to the coordinates) covers the rounding of the distances.
struct Progress {
    path: Vec<Vec2>,
    cum: Vec<f64>,
    /// Lower bound on the distance from `last` to each segment.
    lower: Vec<f64>,
    last: Vec2,
    nearest: usize,
    margin: f64,
}

impl Progress {
    fn new(path: Vec<Vec2>) -> Self {
        let mut cum = Vec::with_capacity(path.len());
        cum.push(0.0);
        for w in path.windows(2) {
            cum.push(cum.last().copied().unwrap_or(0.0) + (w[1] - w[0]).length());
        }
        let scale = path.iter().fold(0.0f64, |m, p| m.max(p.abs().max_element()));
        let segments = path.len().saturating_sub(1);
        Progress {
            path,
            cum,
            lower: vec![f64::NEG_INFINITY; segments],
            last: Vec2::ZERO,
            nearest: 0,
            margin: 1e-9 * (1.0 + scale),
        }
    }

    fn length(&self) -> f64 {
        self.cum.last().copied().unwrap_or(0.0)
    }

    /// The arc position of the point of the path nearest to `p`.
    fn arc_position(&mut self, p: Vec2) -> f64 {
        let n = self.lower.len();
        if n == 0 {
            return 0.0;
        }
        let moved = (p - self.last).length();
        let slack = if moved.is_finite() && p.is_finite() {
            moved + self.margin * (1.0 + p.abs().max_element())
        } else {
            f64::INFINITY
        };
        self.last = p;
        let measure = |i: usize| crate::geometry::point_segment_distance(p, self.path[i], self.path[i + 1]);
        let j = self.nearest;
        let (dj, qj) = measure(j);
        let threshold = dj;
        let mut best = (f64::INFINITY, 0.0, 0usize);
        for i in 0..n {
            let (d, q) = if i == j {
                (dj, qj)
            } else {
                let bound = self.lower[i] - slack;
                // NaN bounds (non-finite points) are measured.
                if bound > threshold {
                    self.lower[i] = bound;
                    continue;
                }
                measure(i)
            };
            self.lower[i] = d;
            if d < best.0 {
                best = (d, self.cum[i] + (q - self.path[i]).length(), i);
            }
        }
        self.nearest = best.2;
        best.1
    }
}

/// Directive forces of the prior paths this thread rolled out on last, most recent
/// first: a GA generation rolls hundreds of individuals out on the paths of its bank,
/// and the subdivided pieces and their grid are the same every time. As many as a
/// bank of the paper's capacity holds ([`crate::optimize::bank::DEFAULT_CAPACITY`]),
/// and some to spare (a path replaced in the bank is forgotten here in time); a
/// few tens of kilobytes each for a city-sized path.
const DIRECTIVE_MEMO: usize = 128;

type DirectiveMemo = Vec<(Vec<Vec2>, u64, Rc<DirectiveForce>)>;

thread_local! {
    static DIRECTIVES: RefCell<DirectiveMemo> = const { RefCell::new(Vec::new()) };
}

/// [`DirectiveForce::subdivided`] of `path`, built once per path (and piece length)
/// among the [`DIRECTIVE_MEMO`] this thread used last. A pure function of its
/// arguments (the paths are compared vertex by vertex, bit for bit), so the memo
/// changes no rollout.
fn directive_of(path: &[Vec2], max_segment: f64) -> Option<Rc<DirectiveForce>> {
    let key = max_segment.to_bits();
    let same = |p: &[Vec2]| {
        p.len() == path.len()
            && p.iter().zip(path).all(|(a, b)| a.x.to_bits() == b.x.to_bits() && a.y.to_bits() == b.y.to_bits())
    };
    DIRECTIVES.with(|memo| {
        let mut memo = memo.borrow_mut();
        if let Some(i) = memo.iter().position(|(p, k, _)| *k == key && same(p)) {
            let hit = memo.remove(i);
            let force = hit.2.clone();
            memo.insert(0, hit);
            return Some(force);
        }
        let force = Rc::new(DirectiveForce::subdivided(path, max_segment)?);
        memo.truncate(DIRECTIVE_MEMO - 1);
        memo.insert(0, (path.to_vec(), key, force.clone()));
        Some(force)
    })
}

/// Rolls out the field for `scenario` with `weights` and an optional prior path
/// (`None`: naive APF, eq. 2; `Some`: APA-APF with the directive force, eq. 3-5).
pub fn rollout(scenario: &Scenario, weights: &Weights, prior: Option<&[Vec2]>, config: &RolloutConfig) -> Rollout {
    rollout_in(&scenario.world, &scenario.problem, scenario.problem.task.start, weights, prior, config)
}

/// As [`rollout`], in `world` (which may differ from the scenario's after updates)
/// and from `start`.
pub fn rollout_in(
    world: &World,
    problem: &Problem,
    start: Pose,
    weights: &Weights,
    prior: Option<&[Vec2]>,
    config: &RolloutConfig,
) -> Rollout {
    rollout_after(world, problem, &[start], 0.0, weights, prior, config)
}

/// Continues a plan: the vehicle has driven `prefix` (non-empty; its last pose is
/// where the rollout starts, with steering angle `steer`) and the field takes over
/// from there. The returned poses start with `prefix`; local-minimum detection and
/// the step limit count from the end of the prefix. Reactive replanning uses it to
/// keep the part of the old plan that a new obstacle cannot have changed.
pub fn rollout_after(
    world: &World,
    problem: &Problem,
    prefix: &[Pose],
    steer: f64,
    weights: &Weights,
    prior: Option<&[Vec2]>,
    config: &RolloutConfig,
) -> Rollout {
    let Some(&start) = prefix.last() else {
        return Rollout {
            poses: Vec::new(),
            status: Status::InvalidStart,
            min_clearance: f64::NEG_INFINITY,
            clearances: Vec::new(),
            checks: 0,
        };
    };
    let offset = prefix.len() - 1;
    let vehicle = &problem.vehicle;
    let goal = &problem.task.goal;
    let directive = prior.and_then(|p| directive_of(p, config.field.directive_max_segment));
    let directive = directive.as_deref();
    let field = ForceField::new(world, vehicle.footprint(), goal.position(), weights, directive, config.field.clone());
    let tf = TransferFunction::new(vehicle);
    let step = vehicle.step_length();

    // Progress reference: the prior path, or the straight line start -> goal.
    let mut progress = Progress::new(match prior {
        Some(p) if p.len() >= 2 => p.to_vec(),
        _ => vec![start.position(), goal.position()],
    });
    let ref_len = progress.length();
    // Lengths of the tests below follow the field's length unit (1 m for the paper car).
    let unit = config.field.length_scale;
    let max_steps = config
        .max_steps
        .unwrap_or_else(|| ((3.0 * (ref_len + 50.0 * unit) / step).ceil() as usize).min(MAX_ROLLOUT_STEPS));
    let osc_n = ((config.oscillation_window / step).ceil() as usize).max(2);
    let stall_n = ((config.stall_window / step).ceil() as usize).max(2);

    let mut state = VehicleState { pose: start, steer: steer.clamp(-vehicle.max_steer, vehicle.max_steer) };
    let mut poses = Vec::with_capacity(offset + max_steps.min(100_000) + 1);
    poses.extend_from_slice(prefix);
    let mut clearances = Vec::with_capacity(poses.capacity());
    clearances.resize(offset, f64::NAN);
    let mut checks = 0u64;
    // The heading's unit vector travels with the state (see `TransferFunction::step_heading`).
    let mut heading = start.heading();
    // Moving obstacles repel from where they will be when the car gets there at its
    // cruise speed: pose i at i * dt, as `Plan::from_poses` times it.
    let dt = vehicle.dt;
    let (mut force, mut clearance) = field.force_heading(&start, heading);
    force += field.moving_repulsion(&start, offset as f64 * dt);
    checks += 1;
    clearances.push(clearance);
    let mut min_clearance = clearance;
    if clearance <= 0.0 || !start.is_finite() {
        return Rollout { poses, status: Status::InvalidStart, min_clearance, clearances, checks };
    }
    let mut best_goal = (start.position() - goal.position()).length();
    let mut best_arc = progress.arc_position(start.position());
    let mut last_progress_step = 0usize;

    for k in 1..=max_steps {
        if goal.contains(&state.pose) {
            return Rollout { poses, status: Status::Reached, min_clearance, clearances, checks };
        }
        let (next, next_heading) = tf.step_heading(&state, heading, force);
        let (f2, c2) = field.force_heading(&next.pose, next_heading);
        let f2 = f2 + field.moving_repulsion(&next.pose, (offset + k) as f64 * dt);
        checks += 1;
        if c2 <= 0.0 || !next.pose.is_finite() {
            // The field pulls backwards here: its equilibrium lies just ahead and a
            // constant-speed car cannot stop at it. That is the paper's local minimum
            // "where any further steps will cause a collision" (Fig. 8c). A field that
            // drives the car forward into the obstacle is a plain collision.
            let status = if force.dot(heading) < 0.0 {
                Status::LocalMinimum { x: state.pose.x, y: state.pose.y }
            } else {
                Status::Collision { x: next.pose.x, y: next.pose.y }
            };
            return Rollout { poses, status, min_clearance, clearances, checks };
        }
        state = next;
        // The carried heading drifts by a few ulp a step: take the pose's own again
        // now and then (`TransferFunction::step_heading`).
        heading = if k % HEADING_RESYNC == 0 { state.pose.heading() } else { next_heading };
        force = f2;
        clearance = c2;
        min_clearance = min_clearance.min(clearance);
        poses.push(state.pose);
        clearances.push(clearance);

        // Local-minimum detection.
        let p = state.pose.position();
        let dg = (p - goal.position()).length();
        let arc = progress.arc_position(p);
        if dg < best_goal - 0.5 * unit || arc > best_arc + 0.5 * unit {
            best_goal = best_goal.min(dg);
            best_arc = best_arc.max(arc);
            last_progress_step = k;
        }
        let stalled = k - last_progress_step >= stall_n;
        // Circling in place: little net displacement over the window *and* no
        // progress within it. A U-turn (a start facing away from the route) has the
        // first but soon makes progress along the prior path, so it is not cut short.
        let oscillating = k >= osc_n
            && k - last_progress_step >= osc_n
            && (p - poses[offset + k - osc_n].position()).length()
                < config.oscillation_ratio * config.oscillation_window;
        if stalled || oscillating {
            let from = offset + k.saturating_sub(osc_n);
            let m = poses[from..].iter().fold(Vec2::ZERO, |a, q| a + q.position()) / (poses.len() - from) as f64;
            return Rollout {
                poses,
                status: Status::LocalMinimum { x: m.x, y: m.y },
                min_clearance,
                clearances,
                checks,
            };
        }
    }
    let status = if goal.contains(&state.pose) { Status::Reached } else { Status::StepLimit };
    Rollout { poses, status, min_clearance, clearances, checks }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::builtin;
    use proptest::prelude::*;

    #[test]
    fn the_directive_memo_gives_each_path_its_own_force() {
        let paths: Vec<Vec<Vec2>> = (0..DIRECTIVE_MEMO + 3)
            .map(|k| vec![Vec2::new(0.0, 0.0), Vec2::new(30.0, k as f64), Vec2::new(60.0, 0.0)])
            .collect();
        // Twice round more paths than the memo holds, and with two piece lengths.
        for _ in 0..2 {
            for p in &paths {
                for max_segment in [5.0, 2.5] {
                    let memo = directive_of(p, max_segment).unwrap();
                    assert_eq!(*memo, DirectiveForce::subdivided(p, max_segment).unwrap());
                }
            }
        }
        // A path that differs in one bit of one vertex is another path.
        let mut q = paths[0].clone();
        q[1].x = f64::from_bits(q[1].x.to_bits() + 1);
        assert_eq!(*directive_of(&q, 5.0).unwrap(), DirectiveForce::subdivided(&q, 5.0).unwrap());
        assert!(directive_of(&[Vec2::new(1.0, 1.0)], 5.0).is_none());
        DIRECTIVES.with(|m| assert!(m.borrow().len() <= DIRECTIVE_MEMO));
    }

    proptest! {
        /// Walks of small and large steps (and jumps) near random polylines, some
        /// doubling back over themselves: the incremental arc position is the scan's.
        #[test]
        fn incremental_arc_position_is_the_scan(
            path in prop::collection::vec((-50i32..50, -50i32..50), 2..10),
            walk in prop::collection::vec((-8.0..8.0f64, -8.0..8.0f64, 0u8..10), 1..80),
            start in (-60.0..60.0f64, -60.0..60.0f64),
        ) {
            let path: Vec<Vec2> = path.into_iter().map(|(x, y)| Vec2::new(x as f64, y as f64)).collect();
            let mut cum = vec![0.0];
            for w in path.windows(2) {
                cum.push(cum.last().unwrap() + (w[1] - w[0]).length());
            }
            let mut progress = Progress::new(path.clone());
            let mut p = Vec2::new(start.0, start.1);
            for (dx, dy, kind) in walk {
                // Mostly half-metre steps, sometimes a jump, sometimes a lattice point (ties).
                p = match kind {
                    0 => Vec2::new(dx * 8.0, dy * 8.0),
                    1 => Vec2::new((dx * 4.0).round() * 0.5, (dy * 4.0).round() * 0.5),
                    _ => p + Vec2::new(dx, dy) / 16.0,
                };
                prop_assert_eq!(progress.arc_position(p), arc_position(&path, &cum, p), "at {:?}", p);
            }
        }
    }

    #[test]
    fn continuing_after_a_prefix_of_a_rollout_drives_the_same_plan() {
        let s = builtin::load("open").unwrap();
        let w = Weights::naive_default(s.world.obstacles().len());
        let cfg = RolloutConfig::default();
        let full = rollout(&s, &w, None, &cfg);
        assert!(full.status.is_success());
        let k = full.poses.len() / 3;
        // The steering angle at pose k, from the arc that led into it.
        let (a, b) = (full.poses[k - 1], full.poses[k]);
        let chord = b.position() - a.position();
        let alpha = crate::geometry::angle_diff(chord.y.atan2(chord.x), a.theta);
        let steer = (s.problem.vehicle.wheelbase * 2.0 * alpha.sin() / chord.length()).atan();
        let cont = rollout_after(&s.world, &s.problem, &full.poses[..=k], steer, &w, None, &cfg);
        assert_eq!(cont.status, full.status);
        assert_eq!(cont.poses.len(), full.poses.len());
        assert_eq!(&cont.poses[..=k], &full.poses[..=k], "the prefix is kept as it is");
        for (p, q) in cont.poses.iter().zip(&full.poses) {
            assert!((p.position() - q.position()).length() < 1e-6, "{p:?} vs {q:?}");
        }
        assert_eq!(rollout_after(&s.world, &s.problem, &[], 0.0, &w, None, &cfg).status, Status::InvalidStart);
    }
}
