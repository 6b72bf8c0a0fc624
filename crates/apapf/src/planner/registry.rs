//! Planners by name, for the command line, the Python binding and benchmarks.

use super::apa_apf::{ApaApf, ApaApfConfig};
use super::naive::NaiveApf;
use super::prior::PriorKind;
use super::rrt::{InformedRrtStarPlanner, RrtConfig, RrtPlanner, RrtStarConfig, RrtStarPlanner};
use super::Planner;
use crate::error::{Error, Result};
use crate::scenario::Scenario;

/// Every planner name with a one-line description.
pub const PLANNERS: &[(&str, &str)] = &[
    ("naive-apf", "naive artificial potential field (paper eq. 2); deterministic, caught by local minima"),
    ("apa-apf", "APA-APF: directive force along RRT prior paths, weights tuned by a genetic algorithm (anytime)"),
    ("rrt", "RRT with elliptic sampling limits and shortcutting (geometric path, not curvature-limited)"),
    ("rrt-star", "RRT* (geometric, anytime)"),
    ("informed-rrt-star", "Informed RRT* (geometric, anytime)"),
];

/// Options common to all planners.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerOptions {
    /// Seed of every random choice.
    pub seed: u64,
    /// Worker threads for parallel evaluation (by default one per core); a seeded plan
    /// is the same with any number.
    pub threads: usize,
    /// APA-APF's prior-path generator; `Auto` by default, as on the command line
    /// (the paper's experiments ask for `Rrt`).
    pub prior: PriorKind,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        PlannerOptions { seed: 0, threads: crate::planner::apa_apf::default_threads(), prior: PriorKind::Auto }
    }
}

/// Creates the planner called `name` for `scenario`.
pub fn create(name: &str, scenario: &Scenario, options: &PlannerOptions) -> Result<Box<dyn Planner>> {
    match name {
        "naive-apf" => Ok(Box::new(NaiveApf::new(scenario))),
        "apa-apf" => Ok(Box::new(ApaApf::new(
            scenario,
            options.seed,
            ApaApfConfig {
                threads: options.threads.max(1),
                prior: options.prior,
                ..ApaApfConfig::for_vehicle(&scenario.problem.vehicle)
            },
        )?)),
        "rrt" => Ok(Box::new(RrtPlanner::new(scenario, options.seed, RrtConfig::default())?)),
        "rrt-star" => Ok(Box::new(RrtStarPlanner::new(scenario, options.seed, RrtStarConfig::default())?)),
        "informed-rrt-star" => {
            Ok(Box::new(InformedRrtStarPlanner::new(scenario, options.seed, RrtStarConfig::default())?))
        }
        _ => Err(Error::argument(
            "planner",
            format!(
                "unknown planner '{name}' (known: {})",
                PLANNERS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}
