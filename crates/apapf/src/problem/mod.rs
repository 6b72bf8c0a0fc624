//! The planning problem, kept apart from the world as OMPL keeps its problem
//! definition apart from the state space: what to drive ([`Problem::vehicle`]),
//! from where to where ([`Problem::task`]), and what makes one plan better than
//! another ([`Objective`]). Together with the [`validity`] checker these are the one
//! definition of "a valid plan" and "its cost" that every planner, the evaluator,
//! the benchmarks and the binding use.

mod objective;
pub mod validity;

pub use objective::Objective;
pub use validity::{check_plan, precheck, verdict, Precheck};

use crate::scenario::Task;
use crate::vehicle::Vehicle;

/// Vehicle, start and goal region, objective.
#[derive(Clone, Debug, PartialEq)]
pub struct Problem {
    pub vehicle: Vehicle,
    pub task: Task,
    pub objective: Objective,
    /// The vehicle's speed at the start (m/s), where a speed profile begins; `None`:
    /// its cruise speed (a plan from rest, or a replan while driving, sets it).
    pub start_speed: Option<f64>,
}

impl Problem {
    /// The speed a profile starts from: [`Problem::start_speed`] or the cruise speed.
    pub fn initial_speed(&self) -> f64 {
        self.start_speed.unwrap_or(self.vehicle.speed)
    }

    /// A problem with the default objective (paper section IV: the three terms summed).
    pub fn new(vehicle: Vehicle, task: Task) -> Self {
        Problem { vehicle, task, objective: Objective::default(), start_speed: None }
    }
}
