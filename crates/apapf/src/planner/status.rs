use serde::{Deserialize, Serialize};

/// Why a rollout or a planner stopped. Serialised in snake_case (`reached`,
/// `local_minimum`, ...) with the place where it happened when there is one.
///
/// A planner's `Reached` always agrees with the validity checker
/// ([`crate::problem::validity`]): the plan is collision-free, in the goal region
/// and drivable. A plan that reaches the goal but fails a check is `Collision` or
/// `NotDrivable` at the place it fails.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum Status {
    /// The goal region was reached.
    Reached,
    /// Caught in a local minimum of the field (stall or oscillation) at `(x, y)`.
    LocalMinimum { x: f64, y: f64 },
    /// The plan (or the next step of a rollout) collides with an obstacle or leaves
    /// the bounds at `(x, y)`.
    Collision { x: f64, y: f64 },
    /// The plan reaches the goal but bends tighter than the vehicle can steer at `(x, y)`
    /// (a geometric path, e.g. from RRT, that is not curvature-limited).
    NotDrivable { x: f64, y: f64 },
    /// The plan ends outside the goal region at `(x, y)`.
    GoalMissed { x: f64, y: f64 },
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
    /// Proven: start and goal lie in different free-space components for this vehicle.
    Unreachable,
    /// The vehicle cannot move forward out of its start pose.
    BlockedStart,
    /// A stop request (a stop flag, SIGINT / SIGTERM) ended the run; the best plan so
    /// far, if any, is kept and is valid.
    Interrupted,
}

/// Every status name, in declaration order (docs and the Python stubs are checked
/// against it).
pub const STATUS_NAMES: &[&str] = &[
    "reached",
    "local_minimum",
    "collision",
    "not_drivable",
    "goal_missed",
    "step_limit",
    "timeout",
    "no_prior_path",
    "invalid_start",
    "invalid_goal",
    "unreachable",
    "blocked_start",
    "interrupted",
];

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
            Status::NotDrivable { .. } => "not_drivable",
            Status::GoalMissed { .. } => "goal_missed",
            Status::Unreachable => "unreachable",
            Status::BlockedStart => "blocked_start",
            Status::Interrupted => "interrupted",
        }
    }

    pub fn is_success(&self) -> bool {
        matches!(self, Status::Reached)
    }

    /// Where it happened, for statuses that have a place.
    pub fn location(&self) -> Option<(f64, f64)> {
        match self {
            Status::LocalMinimum { x, y }
            | Status::Collision { x, y }
            | Status::NotDrivable { x, y }
            | Status::GoalMissed { x, y } => Some((*x, *y)),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_names_list_every_status_once_in_order() {
        let p = (1.0, 2.0);
        let all = [
            Status::Reached,
            Status::LocalMinimum { x: p.0, y: p.1 },
            Status::Collision { x: p.0, y: p.1 },
            Status::NotDrivable { x: p.0, y: p.1 },
            Status::GoalMissed { x: p.0, y: p.1 },
            Status::StepLimit,
            Status::Timeout,
            Status::NoPriorPath,
            Status::InvalidStart,
            Status::InvalidGoal,
            Status::Unreachable,
            Status::BlockedStart,
            Status::Interrupted,
        ];
        let names: Vec<&str> = all.iter().map(Status::as_str).collect();
        assert_eq!(names, STATUS_NAMES);
        // The serde name is the same snake_case name.
        for s in all {
            let json = serde_json::to_value(s).unwrap();
            assert_eq!(json["status"], s.as_str());
        }
    }
}
