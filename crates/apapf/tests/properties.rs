//! Property tests over random worlds and tasks (proptest): the evaluator's metrics
//! do not depend on where the scenario is placed or how it is turned; a plan it calls
//! valid does not collide under an independent separating-axis check; shortcut
//! simplification never lengthens a path; the prior-path bank stays sorted and within
//! capacity under any mix of operations; one seed gives one APA-APF plan.
//!
//! Case counts are modest for CI (see docs/reliability.md); `PROPTEST_CASES=N` raises
//! them for a longer run. Not repeated here: bank insert-only order (tests/bank.rs),
//! fixed-seed determinism across thread counts (tests/apa_apf.rs, tests/rrt.rs).

use apapf::field::Weights;
use apapf::geometry::{polyline_length, vec2, Pose, Shape, Vec2};
use apapf::optimize::bank::PriorPathBank;
use apapf::optimize::ga::GaConfig;
use apapf::optimize::{evaluate, Metrics};
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::rollout::{rollout, RolloutConfig};
use apapf::planner::rrt::simplify_path;
use apapf::planner::{Planner, Termination};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{Bounds, Obstacle, World};
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn cases(default: u32) -> ProptestConfig {
    let n = std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default);
    ProptestConfig { cases: n, failure_persistence: None, ..ProptestConfig::default() }
}

/// A random obstacle in the band x in [25, 75] of a 100 x 60 box (start at x = 8,
/// goal at x = 92 stay free).
fn arb_shape() -> impl Strategy<Value = Shape> {
    prop_oneof![
        (25.0..75.0f64, 5.0..55.0f64, 1.0..6.0f64).prop_map(|(x, y, r)| Shape::Circle { center: [x, y], radius: r }),
        (25.0..75.0f64, 5.0..55.0f64, 1.0..12.0f64, 1.0..12.0f64, -3.2..3.2f64)
            .prop_map(|(x, y, w, h, a)| Shape::Rectangle { center: [x, y], size: [w, h], angle: a }),
    ]
}

fn arb_scenario() -> impl Strategy<Value = Scenario> {
    (proptest::collection::vec(arb_shape(), 0..6), 15.0..45.0f64, 15.0..45.0f64, -0.5..0.5f64).prop_filter_map(
        "start or goal blocked",
        |(shapes, sy, gy, theta)| {
            let obstacles = shapes.into_iter().enumerate().map(|(i, s)| Obstacle::new(i as u64 + 1, s)).collect();
            let world = World::new(Bounds::new(0.0, 0.0, 100.0, 60.0), obstacles).ok()?;
            let task = Task { start: Pose::new(8.0, sy, theta), goal: GoalRegion::point(92.0, gy, 3.0) };
            Scenario::new("random", world, Vehicle::paper_car(), task).ok()
        },
    )
}

// ---------------------------------------------------------------------------
// Rigid motions of a whole scenario.

#[derive(Clone, Copy, Debug)]
struct Motion {
    angle: f64,
    shift: Vec2,
}

impl Motion {
    fn point(&self, p: Vec2) -> Vec2 {
        let (s, c) = self.angle.sin_cos();
        vec2(c * p.x - s * p.y, s * p.x + c * p.y) + self.shift
    }
    fn arr(&self, p: [f64; 2]) -> [f64; 2] {
        let q = self.point(vec2(p[0], p[1]));
        [q.x, q.y]
    }
    fn pose(&self, p: &Pose) -> Pose {
        let q = self.point(p.position());
        Pose::new(q.x, q.y, p.theta + self.angle)
    }
    fn shape(&self, s: &Shape) -> Shape {
        match s {
            Shape::Circle { center, radius } => Shape::Circle { center: self.arr(*center), radius: *radius },
            Shape::Rectangle { center, size, angle } => {
                Shape::Rectangle { center: self.arr(*center), size: *size, angle: angle + self.angle }
            }
            Shape::Polygon { points } => Shape::Polygon { points: points.iter().map(|p| self.arr(*p)).collect() },
            Shape::Compound { parts } => Shape::Compound { parts: parts.iter().map(|p| self.shape(p)).collect() },
        }
    }
    /// The scenario moved; `bounds` replaces its bounds (the caller keeps them
    /// axis-aligned: a quarter turn, or bounds far enough away not to matter).
    fn scenario(&self, s: &Scenario, bounds: Bounds) -> Scenario {
        let obstacles =
            s.world.obstacles().iter().map(|o| Obstacle { id: o.id, shape: self.shape(&o.shape) }).collect();
        let g = &s.problem.task.goal;
        let gp = self.point(g.position());
        let goal = GoalRegion { x: gp.x, y: gp.y, heading: g.heading.map(|h| h + self.angle), ..g.clone() };
        let task = Task { start: self.pose(&s.problem.task.start), goal };
        Scenario::new(&s.name, World::new(bounds, obstacles).unwrap(), s.problem.vehicle.clone(), task).unwrap()
    }
}

fn moved_bounds(m: &Motion, b: &Bounds) -> Bounds {
    let c = [m.point(vec2(b.min[0], b.min[1])), m.point(vec2(b.max[0], b.max[1]))];
    Bounds::new(c[0].x.min(c[1].x), c[0].y.min(c[1].y), c[0].x.max(c[1].x), c[0].y.max(c[1].y))
}

/// Metrics agree within floating error; a boolean is only compared when the value it
/// thresholds is not within rounding of the threshold.
fn assert_same_metrics(a: &Metrics, b: &Metrics, s: &Scenario, last: &Pose) -> Result<(), TestCaseError> {
    let close = |x: f64, y: f64, what: &str| -> Result<(), TestCaseError> {
        let tol = 1e-6 * (1.0 + x.abs().max(y.abs()));
        prop_assert!((x - y).abs() <= tol || (x.is_nan() && y.is_nan()), "{what}: {x} vs {y}");
        Ok(())
    };
    close(a.length, b.length, "length")?;
    close(a.min_clearance, b.min_clearance, "min_clearance")?;
    close(a.mean_clearance, b.mean_clearance, "mean_clearance")?;
    close(a.smoothness, b.smoothness, "smoothness")?;
    close(a.max_curvature, b.max_curvature, "max_curvature")?;
    close(a.safety, b.safety, "safety")?;
    close(a.cost, b.cost, "cost")?;
    if a.min_clearance.abs() > 1e-6 {
        prop_assert_eq!(a.collision_free, b.collision_free);
    }
    let to_goal = (last.position() - s.problem.task.goal.position()).length();
    if (to_goal - s.problem.task.goal.tolerance).abs() > 1e-6 {
        prop_assert_eq!(a.reaches_goal, b.reaches_goal);
    }
    if (a.max_curvature - 1.01 * s.problem.vehicle.max_curvature()).abs() > 1e-6 * (1.0 + a.max_curvature) {
        prop_assert_eq!(a.drivable, b.drivable);
    }
    Ok(())
}

/// A plan to score: a naive-APF rollout with random weights (reaches, collides or is
/// caught), so valid and invalid plans both occur.
fn rollout_plan(s: &Scenario, attractive: f64, repulsive: f64) -> Vec<Pose> {
    let n = s.world.obstacles().len();
    let config = RolloutConfig { max_steps: Some(400), ..RolloutConfig::default() };
    rollout(s, &Weights::uniform(attractive, 0.0, repulsive, n), None, &config).poses
}

// ---------------------------------------------------------------------------
// An independent collision check: separating axes for rectangles, closest point for
// circles, corners for the bounds. It shares no code with World.

fn rect_corners(center: Vec2, half: [f64; 2], angle: f64) -> [Vec2; 4] {
    let (s, c) = angle.sin_cos();
    let (u, v) = (vec2(c, s), vec2(-s, c));
    [
        center - u * half[0] - v * half[1],
        center + u * half[0] - v * half[1],
        center + u * half[0] + v * half[1],
        center - u * half[0] + v * half[1],
    ]
}

fn overlap_on_axis(a: &[Vec2; 4], b: &[Vec2; 4], axis: Vec2) -> bool {
    let proj = |r: &[Vec2; 4]| {
        r.iter().map(|p| p.dot(axis)).fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| (lo.min(x), hi.max(x)))
    };
    let (a0, a1) = proj(a);
    let (b0, b1) = proj(b);
    a0 <= b1 && b0 <= a1
}

fn rects_overlap(a: &[Vec2; 4], b: &[Vec2; 4]) -> bool {
    [a[1] - a[0], a[3] - a[0], b[1] - b[0], b[3] - b[0]].iter().all(|e| overlap_on_axis(a, b, vec2(-e.y, e.x)))
}

fn rect_circle_overlap(r: &[Vec2; 4], center: Vec2, radius: f64) -> bool {
    // Closest point of the rectangle to the centre, in the rectangle's own frame.
    let o = r[0];
    let (u, v) = (r[1] - r[0], r[3] - r[0]);
    let d = center - o;
    let su = (d.dot(u) / u.length_squared()).clamp(0.0, 1.0);
    let sv = (d.dot(v) / v.length_squared()).clamp(0.0, 1.0);
    (o + u * su + v * sv - center).length() <= radius
}

fn independent_collides(s: &Scenario, pose: &Pose) -> bool {
    let v = &s.problem.vehicle;
    let heading = vec2(pose.theta.cos(), pose.theta.sin());
    let center = pose.position() + heading * (0.5 * v.length - v.rear_overhang);
    let car = rect_corners(center, [0.5 * v.length, 0.5 * v.width], pose.theta);
    let b = s.world.bounds();
    if car.iter().any(|p| p.x <= b.min[0] || p.x >= b.max[0] || p.y <= b.min[1] || p.y >= b.max[1]) {
        return true;
    }
    s.world.obstacles().iter().any(|o| match &o.shape {
        Shape::Circle { center, radius } => rect_circle_overlap(&car, vec2(center[0], center[1]), *radius),
        Shape::Rectangle { center, size, angle } => {
            rects_overlap(&car, &rect_corners(vec2(center[0], center[1]), [0.5 * size[0], 0.5 * size[1]], *angle))
        }
        other => panic!("the independent check covers circles and rectangles only, got {other:?}"),
    })
}

/// Poses every `step` metres on the straight chords between plan poses. With
/// `turn`, the heading is interpolated too (within millimetres of the evaluator's arcs
/// for 0.5 m rollout steps); without, it stays the segment's first heading (the
/// evaluator's model of a polyline whose headings follow its segments).
fn densify(poses: &[Pose], step: f64, turn: bool) -> Vec<Pose> {
    let mut out = vec![poses[0]];
    for w in poses.windows(2) {
        let (a, b) = (w[0], w[1]);
        let n = (((b.position() - a.position()).length() / step).ceil() as usize).max(1);
        let dtheta = if turn { apapf::geometry::angle_diff(b.theta, a.theta) } else { 0.0 };
        for k in 1..=n {
            let t = k as f64 / n as f64;
            let p = a.position() + (b.position() - a.position()) * t;
            out.push(Pose::new(p.x, p.y, a.theta + dtheta * t));
        }
    }
    out
}

proptest! {
    #![proptest_config(cases(64))]

    /// Translation by any vector and rotation by any angle, with bounds far enough
    /// away (2 km) that they never set the clearance (capped at 20 m).
    #[test]
    fn metrics_are_invariant_under_rotation_and_translation(
        s in arb_scenario(), angle in -3.2..3.2f64, dx in -1e4..1e4f64, dy in -1e4..1e4f64,
        attractive in 0.5..5.0f64, repulsive in 1.0..60.0f64,
    ) {
        let far = Motion { angle: 0.0, shift: vec2(0.0, 0.0) }.scenario(&s, Bounds::new(-1000.0, -1000.0, 1100.0, 1060.0));
        let poses = rollout_plan(&far, attractive, repulsive);
        prop_assume!(poses.len() >= 2);
        let m = Motion { angle, shift: vec2(dx, dy) };
        let moved = m.scenario(&far, moved_bounds(&Motion { angle: 0.0, shift: m.shift }, &Bounds::new(-2000.0, -2000.0, 2100.0, 2060.0)));
        let moved_poses: Vec<Pose> = poses.iter().map(|p| m.pose(p)).collect();
        assert_same_metrics(&evaluate(&far, &poses), &evaluate(&moved, &moved_poses), &far, poses.last().unwrap())?;
    }

    /// Quarter turns keep the bounds axis-aligned: the whole scenario, bounds
    /// included, is moved, so the bounds' clearance is checked too.
    #[test]
    fn metrics_are_invariant_under_quarter_turns_of_the_whole_scenario(
        s in arb_scenario(), quarter in 0u8..4, dx in -1e4..1e4f64, dy in -1e4..1e4f64,
        attractive in 0.5..5.0f64, repulsive in 1.0..60.0f64,
    ) {
        let poses = rollout_plan(&s, attractive, repulsive);
        prop_assume!(poses.len() >= 2);
        let m = Motion { angle: quarter as f64 * std::f64::consts::FRAC_PI_2, shift: vec2(dx, dy) };
        let moved = m.scenario(&s, moved_bounds(&m, s.world.bounds()));
        let moved_poses: Vec<Pose> = poses.iter().map(|p| m.pose(p)).collect();
        assert_same_metrics(&evaluate(&s, &poses), &evaluate(&moved, &moved_poses), &s, poses.last().unwrap())?;
    }

    /// A plan the evaluator calls valid overlaps nothing at any pose 5 cm apart under
    /// an independent check, however close it passes (the evaluator's swept check
    /// covers the motion between its 0.5 m samples; before it, this held only above
    /// ~0.3 m clearance: a plan at 0.108 m grazed an obstacle, see docs/reliability.md);
    /// a plan with an input pose that overlaps something is never collision-free.
    #[test]
    fn a_valid_plan_is_collision_free_under_an_independent_check(
        s in arb_scenario(), attractive in 0.5..5.0f64, repulsive in 1.0..60.0f64,
        wobble in proptest::collection::vec((-8.0..8.0f64, -0.6..0.6f64), 3..12),
    ) {
        let poses = rollout_plan(&s, attractive, repulsive);
        prop_assume!(poses.len() >= 2);
        let m = evaluate(&s, &poses);
        if m.is_valid() {
            for p in densify(&poses, 0.05, true) {
                prop_assert!(!independent_collides(&s, &p), "valid plan overlaps at {p:?} (min clearance {})", m.min_clearance);
            }
        }
        // A hand-drawn wobbly polyline: often colliding, sometimes not. Its input
        // poses have arbitrary headings (checked exactly at the poses); the densified
        // check uses headings along the segments, as the evaluator's polyline model.
        let n = wobble.len();
        let points: Vec<Vec2> = wobble.iter().enumerate().map(|(i, (dy, _))| {
            let t = i as f64 / (n - 1) as f64;
            let start = s.problem.task.start.position();
            let goal = s.problem.task.goal.position();
            start + (goal - start) * t + vec2(0.0, if i == 0 { 0.0 } else { *dy })
        }).collect();
        let odd: Vec<Pose> = points.iter().zip(&wobble).map(|(p, (_, th))| Pose::new(p.x, p.y, *th)).collect();
        if odd.iter().any(|p| independent_collides(&s, p)) {
            prop_assert!(!evaluate(&s, &odd).collision_free, "an input pose overlaps but the evaluator says collision-free");
        }
        let line: Vec<Pose> = points.iter().enumerate().map(|(i, p)| {
            let d = if i + 1 < n { points[i + 1] - *p } else { *p - points[i - 1] };
            Pose::new(p.x, p.y, d.y.atan2(d.x))
        }).collect();
        let lm = evaluate(&s, &line);
        if line.iter().any(|p| independent_collides(&s, p)) {
            prop_assert!(!lm.collision_free, "an input pose overlaps but the evaluator says collision-free");
        }
        if lm.collision_free {
            for p in densify(&line, 0.05, false) {
                prop_assert!(!independent_collides(&s, &p), "collision-free polyline overlaps at {p:?}");
            }
        }
    }

    #[test]
    fn simplification_never_lengthens_a_path_and_keeps_its_ends(
        s in arb_scenario(), ys in proptest::collection::vec(2.0..58.0f64, 0..15), radius in 0.0..2.0f64,
        attempts in 0usize..40, seed in any::<u64>(),
    ) {
        let n = ys.len() + 2;
        let mut points = vec![s.problem.task.start.position()];
        points.extend(ys.iter().enumerate().map(|(i, y)| vec2(8.0 + 84.0 * (i + 1) as f64 / (n - 1) as f64, *y)));
        points.push(s.problem.task.goal.position());
        let out = simplify_path(&s.world, &points, radius, attempts, &mut ChaCha8Rng::seed_from_u64(seed));
        prop_assert!(polyline_length(&out.points) <= polyline_length(&points) + 1e-9,
            "{} > {}", polyline_length(&out.points), polyline_length(&points));
        prop_assert_eq!(out.points.first(), points.first());
        prop_assert_eq!(out.points.last(), points.last());
        // Shortcuts are only kept when free: a free input stays free.
        let free = |pts: &[Vec2]| pts.windows(2).all(|w| !s.world.segment_collides(w[0], w[1], radius));
        if free(&points) {
            prop_assert!(free(&out.points));
        }
    }

    /// Any mix of inserts, removals and invalidations keeps the bank sorted by
    /// length, within capacity, with distinct ids, `shortest` first and selection
    /// probabilities that sum to 1.
    #[test]
    fn bank_invariants_hold_under_inserts_removals_and_invalidation(
        ops in proptest::collection::vec((0u8..4, -60.0..60.0f64, 0.0..100.0f64), 0..80), capacity in 1usize..16,
    ) {
        let (start, goal) = (vec2(0.0, 0.0), vec2(100.0, 0.0));
        let mut bank = PriorPathBank::with_capacity(start, goal, capacity).unwrap();
        for (op, h, x) in ops {
            match op {
                0 | 1 => { bank.insert(vec![start, vec2(x, h), goal]).unwrap(); }
                2 => { if let Some(p) = bank.paths().get((x as usize) % bank.len().max(1)) { let id = p.id; bank.remove(id); } }
                _ => { bank.invalidate(|pts| pts.iter().any(|p| (p.x - x).abs() < 5.0 && p.y > h)); }
            }
            prop_assert!(bank.len() <= capacity);
            for w in bank.paths().windows(2) {
                prop_assert!(w[0].length <= w[1].length);
            }
            for p in bank.paths() {
                prop_assert!((p.length - polyline_length(&p.points)).abs() < 1e-9);
            }
            let ids: std::collections::HashSet<_> = bank.paths().iter().map(|p| p.id).collect();
            prop_assert_eq!(ids.len(), bank.len());
            prop_assert_eq!(bank.shortest().map(|p| p.id), bank.paths().first().map(|p| p.id));
            if !bank.is_empty() {
                let total: f64 = bank.probabilities().iter().map(|(_, q)| q).sum();
                prop_assert!((total - 1.0).abs() < 1e-9, "probabilities sum to {total}");
            }
        }
    }
}

proptest! {
    #![proptest_config(cases(12))]

    /// Same seed, same scenario: the same plan bit for bit, and the same history.
    #[test]
    fn the_same_seed_gives_the_same_apa_apf_plan(s in arb_scenario(), seed in any::<u64>()) {
        let config = ApaApfConfig {
            ga: GaConfig { population: 6, elites: 1, ..GaConfig::default() },
            max_rrt_iterations: 3,
            ..ApaApfConfig::default()
        };
        let run = || {
            let mut p = ApaApf::new(&s, seed, config.clone()).unwrap();
            let status = p.solve(&Termination::Iterations(2));
            let plan = p.best().map(|b| b.poses.iter().map(|q| [q.x.to_bits(), q.y.to_bits(), q.theta.to_bits()]).collect::<Vec<_>>());
            let costs: Vec<u64> = p.history().iter().map(|r| r.best_cost.to_bits()).collect();
            (format!("{status:?}"), plan, costs)
        };
        prop_assert_eq!(run(), run());
    }
}
