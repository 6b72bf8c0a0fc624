//! Planners by name, for the command line, the Python binding and benchmarks.

use super::naive::NaiveApf;
use super::Planner;
use crate::error::{Error, Result};
use crate::scenario::Scenario;

/// Every planner name with a one-line description.
pub const PLANNERS: &[(&str, &str)] = &[
    ("naive-apf", "naive artificial potential field (paper eq. 2); deterministic, caught by local minima"),
];

/// Options common to all planners.
#[derive(Clone, Debug, PartialEq)]
pub struct PlannerOptions {
    /// Seed of every random choice.
    pub seed: u64,
    /// Worker threads for parallel evaluation (1 = deterministic single thread).
    pub threads: usize,
}

impl Default for PlannerOptions {
    fn default() -> Self {
        PlannerOptions { seed: 0, threads: 1 }
    }
}

/// Creates the planner called `name` for `scenario`.
pub fn create(name: &str, scenario: &Scenario, options: &PlannerOptions) -> Result<Box<dyn Planner>> {
    let _ = options;
    match name {
        "naive-apf" => Ok(Box::new(NaiveApf::new(scenario))),
        _ => Err(Error::argument(
            "planner",
            format!("unknown planner '{name}' (known: {})", PLANNERS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")),
        )),
    }
}
