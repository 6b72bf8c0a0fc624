//! What every RRT-family planner shares: the scenario snapshot, the disc it plans
//! for, the answers known before any search, and the check that turns a geometric
//! path into a plan with the validity checker's status.

use crate::geometry::{Pose, Vec2};
use crate::optimize::EvaluatorConfig;
use crate::planner::diagnosis::{estimated_proof_s, map_can_prove, proof_map, unreachable, Diagnosis};
use crate::planner::{Plan, Status, TerminationState};
use crate::problem::{check_plan, precheck, Precheck};
use crate::scenario::Scenario;
use crate::world::World;

/// What every RRT-family planner needs from a scenario: the scenario (its world
/// snapshot, vehicle and goal region: plans are checked against them), start pose,
/// goal point, disc radius (half-width + margin) and plan speed.
#[derive(Clone, Debug)]
pub(crate) struct PlannerSetup {
    pub scenario: Scenario,
    pub start: Pose,
    pub goal: Vec2,
    pub radius: f64,
    pub speed: f64,
    /// The answer when it is known before any search ([`precheck`], or the disc
    /// colliding at the start or the goal): the status and the plan if there is one.
    pub known: Option<(Status, Option<Plan>)>,
    /// The clearance-map proof, run once when a search ends without a path.
    pub unreachable: std::sync::OnceLock<Option<Diagnosis>>,
}

impl PlannerSetup {
    pub fn new(scenario: &Scenario, margin: f64, name: &str) -> Self {
        let radius = 0.5 * scenario.problem.vehicle.width + margin;
        let start = scenario.problem.task.start;
        let goal = scenario.problem.task.goal.position();
        let world = &scenario.world;
        let known = match precheck(world, &scenario.problem, name) {
            Precheck::Done { status, plan } => Some((status, plan.map(|p| *p))),
            Precheck::Ready if world.disc_collides(start.position(), radius) => Some((Status::InvalidStart, None)),
            Precheck::Ready if world.disc_collides(goal, radius) => Some((Status::InvalidGoal, None)),
            Precheck::Ready => None,
        };
        let unreachable = std::sync::OnceLock::new();
        PlannerSetup {
            scenario: scenario.clone(),
            start,
            goal,
            radius,
            speed: scenario.problem.vehicle.speed,
            known,
            unreachable,
        }
    }

    pub fn world(&self) -> &World {
        &self.scenario.world
    }

    /// The plan of a geometric path (headings along its segments, times at the
    /// vehicle's speed), checked: `reached` only if the car can drive it.
    pub fn plan(&self, name: &str, points: &[Vec2]) -> Plan {
        let mut plan = Plan::from_polyline(name, Status::Reached, points, self.start.theta, self.speed);
        check_plan(&self.scenario.world, &self.scenario.problem, &mut plan, &EvaluatorConfig::default());
        plan
    }

    /// The best plan: the known answer's, else the checked plan of `path`.
    pub fn best(&self, name: &str, path: Option<&[Vec2]>) -> Option<Plan> {
        match &self.known {
            Some((_, plan)) => plan.clone(),
            None => path.map(|p| self.plan(name, p)),
        }
    }

    /// Seconds a search that ends now may still spend on the unreachable proof: what is
    /// left of its time budget, at least 10 ms (a budget overrun well inside 5 % + 20 ms);
    /// 1 s for a search without a time bound.
    pub fn proof_allowance(state: &TerminationState<'_>) -> f64 {
        state.time_left().map_or(1.0, |left| left.as_secs_f64().max(0.01))
    }

    /// Tells `state` the cost of `path`'s checked plan if it is valid and the condition
    /// looks at costs (scoring every new path would cost more than the search).
    pub fn report_cost(&self, state: &mut TerminationState<'_>, name: &str, path: Option<&[Vec2]>) {
        if state.wants_cost() {
            if let Some(m) = path.and_then(|p| self.plan(name, p).metrics).filter(|m| m.valid) {
                state.improved(m.cost);
            }
        }
    }

    /// The status of a search that found `path` (checked) or ended without one:
    /// `unreachable` when the clearance map proves no path exists, else `without`.
    /// The proof runs only when it is expected to take at most `allowed_s` seconds (a
    /// search that used its whole budget may overrun it by little).
    pub fn status(&self, name: &str, path: Option<&[Vec2]>, without: Status, allowed_s: f64) -> Status {
        match path {
            Some(p) => self.plan(name, p).status,
            None if self.unreachable.get().is_some()
                || estimated_proof_s(self.world(), &self.scenario.problem.vehicle) <= allowed_s =>
            {
                self.unreachable_diagnosis().map_or(without, Diagnosis::status)
            }
            None => without,
        }
    }

    /// The unreachable proof for this scenario (computed once).
    pub fn unreachable_diagnosis(&self) -> Option<&Diagnosis> {
        self.unreachable
            .get_or_init(|| {
                let (world, vehicle) = (&self.scenario.world, &self.scenario.problem.vehicle);
                if !map_can_prove(world, vehicle) {
                    return None;
                }
                let map = proof_map(world, vehicle).ok()?;
                unreachable(&self.scenario, &map)
            })
            .as_ref()
    }
}
