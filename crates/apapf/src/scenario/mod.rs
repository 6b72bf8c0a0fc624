//! A scenario = a world (bounds + obstacles) + a problem (vehicle, task, objective:
//! [`crate::problem`]), plus optional timed events for the driving simulation.

pub mod builtin;

use crate::error::{require_finite, require_positive, Error, Num, Result};
use crate::geometry::{angle_diff, Pose, Vec2};
use crate::problem::Problem;
use crate::vehicle::Vehicle;
use crate::world::World;
use serde::{Deserialize, Serialize};

/// Where the vehicle must end: within `tolerance` metres of `(x, y)` (rear axle),
/// and, if `heading` is given, within `heading_tolerance` radians of it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GoalRegion {
    pub x: f64,
    pub y: f64,
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub heading: Option<f64>,
    #[serde(default = "default_heading_tolerance")]
    pub heading_tolerance: f64,
    /// Arrival window `[earliest, latest]` (s after the start), if the goal has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<[f64; 2]>,
    /// Arrival speed interval `[slowest, fastest]` (m/s), if the goal has one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed: Option<[f64; 2]>,
}

fn default_tolerance() -> f64 {
    2.0
}

fn default_heading_tolerance() -> f64 {
    std::f64::consts::FRAC_PI_4
}

impl GoalRegion {
    pub fn point(x: f64, y: f64, tolerance: f64) -> Self {
        GoalRegion {
            x,
            y,
            tolerance,
            heading: None,
            heading_tolerance: default_heading_tolerance(),
            time: None,
            speed: None,
        }
    }

    pub fn position(&self) -> Vec2 {
        Vec2::new(self.x, self.y)
    }

    /// True if `pose` satisfies the goal.
    pub fn contains(&self, pose: &Pose) -> bool {
        if (pose.position() - self.position()).length() > self.tolerance {
            return false;
        }
        match self.heading {
            Some(h) => angle_diff(pose.theta, h).abs() <= self.heading_tolerance,
            None => true,
        }
    }

    pub fn validate(&self) -> Result<()> {
        require_finite("x", self.x)?;
        require_finite("y", self.y)?;
        require_positive("tolerance", self.tolerance)?;
        if let Some(h) = self.heading {
            require_finite("heading", h)?;
        }
        require_positive("heading_tolerance", self.heading_tolerance)?;
        for (name, range) in [("time", self.time), ("speed", self.speed)] {
            if let Some([lo, hi]) = range {
                require_finite(&format!("{name}[0]"), lo)?;
                require_finite(&format!("{name}[1]"), hi)?;
                if lo < 0.0 || hi < lo {
                    return Err(Error::argument(
                        name,
                        format!("must be [low, high] with 0 <= low <= high, got [{lo}, {hi}]"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The planning task: start pose and goal region.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    pub start: Pose,
    pub goal: GoalRegion,
}

/// A named world with a planning problem in it.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub name: String,
    pub world: World,
    pub problem: Problem,
}

impl Scenario {
    /// Builds a scenario and checks the task against the world: start and goal
    /// finite, inside the bounds and free of obstacles.
    pub fn new(name: impl Into<String>, world: World, vehicle: Vehicle, task: Task) -> Result<Self> {
        let s = Scenario { name: name.into(), world, problem: Problem::new(vehicle, task) };
        s.validate()?;
        Ok(s)
    }

    /// Validates vehicle and task against the world; errors name the field.
    pub fn validate(&self) -> Result<()> {
        self.problem.vehicle.validate().map_err(|e| e.in_field("vehicle"))?;
        let st = &self.problem.task.start;
        require_finite("x", st.x).map_err(|e| e.in_field("start"))?;
        require_finite("y", st.y).map_err(|e| e.in_field("start"))?;
        require_finite("theta", st.theta).map_err(|e| e.in_field("start"))?;
        self.problem.task.goal.validate().map_err(|e| e.in_field("goal"))?;
        let b = self.world.bounds();
        if !b.contains(st.position()) {
            return Err(Error::argument(
                "start",
                format!("start ({}, {}) is outside the world bounds", Num(st.x), Num(st.y)),
            ));
        }
        if !b.contains(self.problem.task.goal.position()) {
            return Err(Error::argument(
                "goal",
                format!(
                    "goal ({}, {}) is outside the world bounds",
                    Num(self.problem.task.goal.x),
                    Num(self.problem.task.goal.y)
                ),
            ));
        }
        let fp = self.problem.vehicle.footprint();
        if self.world.collides(&fp, st) {
            return Err(Error::argument(
                "start",
                format!(
                    "the vehicle at the start ({}, {}, {}) overlaps an obstacle or the bounds",
                    Num(st.x),
                    Num(st.y),
                    Num(st.theta)
                ),
            ));
        }
        if self.world.point_clearance(self.problem.task.goal.position(), 1.0) <= 0.0 {
            return Err(Error::argument(
                "goal",
                format!(
                    "goal ({}, {}) is inside an obstacle",
                    Num(self.problem.task.goal.x),
                    Num(self.problem.task.goal.y)
                ),
            ));
        }
        Ok(())
    }

    /// Same scenario with another start and/or goal (CLI `--start`, `--goal`).
    pub fn with_task(&self, start: Option<Pose>, goal: Option<Vec2>) -> Result<Self> {
        let mut s = self.clone();
        if let Some(p) = start {
            s.problem.task.start = p;
        }
        if let Some(g) = goal {
            s.problem.task.goal.x = g.x;
            s.problem.task.goal.y = g.y;
        }
        s.validate()?;
        Ok(s)
    }

    /// Same scenario with another goal region (CLI `--goal x,y,theta`,
    /// `--goal-tolerance`, `--heading-tolerance`); revalidated.
    pub fn with_goal(&self, goal: GoalRegion) -> Result<Self> {
        let mut s = self.clone();
        s.problem.task.goal = goal;
        s.validate()?;
        Ok(s)
    }

    /// Same scenario with another vehicle; revalidated.
    pub fn with_vehicle(&self, vehicle: Vehicle) -> Result<Self> {
        let mut s = self.clone();
        s.problem.vehicle = vehicle;
        s.validate()?;
        Ok(s)
    }
}
