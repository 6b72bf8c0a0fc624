//! One evaluation of the GA: roll the field out with a chromosome's weights on a
//! prior path and score the plan with the one evaluator.

use super::super::rollout::rollout_after;
use super::ApaApfConfig;
use crate::field::Weights;
use crate::geometry::{Pose, Vec2};
use crate::optimize::bank::PathId;
use crate::optimize::ga::Evaluation;
use crate::optimize::{evaluate_known, KnownClearances, Metrics};
use crate::planner::speed_profile::{TimedPath, CANDIDATE_EXPANSIONS};
use crate::planner::{Plan, Status};
use crate::problem::validity::{needs_timing, time_path};
use crate::problem::Problem;
use crate::world::World;

/// The payload the GA keeps with each evaluation.
#[derive(Clone, Debug)]
pub struct Candidate {
    pub poses: Vec<Pose>,
    pub status: Status,
    pub metrics: Option<Metrics>,
    /// The bank path it was rolled out on (`None`: a path not in the bank, e.g. a
    /// repaired one).
    pub prior: Option<PathId>,
    pub checks: u64,
    /// The footprint clearance the field measured at each pose
    /// ([`crate::planner::rollout::Rollout::clearances`]).
    pub clearances: Vec<f64>,
    /// The valid plan's speed profile, where plans need one
    /// ([`crate::problem::validity::needs_timing`]).
    pub timed: Option<TimedPath>,
}

/// The best plan so far with what produced it.
#[derive(Clone, Debug)]
pub struct BestPlan {
    pub plan: Plan,
    pub metrics: Metrics,
    /// The force weights, indexed like the world's obstacles when the plan was found.
    pub weights: Weights,
    /// The chromosome (log10 weights, repulsive genes by obstacle id).
    pub genes: Vec<f64>,
    pub prior: Vec<Vec2>,
    /// The field's clearances at `plan.poses` in the world the plan was found in, as
    /// [`Candidate::clearances`]; empty when not known (a timed plan, a plan kept
    /// across a world change). A replan after an added obstacle takes those of the
    /// prefix it keeps instead of measuring them again.
    pub clearances: Vec<f64>,
}

impl BestPlan {
    /// The plan with its metrics attached (they are kept here, once).
    pub fn scored_plan(&self) -> Plan {
        Plan { metrics: Some(self.metrics.clone()), ..self.plan.clone() }
    }
}

pub(super) fn shortfall(poses: &[Pose], goal: Vec2) -> f64 {
    poses.last().map(|p| (p.position() - goal).length()).unwrap_or(f64::INFINITY)
}

/// An individual that was not rolled out (budget over, or no prior path): invalid.
pub(super) fn unevaluated(status: Status) -> Evaluation<Candidate> {
    Evaluation {
        valid: false,
        objectives: [f64::INFINITY; 3],
        cost: f64::INFINITY,
        shortfall: f64::INFINITY,
        payload: Candidate {
            poses: vec![],
            status,
            metrics: None,
            prior: None,
            checks: 0,
            clearances: vec![],
            timed: None,
        },
    }
}

/// Rolls out `weights` on `prior` and scores the plan; where plans need timing, a
/// valid plan cheaper than `time_below` gets its speed profile (a dearer one cannot
/// become the best plan, and timing is the dear part of an evaluation among traffic).
/// A plan not cheaper than `time_below` keeps its scores but not its poses.
pub(super) fn evaluate_weights(
    world: &World,
    problem: &Problem,
    config: &ApaApfConfig,
    weights: &Weights,
    prior: &[Vec2],
    prior_id: Option<PathId>,
    time_below: f64,
) -> Evaluation<Candidate> {
    evaluate_weights_after(
        world,
        problem,
        config,
        weights,
        prior,
        prior_id,
        &[problem.task.start],
        &[],
        0.0,
        time_below,
    )
}

/// The longest prefix of `poses` whose footprints all stay farther than `margin`
/// metres from `shape`'s bounding box, and the steering angle at its last pose
/// (recovered from the arc into it). At least the first pose.
pub(super) fn unchanged_prefix(
    poses: &[Pose],
    shape: &crate::geometry::Shape,
    problem: &Problem,
    margin: f64,
) -> (Vec<Pose>, f64) {
    let Ok((pose, parry)) = shape.to_parry() else { return (poses[..1.min(poses.len())].to_vec(), 0.0) };
    let aabb = parry.compute_aabb(&pose);
    let fp = problem.vehicle.footprint();
    let reach = fp.bounding_radius() + margin;
    let far = |p: &Pose| {
        let c = fp.center(p);
        let dx = (aabb.mins.x - c.x).max(c.x - aabb.maxs.x).max(0.0);
        let dy = (aabb.mins.y - c.y).max(c.y - aabb.maxs.y).max(0.0);
        dx.hypot(dy) > reach
    };
    let n = poses.iter().take_while(|p| far(p)).count().max(1).min(poses.len());
    let steer = if n >= 2 {
        let (a, b) = (poses[n - 2], poses[n - 1]);
        let chord = b.position() - a.position();
        let alpha = crate::geometry::angle_diff(chord.y.atan2(chord.x), a.theta);
        let c = chord.length();
        if c > 0.0 {
            (problem.vehicle.wheelbase * 2.0 * alpha.sin() / c).atan()
        } else {
            0.0
        }
    } else {
        0.0
    };
    (poses[..n].to_vec(), steer)
}

/// As [`evaluate_weights`], continuing after the driven `prefix` (see
/// [`super::rollout::rollout_after`]). `prefix_clearances` are the field's
/// clearances at the first poses of `prefix` in `world`, where the caller knows them
/// (as [`Candidate::clearances`]; shorter, or empty, is fine): the evaluator takes
/// them instead of measuring those poses again.
#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_weights_after(
    world: &World,
    problem: &Problem,
    config: &ApaApfConfig,
    weights: &Weights,
    prior: &[Vec2],
    prior_id: Option<PathId>,
    prefix: &[Pose],
    prefix_clearances: &[f64],
    steer: f64,
    time_below: f64,
) -> Evaluation<Candidate> {
    let mut r = rollout_after(world, problem, prefix, steer, weights, Some(prior), &config.rollout);
    // The rollout leaves the prefix's clearances unknown (NaN); its last pose it measured.
    let known_prefix = prefix_clearances.len().min(prefix.len().saturating_sub(1)).min(r.clearances.len());
    r.clearances[..known_prefix].copy_from_slice(&prefix_clearances[..known_prefix]);
    let goal = problem.task.goal.position();
    // The evaluator takes the clearances the rollout measured at its poses.
    let known = KnownClearances { values: &r.clearances, below: config.rollout.field.cutoff };
    let mut metrics = if r.status.is_success() {
        Some(evaluate_known(world, problem, &r.poses, Some(known), &config.evaluator))
    } else {
        None
    };
    let mut timed = None;
    let mut status = r.status;
    if let Some(m) = metrics.as_mut().filter(|m| m.valid && m.cost < time_below && needs_timing(world, problem)) {
        timed = time_path(world, problem, &r.poses, m, CANDIDATE_EXPANSIONS);
        if let (None, Some([x, y])) = (&timed, m.collision_at) {
            status = Status::Collision { x, y };
        }
    }
    let valid = metrics.as_ref().is_some_and(|m| m.valid);
    let objectives = metrics.as_ref().map(|m| m.objectives).unwrap_or([f64::INFINITY; 3]);
    let cost = metrics.as_ref().map_or(f64::INFINITY, |m| m.cost);
    let shortfall = shortfall(&r.poses, goal);
    // A plan not cheaper than the best so far can never become the best plan (only a
    // cheaper one is taken), so its poses are not kept: a population of long rollouts
    // would otherwise hold every one of them, twice while a generation runs.
    if cost >= time_below {
        r.poses = Vec::new();
        r.clearances = Vec::new();
    }
    Evaluation {
        valid,
        objectives,
        cost,
        shortfall,
        payload: Candidate {
            poses: r.poses,
            status,
            metrics,
            prior: prior_id,
            checks: r.checks,
            clearances: r.clearances,
            timed,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::builtin;

    #[test]
    fn known_prefix_clearances_give_the_measured_metrics() {
        let s = builtin::load("paper-city:seed=2").unwrap();
        let config = ApaApfConfig::default();
        let (start, goal) = (s.problem.task.start, s.problem.task.goal.position());
        let weights = Weights::apa_default(s.world.obstacles().len());
        use crate::optimize::bank::PriorPathSource;
        let rrt = crate::planner::rrt::RrtConfig { margin: 1.0, ..Default::default() };
        let mut source = crate::planner::rrt::EllipticRrtSource::for_scenario(&s, rrt, 1).unwrap();
        let prior = source.next_path(&s.world, start.position(), goal).expect("a street path");
        let full = evaluate_weights(&s.world, &s.problem, &config, &weights, &prior, None, f64::INFINITY);
        let poses = &full.payload.poses;
        assert!(full.valid && poses.len() > 40, "a valid rollout long enough to cut: {:?}", full.payload.status);
        for k in [2, poses.len() / 3, poses.len() / 2] {
            let prefix = &poses[..k];
            let known = &full.payload.clearances[..k];
            let run = |c: &[f64]| {
                evaluate_weights_after(&s.world, &s.problem, &config, &weights, &prior, None, prefix, c, 0.0, 0.0)
            };
            let (measured, reused) = (run(&[]), run(known));
            assert_eq!(measured.payload.poses, reused.payload.poses);
            assert_eq!(measured.valid, reused.valid);
            match (&measured.payload.metrics, &reused.payload.metrics) {
                (Some(a), Some(b)) => {
                    for (x, y) in
                        [(a.cost, b.cost), (a.min_clearance, b.min_clearance), (a.mean_clearance, b.mean_clearance)]
                    {
                        assert!((x - y).abs() <= 1e-8 * (1.0 + x.abs()), "k = {k}: {x} vs {y}");
                    }
                }
                (None, None) => {}
                other => panic!("k = {k}: {other:?}"),
            }
        }
    }
}
