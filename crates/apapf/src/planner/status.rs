use serde::{Deserialize, Serialize};

/// Why a rollout or a planner stopped. Serialised in snake_case (`reached`,
/// `local_minimum`, ...) with the place where it happened when there is one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// The goal region was reached.
    Reached,
    /// Caught in a local minimum of the field (stall or oscillation) at `(x, y)`.
    LocalMinimum { x: f64, y: f64 },
    /// The next step would collide with an obstacle or leave the bounds at `(x, y)`.
    Collision { x: f64, y: f64 },
    /// The rollout used its step limit without reaching the goal.
    StepLimit,
    /// The planner's termination condition ended it before it found a plan.
    Timeout,
    /// No prior path could be found (APA-APF) / no path exists within the budget.
    NoPriorPath,
    /// The start pose is in collision or outside the bounds.
    InvalidStart,
    /// The goal is in collision or outside the bounds.
    InvalidGoal,
}

impl Status {
    /// The snake_case name used in plan.json and on the command line.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Reached => "reached",
            Status::LocalMinimum { .. } => "local_minimum",
            Status::Collision { .. } => "collision",
            Status::StepLimit => "step_limit",
            Status::Timeout => "timeout",
            Status::NoPriorPath => "no_prior_path",
            Status::InvalidStart => "invalid_start",
            Status::InvalidGoal => "invalid_goal",
        }
    }

    pub fn is_success(&self) -> bool {
        matches!(self, Status::Reached)
    }

    /// Where it happened, for statuses that have a place.
    pub fn location(&self) -> Option<(f64, f64)> {
        match self {
            Status::LocalMinimum { x, y } | Status::Collision { x, y } => Some((*x, *y)),
            _ => None,
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.location() {
            Some((x, y)) => write!(f, "{} at ({x:.2}, {y:.2})", self.as_str()),
            None => write!(f, "{}", self.as_str()),
        }
    }
}
