//! The one evaluator: every plan, from any planner (ours or OMPL's), is scored here,
//! on the same resampling, with the same collision model (formulas in docs/metrics.md).
//!
//! Resampling: consecutive poses are joined by the circular arc that leaves pose i
//! along its heading and passes through pose i+1 (exact for our rollouts, a straight
//! segment for polylines whose headings follow their segments; a heading more than
//! 45 degrees off the chord is treated as a kink, i.e. a straight chord), and points
//! are taken every `spacing` metres along it.

use super::sweep::{asin_over, motions, sweep_contact, Motion, MotionPoint};
use crate::geometry::{angle_diff, Pose, Vec2};
use crate::problem::Problem;
use crate::scenario::Scenario;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Evaluator constants.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EvaluatorConfig {
    /// Resampling spacing (m); `None` = min(0.5 m, vehicle length / 10).
    pub spacing: Option<f64>,
    /// Clearance is measured up to this distance (m); farther counts as this.
    pub clearance_cap: f64,
    /// Safety term decay (1/m): safety = mean exp(-decay * clearance) (CommonRoad uses 0.2).
    pub safety_decay: f64,
}

impl Default for EvaluatorConfig {
    fn default() -> Self {
        EvaluatorConfig { spacing: None, clearance_cap: 20.0, safety_decay: 0.2 }
    }
}

/// Metrics of one plan (keys as in plan.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Path length (m), along the arcs.
    pub length: f64,
    /// Smallest footprint clearance (m); negative means penetration.
    pub min_clearance: f64,
    /// Mean footprint clearance over the resampled poses (m), capped per pose.
    pub mean_clearance: f64,
    /// OMPL's smoothness: sum over resampled triples of (2 (pi - angle) / (a + b))^2.
    pub smoothness: f64,
    /// Largest Menger curvature over resampled triples (1/m).
    pub max_curvature: f64,
    /// Whether `max_curvature <= tan(max_steer) / wheelbase` (1 % tolerance).
    pub drivable: bool,
    /// Mean of exp(-decay * max(clearance, 0)) over resampled poses, in (0, 1].
    pub safety: f64,
    /// The problem's [`crate::problem::Objective`] of `objectives`:
    /// w_L * length / straight-line distance + w_S * safety + w_M * smoothness_term.
    pub cost: f64,
    /// The three objectives the cost adds up (paper section IV): length term,
    /// safety term, smoothness term (mean squared curvature / max curvature^2).
    pub objectives: [f64; 3],
    /// No pose of the resampled plan overlaps an obstacle or leaves the bounds.
    pub collision_free: bool,
    /// Whether the last pose is inside the goal region.
    pub reaches_goal: bool,
    /// The one definition of a valid plan: collision-free (swept), inside the bounds,
    /// in the goal region and drivable. Only valid plans are `reached`.
    pub valid: bool,
    /// Where the plan first touches an obstacle or the bounds, if it does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision_at: Option<[f64; 2]>,
    /// Where the plan first bends tighter than the vehicle can steer, if it does.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub not_drivable_at: Option<[f64; 2]>,
    /// Direction changes (forward <-> reverse) along the plan; curvature and
    /// smoothness are measured within each direction, not across a cusp.
    #[serde(default)]
    pub cusps: usize,
}

impl Metrics {
    /// See [`Metrics::valid`]; the validity checker ([`crate::problem::validity`])
    /// turns the reasons into a status.
    pub fn is_valid(&self) -> bool {
        self.valid
    }
}

/// Most samples taken on one segment (a 500 km segment at 0.5 m); longer segments
/// are sampled more coarsely.
pub const MAX_SAMPLES_PER_SEGMENT: f64 = 1e6;

/// Resamples `poses` along their joining arcs every `spacing` metres (first and
/// last pose kept). Returns the resampled poses and the total arc length.
pub fn resample(poses: &[Pose], spacing: f64) -> (Vec<Pose>, f64) {
    let (out, _, total) = resample_motion(poses, &motions(poses), spacing);
    (out, total)
}

/// [`resample`] on the plan's motion (`sweep::motions(poses)`), also returning where
/// each resampled pose lies on it.
fn resample_motion(poses: &[Pose], motion: &[Motion], spacing: f64) -> (Vec<Pose>, Vec<MotionPoint>, f64) {
    // About one sample per input pose when the poses are a spacing apart (a rollout's
    // are): sized once instead of grown by doubling.
    let mut out = Vec::with_capacity(poses.len() + 2);
    let mut at = Vec::with_capacity(poses.len() + 2);
    if poses.is_empty() {
        return (out, at, 0.0);
    }
    out.push(poses[0]);
    at.push((0, 0.0));
    let mut total = 0.0;
    let mut carry = 0.0; // distance along the path since the last emitted sample
    for (k, m) in motion.iter().enumerate() {
        let Motion::Arc { len, .. } = *m else {
            continue;
        };
        if !len.is_finite() {
            // Coordinates so large the chord overflows: nothing to sample (such a plan
            // leaves any world's bounds and is reported colliding).
            total += len;
            continue;
        }
        // At most MAX_SAMPLES_PER_SEGMENT samples on one segment, so a hostile
        // 1e300 m segment cannot loop or allocate without bound.
        let spacing =
            if len > spacing * MAX_SAMPLES_PER_SEGMENT { spacing.max(len / MAX_SAMPLES_PER_SEGMENT) } else { spacing };
        let mut u = (spacing - carry).max(0.0);
        while u < len - 1e-9 {
            let p = m.pose_at(u);
            // A sample a rounding error away from the previous one would make a
            // near-degenerate triple and a false curvature spike.
            if (p.position() - out.last().expect("non-empty").position()).length_squared() > 1e-12 {
                out.push(p);
                at.push((k, u));
            }
            u += spacing;
        }
        carry = len - (u - spacing);
        total += len;
    }
    // The last pose ends the resampling; a sample closer to it than half the spacing
    // is replaced by it rather than kept beside it (same reason as above).
    let last = *poses.last().expect("non-empty");
    let gap = (out.last().expect("non-empty").position() - last.position()).length();
    if out.len() > 1 && gap < 0.5 * spacing {
        out.pop();
        at.pop();
    }
    if out.is_empty() || (out.last().expect("non-empty").position() - last.position()).length() > 1e-12 {
        out.push(last);
        at.push(motion.len().checked_sub(1).map_or((0, 0.0), |k| (k, motion[k].extent())));
    }
    (out, at, total)
}

fn squared_distance(a: &Pose, b: &Pose) -> f64 {
    (a.position() - b.position()).length_squared()
}

/// A lower bound on the (capped) clearance at `p`, from the clearance `c_q` computed
/// at a nearby pose `q`: moving the footprint from `q` to `p` moves none of its points
/// farther than `|p - q| + |theta_p - theta_q| * reach` (`reach` = farthest footprint
/// point from the pose's reference point), and signed distance, bounds distance and
/// the cap all change by at most that much. The tolerance covers the queries'
/// rounding (parry's GJK converges to ~1e-7 relative), so a pose whose bound exceeds
/// the running minimum is provably not the minimum and need not be queried.
fn clearance_lower_bound(q: &Pose, c_q: f64, p: &Pose, reach: f64) -> f64 {
    if !(p.is_finite() && q.is_finite() && c_q.is_finite()) {
        return f64::NEG_INFINITY;
    }
    let motion = squared_distance(q, p).sqrt() + angle_diff(p.theta, q.theta).abs() * reach;
    let tolerance = 1e-4 + 1e-5 * c_q.abs();
    c_q - motion - tolerance
}

/// Scores `poses` in the scenario's own world.
pub fn evaluate(scenario: &Scenario, poses: &[Pose]) -> Metrics {
    evaluate_in(&scenario.world, &scenario.problem, poses, &EvaluatorConfig::default())
}

/// Scores `poses` for `problem` in `world` (e.g. after obstacles were added) with `config`.
pub fn evaluate_in(world: &World, problem: &Problem, poses: &[Pose], config: &EvaluatorConfig) -> Metrics {
    evaluate_known(world, problem, poses, None, config)
}

/// Footprint clearances a caller already measured at the input poses (a rollout
/// measures one per step): `values[i]` is the clearance at `poses[i]` where it is
/// below `below` (exact, the value [`World::clearance`] returns), and unknown where
/// it is not (`NaN` or at least `below`).
#[derive(Clone, Copy, Debug)]
pub struct KnownClearances<'a> {
    pub values: &'a [f64],
    pub below: f64,
}

impl KnownClearances<'_> {
    #[inline]
    fn get(&self, i: usize) -> Option<f64> {
        self.values.get(i).copied().filter(|&c| c < self.below)
    }
}

/// A resampled pose this close (in the footprint-motion bound of
/// [`clearance_lower_bound`], m) to an input pose of known clearance takes that
/// clearance instead of a query; its error is at most this much.
pub const KNOWN_CLEARANCE_MATCH: f64 = 1e-9;

/// As [`evaluate_in`], taking the clearances `known` at the input poses instead of
/// measuring them again: a resampled pose that lies (within [`KNOWN_CLEARANCE_MATCH`])
/// on an input pose of known clearance is not queried, and input poses of known
/// clearance count for the minimum as they are. The metrics are [`evaluate_in`]'s
/// up to that tolerance (clearances within 1e-9 m).
pub fn evaluate_known(
    world: &World,
    problem: &Problem,
    poses: &[Pose],
    known: Option<KnownClearances>,
    config: &EvaluatorConfig,
) -> Metrics {
    let v = &problem.vehicle;
    let fp = v.footprint();
    let spacing = config.spacing.unwrap_or_else(|| 0.5f64.min(v.length / 10.0));
    let motion = motions(poses);
    let (rs, at, length) = resample_motion(poses, &motion, spacing);
    let cap = config.clearance_cap;

    let mut min_c = cap;
    let mut sum_c = 0.0;
    let mut safety = 0.0;
    let mut resampled_c = Vec::with_capacity(rs.len());
    // First contact in path order, from the resampled poses (every 0.5 m or finer).
    let mut contact: Option<Vec2> = None;
    let reach = (fp.offset.abs() + 0.5 * fp.length).hypot(0.5 * fp.width);
    let known = known.filter(|k| k.values.len() == poses.len() && k.below <= cap);
    let mut near = 0usize;
    for p in &rs {
        let mut c = None;
        if let Some(k) = &known {
            while near + 1 < poses.len() && squared_distance(&poses[near + 1], p) <= squared_distance(&poses[near], p) {
                near += 1;
            }
            let q = &poses[near];
            let moved = squared_distance(q, p).sqrt() + angle_diff(p.theta, q.theta).abs() * reach;
            if moved <= KNOWN_CLEARANCE_MATCH {
                c = k.get(near);
            }
        }
        let c = c.unwrap_or_else(|| world.clearance(&fp, p, cap));
        if c <= 0.0 && contact.is_none() {
            contact = Some(p.position());
        }
        min_c = min_c.min(c);
        sum_c += c;
        safety += (-config.safety_decay * c.max(0.0)).exp();
        resampled_c.push(c);
    }
    // The input poses count for the minimum too. Most lie within a fraction of the
    // spacing of a resampled pose whose clearance already proves they cannot lower it.
    let mut near = 0usize;
    for (i, p) in poses.iter().enumerate() {
        if let Some(c) = known.as_ref().and_then(|k| k.get(i)) {
            if c <= 0.0 && contact.is_none() {
                contact = Some(p.position());
            }
            min_c = min_c.min(c);
            continue;
        }
        while near + 1 < rs.len() && squared_distance(&rs[near + 1], p) <= squared_distance(&rs[near], p) {
            near += 1;
        }
        let bound = (near..(near + 2).min(rs.len()))
            .map(|j| clearance_lower_bound(&rs[j], resampled_c[j], p, reach))
            .fold(f64::NEG_INFINITY, f64::max);
        // NaN bounds (non-finite poses) are queried too.
        if bound.partial_cmp(&min_c) != Some(std::cmp::Ordering::Greater) {
            let c = world.clearance(&fp, p, cap);
            if c <= 0.0 && contact.is_none() {
                contact = Some(p.position());
            }
            min_c = min_c.min(c);
        }
    }
    let finite = poses.iter().all(|p| p.is_finite());
    if finite && min_c > 0.0 {
        // Between the sampled poses: the swept check (sweep.rs). It only lowers the
        // minimum when it finds a contact the samples missed.
        let mut points = at;
        let end = motion.len().checked_sub(1).map(|k| (k, motion[k].extent()));
        if let Some(end) = end.filter(|e| points.last() != Some(e)) {
            points.push(end);
            resampled_c.push(world.clearance(&fp, poses.last().expect("non-empty"), cap));
        }
        if let Some((c, i)) = sweep_contact(world, &fp, cap, &motion, &points, &resampled_c) {
            min_c = min_c.min(c);
            if c <= 0.0 && contact.is_none() {
                contact = rs.get(i).or(poses.last()).map(|p| p.position());
            }
        }
    }
    let n = rs.len().max(1) as f64;
    let collision_free = !poses.is_empty() && min_c > 0.0 && finite;

    let mut smoothness = 0.0;
    let mut max_k: f64 = 0.0;
    let mut sum_k2 = 0.0;
    let mut cusps = 0usize;
    let mut curvature_triples = 0usize;
    let kmax = v.max_curvature();
    let drivable_curvature = |k: f64| k <= kmax * 1.01 + 1e-9;
    let mut too_tight: Option<Vec2> = None;
    for t in rs.windows(3) {
        let (a, b, c) = (t[0].position(), t[1].position(), t[2].position());
        let la = (b - a).length();
        let lb = (c - b).length();
        if la < 1e-9 || lb < 1e-9 {
            continue;
        }
        if (b - a).dot(c - b) < 0.0 {
            // The motion reverses here (a cusp): no curvature to measure across it.
            cusps += 1;
            continue;
        }
        curvature_triples += 1;
        // OMPL PathGeometric::smoothness: pi minus the angle at b between (a - b) and
        // (c - b), i.e. the turn from (b - a) to (c - b); a small turn from its sine by
        // asin's series (more accurate than acos of a cosine near -1), else by acos.
        let (u, w) = (b - a, c - b);
        let cross = u.perp_dot(w);
        let inv_ab = 1.0 / (la * lb);
        let sin = cross.abs() * inv_ab;
        let turn = if sin <= 0.125 { sin * asin_over(sin) } else { (u.dot(w) * inv_ab).clamp(-1.0, 1.0).acos() };
        let k = 2.0 * turn / (la + lb);
        smoothness += k * k;
        // Menger curvature 4 area / (|ab| |bc| |ca|), the area from the same cross product.
        let ca = (a - c).length();
        let m = if la * lb * ca < 1e-18 { 0.0 } else { 2.0 * sin / ca };
        if !drivable_curvature(m) && too_tight.is_none() {
            too_tight = Some(b);
        }
        max_k = max_k.max(m);
        sum_k2 += m * m;
    }
    let drivable = drivable_curvature(max_k);
    let start = problem.task.start.position();
    let reference = (problem.task.goal.position() - start).length().max(1.0);
    let mean_k2 = if curvature_triples > 0 { sum_k2 / curvature_triples as f64 } else { 0.0 };
    let objectives = [length / reference, safety / n, mean_k2 / (kmax * kmax)];
    let cost = problem.objective.cost(&objectives);
    let reaches_goal = poses.last().map(|p| problem.task.goal.contains(p)).unwrap_or(false);
    // A plan off the finite coordinates has no meaningful place of contact; report its start.
    let collision_at = if collision_free {
        None
    } else {
        Some(contact.or_else(|| poses.first().map(|p| p.position())).unwrap_or_default())
    };
    Metrics {
        length,
        min_clearance: min_c,
        mean_clearance: sum_c / n,
        smoothness,
        max_curvature: max_k,
        drivable,
        safety: safety / n,
        cost,
        objectives,
        collision_free,
        reaches_goal,
        valid: collision_free && reaches_goal && drivable,
        collision_at: collision_at.map(|p| [p.x, p.y]),
        not_drivable_at: too_tight.filter(|_| !drivable).map(|p| [p.x, p.y]),
        cusps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::scenario::{GoalRegion, Task};
    use crate::vehicle::drive_arc;
    use crate::vehicle::Vehicle;
    use crate::world::{Bounds, Obstacle};

    fn scenario() -> Scenario {
        let w = World::new(
            Bounds::new(0.0, 0.0, 100.0, 100.0),
            vec![Obstacle::new(0, Shape::Rectangle { center: [50.0, 80.0], size: [20.0, 10.0], angle: 0.0 })],
        )
        .unwrap();
        Scenario::new(
            "t",
            w,
            Vehicle::paper_car(),
            Task { start: Pose::new(10.0, 50.0, 0.0), goal: GoalRegion::point(90.0, 50.0, 2.0) },
        )
        .unwrap()
    }

    /// The minimum over every resampled and every input pose, each queried.
    fn reference_min_clearance(s: &Scenario, poses: &[Pose], spacing: f64, cap: f64) -> f64 {
        let fp = s.problem.vehicle.footprint();
        let (rs, _) = resample(poses, spacing);
        rs.iter().chain(poses).map(|p| s.world.clearance(&fp, p, cap)).fold(cap, f64::min)
    }

    #[test]
    fn skipping_input_poses_keeps_the_exact_min_clearance() {
        use rand::{RngExt, SeedableRng};
        let s = scenario();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut skipped_any = false;
        for k in 0..60 {
            // Wandering plans near the obstacle (some touching it), with kinks and
            // random headings, evaluated at spacings that do and do not match the steps.
            let mut p =
                Pose::new(rng.random_range(20.0..80.0), rng.random_range(55.0..75.0), rng.random_range(-3.0..3.0));
            let mut poses = vec![p];
            let step = [0.5, 0.5, 2.0, 7.0][k % 4];
            for _ in 0..rng.random_range(2..80) {
                let kappa =
                    if rng.random_bool(0.1) { rng.random_range(-2.0..2.0) } else { rng.random_range(-0.2..0.2) };
                p = drive_arc(&p, kappa, step);
                if rng.random_bool(0.05) {
                    p.theta += rng.random_range(-1.5..1.5);
                }
                poses.push(p);
            }
            let spacing = [0.5, 0.37, 3.0][k % 3];
            let config = EvaluatorConfig { spacing: Some(spacing), ..Default::default() };
            let m = evaluate_in(&s.world, &s.problem, &poses, &config);
            let expected = reference_min_clearance(&s, &poses, spacing, config.clearance_cap);
            assert_eq!(m.min_clearance.to_bits(), expected.to_bits(), "plan {k}: {} vs {expected}", m.min_clearance);
            let (rs, _) = resample(&poses, spacing);
            let fp = s.problem.vehicle.footprint();
            let reach = (fp.offset.abs() + 0.5 * fp.length).hypot(0.5 * fp.width);
            skipped_any |= poses.iter().any(|p| {
                rs.iter().any(|q| clearance_lower_bound(q, s.world.clearance(&fp, q, 20.0), p, reach) > expected)
            });
        }
        assert!(skipped_any, "the test should exercise the skip");
    }

    #[test]
    fn clearance_lower_bound_holds() {
        use rand::{RngExt, SeedableRng};
        let s = scenario();
        let fp = s.problem.vehicle.footprint();
        let reach = (fp.offset.abs() + 0.5 * fp.length).hypot(0.5 * fp.width);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for _ in 0..2000 {
            let q = Pose::new(rng.random_range(5.0..95.0), rng.random_range(5.0..95.0), rng.random_range(-7.0..7.0));
            let p = Pose::new(
                q.x + rng.random_range(-1.0..1.0),
                q.y + rng.random_range(-1.0..1.0),
                q.theta + rng.random_range(-0.5..0.5),
            );
            let (cq, cp) = (s.world.clearance(&fp, &q, 20.0), s.world.clearance(&fp, &p, 20.0));
            assert!(clearance_lower_bound(&q, cq, &p, reach) <= cp, "{q:?} -> {p:?}: {cq} vs {cp}");
        }
    }

    #[test]
    fn smoothness_and_curvature_are_the_angle_forms() {
        // The reference: OMPL's angle by acos of the cosine, Menger's curvature from
        // the three side lengths and the cross product at a, over the same resampling.
        use rand::{RngExt, SeedableRng};
        let s = scenario();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for plan in 0..300 {
            let mut p = Pose::new(30.0, 30.0, rng.random_range(-3.0..3.0));
            let mut poses = vec![p];
            let step = [0.5, 0.2, 3.0][plan % 3];
            for _ in 0..rng.random_range(2..60) {
                let kappa =
                    if rng.random_bool(0.1) { rng.random_range(-3.0..3.0) } else { rng.random_range(-0.3..0.3) };
                p = drive_arc(&p, kappa, step);
                poses.push(p);
            }
            let (rs, _) = resample(&poses, 0.5);
            let (mut smooth, mut max_k) = (0.0, 0.0f64);
            for t in rs.windows(3) {
                let (a, b, c) = (t[0].position(), t[1].position(), t[2].position());
                let (la, lb) = ((b - a).length(), (c - b).length());
                if la < 1e-9 || lb < 1e-9 || (b - a).dot(c - b) < 0.0 {
                    continue;
                }
                let angle = ((a - b).dot(c - b) / (la * lb)).clamp(-1.0, 1.0).acos();
                smooth += (2.0 * (std::f64::consts::PI - angle) / (la + lb)).powi(2);
                let denom = la * lb * (a - c).length();
                max_k = max_k.max(if denom < 1e-18 { 0.0 } else { 2.0 * (b - a).perp_dot(c - a).abs() / denom });
            }
            let m = evaluate(&s, &poses);
            // acos near a cosine of -1 is good to ~1e-8 rad only: that is the reference's error.
            assert!(
                (m.smoothness - smooth).abs() <= 1e-7 * (1.0 + smooth),
                "plan {plan}: {} vs {smooth}",
                m.smoothness
            );
            assert!(
                (m.max_curvature - max_k).abs() <= 1e-12 * (1.0 + max_k),
                "plan {plan}: {} vs {max_k}",
                m.max_curvature
            );
        }
    }

    #[test]
    fn straight_line_metrics() {
        let s = scenario();
        let poses: Vec<Pose> = (0..=160).map(|i| Pose::new(10.0 + 0.5 * i as f64, 50.0, 0.0)).collect();
        let m = evaluate(&s, &poses);
        assert!((m.length - 80.0).abs() < 1e-9);
        assert!(m.smoothness.abs() < 1e-9, "a line is perfectly smooth");
        assert!(m.max_curvature < 1e-9 && m.drivable);
        assert!(m.collision_free && m.reaches_goal && m.is_valid());
        // Nearest is the right bound: front bumper at 90 + 4 = 94 m, bound at 100 m.
        assert!((m.min_clearance - 6.0).abs() < 1e-9, "{}", m.min_clearance);
        assert!((m.objectives[0] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn arc_curvature_is_exact_and_kinks_are_not_drivable() {
        let s = scenario();
        let r = 10.0;
        let mut p = Pose::new(30.0, 30.0, 0.0);
        let mut poses = vec![p];
        for _ in 0..60 {
            p = drive_arc(&p, 1.0 / r, 0.5);
            poses.push(p);
        }
        let m = evaluate(&s, &poses);
        assert!((m.max_curvature - 0.1).abs() < 1e-6, "{}", m.max_curvature);
        assert!(m.drivable);
        let kink = [
            Pose::new(20.0, 20.0, 0.0),
            Pose::new(40.0, 20.0, 0.0),
            Pose::new(40.0, 40.0, std::f64::consts::FRAC_PI_2),
        ];
        let m = evaluate(&s, &kink);
        assert!(!m.drivable, "a 90 degree corner: {}", m.max_curvature);
        assert!((m.length - 40.0).abs() < 1e-9);
    }

    #[test]
    fn collisions_are_flagged_not_costed() {
        let s = scenario();
        let poses: Vec<Pose> = (0..=100).map(|i| Pose::new(10.0 + 0.8 * i as f64, 80.0, 0.0)).collect();
        let m = evaluate(&s, &poses);
        assert!(!m.collision_free && !m.is_valid());
        assert!(m.cost.is_finite());
        assert!(m.min_clearance < 0.0);
    }

    #[test]
    fn regression_no_curvature_spike_when_samples_drift_onto_the_last_pose() {
        // Steps slightly shorter than the spacing drift the samples until one lands a
        // hair before the last pose; the bug reported a curvature of 3.25 1/m on a
        // drivable rollout (python test_random_worlds_plans_never_collide).
        let s = scenario();
        for n in 20..80 {
            let mut p = Pose::new(20.0, 30.0, 0.2);
            let mut poses = vec![p];
            for _ in 0..n {
                p = drive_arc(&p, 0.05, 0.49998585410457175);
                poses.push(p);
            }
            let m = evaluate(&s, &poses);
            assert!((m.max_curvature - 0.05).abs() < 1e-3, "n={n}: {}", m.max_curvature);
        }
    }

    #[test]
    fn a_reversing_manoeuvre_is_drivable_with_one_cusp() {
        // Forward along +x, then back along the same line with the heading kept +x.
        let s = scenario();
        let mut poses: Vec<Pose> = (0..=40).map(|i| Pose::new(20.0 + 0.5 * i as f64, 50.0, 0.0)).collect();
        poses.extend((1..=20).map(|i| Pose::new(40.0 - 0.5 * i as f64, 50.0, 0.0)));
        let m = evaluate(&s, &poses);
        assert_eq!(m.cusps, 1, "{m:?}");
        assert!(m.drivable && m.max_curvature < 1e-9, "{m:?}");
        assert!((m.length - 30.0).abs() < 1e-9);
        assert!(m.smoothness < 1e-9);
        // A forward-only plan has none.
        assert_eq!(evaluate(&s, &poses[..=40]).cusps, 0);
    }

    #[test]
    fn regression_a_plan_grazing_an_obstacle_between_samples_is_not_collision_free() {
        // A post poking 3 cm into the car's path between two samples 6 m apart: both
        // sampled poses clear it by 0.45 m, and before the swept check the plan was
        // reported collision-free (the property test's 0.108 m case, made blatant).
        let v = Vehicle::paper_car();
        let fp = v.footprint();
        let post = |dy: f64| {
            Obstacle::new(
                0,
                Shape::Rectangle {
                    center: [13.0 + fp.offset, 50.0 + 0.5 * fp.width + dy],
                    size: [0.1, 1.0],
                    angle: 0.0,
                },
            )
        };
        let task = Task { start: Pose::new(10.0, 50.0, 0.0), goal: GoalRegion::point(16.0, 50.0, 1.0) };
        let config = EvaluatorConfig { spacing: Some(6.0), ..Default::default() };
        let poses = [Pose::new(10.0, 50.0, 0.0), Pose::new(16.0, 50.0, 0.0)];
        for (dy, free) in [(0.47, false), (0.6, true)] {
            let world = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![post(dy)]).unwrap();
            let s = Scenario::new("graze", world, v.clone(), task.clone()).unwrap();
            let m = evaluate_in(&s.world, &s.problem, &poses, &config);
            assert_eq!(m.collision_free, free, "post at +{dy} m: {m:?}");
            assert_eq!(m.min_clearance > 0.0, free);
        }
    }

    #[test]
    fn resampling_keeps_ends_and_spacing() {
        let poses = [Pose::new(0.0, 0.0, 0.0), Pose::new(3.2, 0.0, 0.0)];
        let (rs, len) = resample(&poses, 0.5);
        // 0, 0.5, ..., 2.5, then 3.2: the sample at 3.0 is within half a spacing of the end.
        assert_eq!(rs.len(), 7);
        assert!((rs[5].x - 2.5).abs() < 1e-12);
        assert!((len - 3.2).abs() < 1e-12);
        assert_eq!(rs.last().unwrap().x, 3.2);
    }

    #[test]
    fn a_rollouts_own_clearances_give_the_measured_metrics() {
        use crate::field::Weights;
        use crate::optimize::bank::PriorPathSource;
        use crate::planner::rollout::{rollout, RolloutConfig};
        use crate::planner::rrt::{EllipticRrtSource, RrtConfig};
        let mut compared = 0;
        for (name, seed) in
            [("paper-city:seed=0", 1u64), ("paper-city:seed=1", 2), ("paper-city:seed=2", 3), ("open", 4)]
        {
            let s = crate::scenario::builtin::load(name).unwrap();
            let config = RrtConfig { margin: 1.0, ..Default::default() };
            let mut source = EllipticRrtSource::for_scenario(&s, config, seed).unwrap();
            let (start, goal) = (s.problem.task.start.position(), s.problem.task.goal.position());
            let Some(path) = source.next_path(&s.world, start, goal) else { continue };
            let cfg = RolloutConfig::default();
            for beta in [5.0, 20.0, 80.0] {
                let w = Weights::uniform(1.0, 200.0, beta, s.world.obstacles().len());
                let r = rollout(&s, &w, Some(&path), &cfg);
                let known = KnownClearances { values: &r.clearances, below: cfg.field.cutoff };
                let a = evaluate_known(&s.world, &s.problem, &r.poses, Some(known), &EvaluatorConfig::default());
                let b = evaluate_in(&s.world, &s.problem, &r.poses, &EvaluatorConfig::default());
                let close = |x: f64, y: f64| (x - y).abs() <= 1e-8 * (1.0 + y.abs());
                assert!(close(a.min_clearance, b.min_clearance), "{name}: {} vs {}", a.min_clearance, b.min_clearance);
                assert!(
                    close(a.mean_clearance, b.mean_clearance) && close(a.safety, b.safety) && close(a.cost, b.cost)
                );
                assert_eq!((a.valid, a.collision_free, a.length), (b.valid, b.collision_free, b.length));
                compared += 1;
            }
        }
        assert!(compared >= 9, "{compared}");
    }
}
