//! The paper's reaction experiment (section V, Fig. 10): put a new obstacle on the
//! current plan at a random point and measure the time until a valid plan exists
//! again, for APA-APF's reactive replanning and for RRT replanning from scratch,
//! on the same scenario in the same run.

use super::apa_apf::{ApaApf, ApaApfConfig, ReplanMethod};
use super::rrt::{RrtConfig, RrtPlanner};
use super::{Planner, Status, Termination};
use crate::error::{Error, Result};
use crate::geometry::{Pose, Shape};
use crate::optimize::ga::individual_seed;
use crate::scenario::Scenario;
use crate::world::{Obstacle, WorldUpdate};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::ops::Range;
use std::time::Instant;

/// Parameters of [`obstacle_on_plan_trials`].
#[derive(Clone, Debug)]
pub struct ReplanTrialConfig {
    /// The trials to run, by index: each trial's randomness follows from `seed` and
    /// its index alone, so trials run one call at a time equal those of one call.
    pub trials: Range<usize>,
    pub seed: u64,
    /// GA generations run before the obstacle is dropped (after the first plan).
    pub warm_generations: u64,
    /// The dropped obstacle: a parked car, `[length, width]` in metres.
    pub obstacle_size: [f64; 2],
    /// Where on the plan (fraction of its poses) the obstacle may land.
    pub plan_fraction: (f64, f64),
    /// Give up on RRT after this many seconds.
    pub rrt_time_limit: f64,
    pub planner: ApaApfConfig,
}

impl Default for ReplanTrialConfig {
    fn default() -> Self {
        ReplanTrialConfig {
            trials: 0..20,
            seed: 0,
            warm_generations: 1,
            obstacle_size: [4.5, 2.0],
            plan_fraction: (0.2, 0.8),
            rrt_time_limit: 5.0,
            planner: ApaApfConfig::default(),
        }
    }
}

/// One measurement: `method` is `apa-apf` or `rrt`.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplanTrial {
    pub trial: usize,
    pub method: &'static str,
    pub latency_ms: f64,
    /// A plan exists after the change (APA-APF: valid, i.e. collision-free, drivable,
    /// reaching the goal; RRT: a collision-free path for the vehicle's width).
    pub valid: bool,
    /// How APA-APF answered; `None` for RRT.
    pub how: Option<ReplanMethod>,
    /// The dropped obstacle's pose (centre and heading).
    pub obstacle: Pose,
}

/// Runs the Fig. 10 protocol `config.trials` times on `scenario`.
///
/// # Errors
/// When the scenario is invalid or APA-APF finds no plan to drop an obstacle on.
pub fn obstacle_on_plan_trials(scenario: &Scenario, config: &ReplanTrialConfig) -> Result<Vec<ReplanTrial>> {
    let mut out = Vec::with_capacity(2 * config.trials.len());
    let (lo, hi) = config.plan_fraction;
    if !(0.0..=1.0).contains(&lo) || !(lo..=1.0).contains(&hi) {
        return Err(Error::argument("plan_fraction", "must satisfy 0 <= lo <= hi <= 1"));
    }
    for trial in config.trials.clone() {
        let seed = individual_seed(config.seed, trial as u64, 0);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut apa = ApaApf::new(scenario, seed, config.planner.clone())?;
        apa.solve(&Termination::FirstSolution.or(Termination::time_secs(30.0)));
        apa.solve(&Termination::Iterations(config.warm_generations));
        let plan =
            apa.best().ok_or_else(|| Error::argument("scenario", "APA-APF found no plan to drop an obstacle on"))?;
        // A point of the plan away from the start and the goal.
        let n = plan.poses.len();
        let a = ((lo * n as f64) as usize).min(n - 1);
        let b = ((hi * n as f64) as usize).clamp(a + 1, n);
        let pose = plan.poses[rng.random_range(a..b)];
        let centre = scenario.problem.vehicle.footprint().center(&pose);
        let id = apa.world().fresh_id();
        let car = Shape::Rectangle { center: [centre.x, centre.y], size: config.obstacle_size, angle: pose.theta };
        let obstacle = Obstacle::new(id.0, car);

        let record = apa.apply_update(&WorldUpdate::Add(obstacle.clone()))?;
        out.push(ReplanTrial {
            trial,
            method: "apa-apf",
            latency_ms: 1e3 * record.latency_s,
            valid: record.valid,
            how: Some(record.method),
            obstacle: Pose::new(centre.x, centre.y, pose.theta),
        });

        let mut changed = scenario.clone();
        changed.world.add(obstacle)?;
        let t0 = Instant::now();
        let mut rrt = RrtPlanner::new(&changed, seed, RrtConfig::default())?;
        let status = rrt.solve(&Termination::FirstSolution.or(Termination::time_secs(config.rrt_time_limit)));
        out.push(ReplanTrial {
            trial,
            method: "rrt",
            latency_ms: 1e3 * t0.elapsed().as_secs_f64(),
            // RRT's paths are geometric (rarely drivable): the baseline is the time to
            // a collision-free path for the vehicle's width, as in the paper.
            valid: rrt.best().is_some() && !matches!(status, Status::InvalidStart | Status::InvalidGoal),
            how: None,
            obstacle: Pose::new(centre.x, centre.y, pose.theta),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::ga::GaConfig;
    use crate::scenario::builtin;

    #[test]
    fn both_methods_measured_per_trial() {
        let s = builtin::load("paper-city:seed=1").unwrap();
        let config = ReplanTrialConfig {
            trials: 0..2,
            warm_generations: 0,
            planner: ApaApfConfig {
                ga: GaConfig { population: 10, elites: 1, ..GaConfig::default() },
                ..ApaApfConfig::default()
            },
            ..ReplanTrialConfig::default()
        };
        let t = obstacle_on_plan_trials(&s, &config).unwrap();
        assert_eq!(t.len(), 4);
        assert_eq!(t.iter().filter(|r| r.method == "apa-apf").count(), 2);
        assert!(t.iter().all(|r| r.latency_ms.is_finite() && r.latency_ms >= 0.0));
        assert!(t.iter().filter(|r| r.method == "rrt").all(|r| r.valid));

        // A trial run on its own is the trial of the longer run.
        let alone = obstacle_on_plan_trials(&s, &ReplanTrialConfig { trials: 1..2, ..config }).unwrap();
        let later: Vec<_> = t.iter().filter(|r| r.trial == 1).collect();
        assert_eq!(alone.len(), 2);
        for (a, b) in alone.iter().zip(later) {
            assert_eq!(
                (a.trial, a.method, a.obstacle, a.valid, a.how),
                (b.trial, b.method, b.obstacle, b.valid, b.how)
            );
        }
    }
}
