//! Naive APF (paper eq. 2): attractive plus per-obstacle repulsive forces, no prior
//! path. Deterministic: one rollout decides everything.

use super::rollout::{rollout, RolloutConfig};
use super::{Plan, Planner, Progress, Status, Termination};
use crate::field::Weights;
use crate::optimize::EvaluatorConfig;
use crate::planner::diagnosis::blocked_start;
use crate::problem::{check_plan, precheck, Precheck};
use crate::scenario::Scenario;

/// The naive APF planner; `solve` performs the single rollout once.
pub struct NaiveApf {
    scenario: Scenario,
    weights: Weights,
    config: RolloutConfig,
    result: Option<Plan>,
    checks: u64,
    detail: Option<String>,
}

impl NaiveApf {
    pub fn new(scenario: &Scenario) -> Self {
        let n = scenario.world.obstacles().len();
        NaiveApf {
            scenario: scenario.clone(),
            weights: Weights::naive_default(n),
            config: RolloutConfig::for_vehicle(&scenario.problem.vehicle),
            result: None,
            checks: 0,
            detail: None,
        }
    }

    pub fn with_weights(mut self, weights: Weights) -> Self {
        self.weights = weights;
        self
    }

    pub fn with_config(mut self, config: RolloutConfig) -> Self {
        self.config = config;
        self
    }
}

impl Planner for NaiveApf {
    fn name(&self) -> &str {
        "naive-apf"
    }

    fn solve(&mut self, _termination: &Termination) -> Status {
        if let Some(p) = &self.result {
            return p.status;
        }
        if let Precheck::Done { status, plan } = precheck(&self.scenario.world, &self.scenario.problem, "naive-apf") {
            self.result = plan.map(|p| *p);
            return status;
        }
        if let Some(d) = blocked_start(&self.scenario) {
            self.detail = Some(d.message());
            return d.status();
        }
        let r = rollout(&self.scenario, &self.weights, None, &self.config);
        self.checks += r.checks;
        let mut plan = Plan::from_poses("naive-apf", r.status, r.poses, self.scenario.problem.vehicle.dt);
        let status = check_plan(&self.scenario.world, &self.scenario.problem, &mut plan, &EvaluatorConfig::default());
        self.result = Some(plan);
        status
    }

    /// The rollout, whatever its status (a caught plan is shown, not hidden);
    /// check `status` before driving it.
    fn best(&self) -> Option<Plan> {
        self.result.clone()
    }

    fn clear(&mut self) {
        self.result = None;
        self.detail = None;
    }

    fn status_detail(&self) -> Option<String> {
        self.detail.clone()
    }

    fn progress(&self) -> Progress {
        let mut p = Progress::new();
        p.insert("collision checks".into(), self.checks as f64);
        p.insert("rollouts".into(), if self.result.is_some() { 1.0 } else { 0.0 });
        p
    }
}
