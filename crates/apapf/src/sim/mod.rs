//! Closed-loop driving simulation (paper section V, where the vehicle
//! drives in Webots while APA-APF keeps optimising). Our own deterministic loop, so
//! anyone can reproduce and test it.
//!
//! Each cycle of `cycle_s` seconds:
//! 1. **Scripted events** whose time has come change the *true* world. They are
//!    also sent to the planner at once (the scenario announces them, as in the
//!    paper's "an obstacle is dropped on the plan"), except moves and removals of
//!    hidden obstacles the planner has not seen yet.
//! 2. **Sensing.** Obstacles of the true world the planner does not know (the
//!    `hidden` ones: parked cars, small objects not on the prior map) are revealed
//!    when any part of them enters the [`RangeSensor`] sector; each is sent as a
//!    [`WorldUpdate::Add`] and answered by reactive replanning
//!    ([`ApaApf::apply_update`]), whose latency and method are logged. Moving
//!    obstacles (the scenario's `[[moving]]`, on their true trajectories in the
//!    simulation's clock) are tracked while the sensor sees them: each sighting
//!    gives a pose and a velocity estimated from the sighting one cycle before, and
//!    the planner gets every tracked car predicted at constant velocity from its last
//!    sighting, in the plan's clock that starts now ([`ApaApf::set_traffic`]), with
//!    the vehicle's own speed and the goal's arrival window less the time driven.
//! 3. **Planning** for the cycle budget ([`PlanningBudget`]): whole GA generations
//!    (deterministic) or wall-clock seconds.
//! 4. **Driving.** The vehicle follows the current best plan for one cycle, pose by
//!    pose (perfect tracking of the plan's single-track states, `round(cycle_s / dt)`
//!    plan steps per cycle). Before each step the next pose is checked against the
//!    planner's world (a known obstacle: the plan ends there) and the true world (an
//!    unseen obstacle, or a moving one where it truly is then: status `collision`).
//!    The vehicle drives the plan's speed profile (a waiting car repeats its pose).
//!    With no step of a valid plan to take, a moving vehicle brakes at `max_brake`
//!    along the path it is on (the plan, or the rest of the last one driven; straight
//!    on past its end), checked against the true world as it goes; a vehicle at rest
//!    stands still for the cycle, and the log says why.
//! 5. **Re-rooting.** The planner's start moves to the vehicle's pose
//!    ([`ApaApf::set_start`]): the best plan keeps its undriven suffix if still
//!    valid, the bank paths are re-anchored ahead of the vehicle, the population
//!    is re-scored from there in the next generation.
//!
//! The run ends when the goal region is reached, at `max_time_s`, when the vehicle
//! has stood still for `stuck_cycles` cycles, or at a collision.
//!
//! Known simplifications: a new plan starts with the steering straight (the
//! rollout's initial state), so steering is continuous within a plan but may jump
//! where one plan replaces another; events take effect at cycle boundaries; the
//! sensor is not occluded by buildings.

mod run;
mod sensor;

pub use run::simulate;
pub use sensor::RangeSensor;

use crate::error::{require_positive, Error, Result};
use crate::optimize::ga::GaConfig;
use crate::planner::apa_apf::ApaApfConfig;
use crate::planner::rrt::RrtConfig;
use crate::planner::StopFlag;
use crate::vehicle::Vehicle;
use crate::world::Obstacle;
use serde::{Deserialize, Serialize};

/// How much planning each cycle gets.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "value")]
pub enum PlanningBudget {
    /// This many `solve` iterations (GA generations; the first after a re-root
    /// re-scores the population from the new start). Deterministic: one seed, one log.
    Generations(u64),
    /// This many seconds of wall-clock planning per cycle (demos; not reproducible).
    WallClock(f64),
}

/// Parameters of [`simulate`].
#[derive(Clone, Debug)]
pub struct SimConfig {
    /// Planning/control cycle (s); rounded to whole plan steps of the vehicle's `dt`.
    pub cycle_s: f64,
    pub budget: PlanningBudget,
    pub sensor: RangeSensor,
    /// Simulated time limit (s).
    pub max_time_s: f64,
    /// Standing still this many cycles in a row ends the run with status `stopped`.
    pub stuck_cycles: usize,
    /// The planner's settings. The default uses a population of 40 (not the paper's
    /// 200) so a generation fits a 0.2 s cycle on one core, and smaller RRT limits so a
    /// blocked world is recognised quickly.
    pub planner: ApaApfConfig,
    /// Log a plan every this many cycles (1: every cycle).
    pub plan_every_cycles: usize,
    /// Logged plans are thinned to points at least this far apart (m).
    pub plan_point_spacing_m: f64,
    /// Record wall-clock latencies. With `false` every `latency_ms` is `null`, so two
    /// runs in [`PlanningBudget::Generations`] mode give byte-identical JSON.
    pub record_timing: bool,
    /// Set from another thread (or a signal handler) to end the run at once with
    /// status `interrupted`; the log up to then is returned.
    pub stop: Option<StopFlag>,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            cycle_s: 0.2,
            budget: PlanningBudget::Generations(2),
            sensor: RangeSensor::default(),
            max_time_s: 300.0,
            stuck_cycles: 25,
            planner: default_planner(),
            plan_every_cycles: 1,
            plan_point_spacing_m: 2.0,
            record_timing: true,
            stop: None,
        }
    }
}

/// The default planner settings of the simulation (see [`SimConfig::planner`]), for
/// the paper car.
pub fn default_planner() -> ApaApfConfig {
    default_planner_for(&crate::vehicle::Vehicle::paper_car())
}

/// The simulation's planner settings with the prior-path margin scaled to `vehicle`
/// (as [`ApaApfConfig::for_vehicle`]).
pub fn default_planner_for(vehicle: &crate::vehicle::Vehicle) -> ApaApfConfig {
    let base = ApaApfConfig::for_vehicle(vehicle);
    ApaApfConfig {
        ga: GaConfig { population: 40, elites: 2, ..GaConfig::default() },
        rrt: RrtConfig { max_samples: 40_000, max_nodes: 10_000, ..base.rrt.clone() },
        ..base
    }
}

impl SimConfig {
    /// Checks every parameter; errors name the field.
    pub fn validate(&self) -> Result<()> {
        require_positive("cycle_s", self.cycle_s)?;
        require_positive("max_time_s", self.max_time_s)?;
        self.sensor.validate().map_err(|e| e.in_field("sensor"))?;
        match self.budget {
            PlanningBudget::Generations(0) => {
                return Err(Error::argument("budget", "needs at least 1 generation per cycle"))
            }
            PlanningBudget::WallClock(s) => {
                require_positive("budget", s)?;
            }
            PlanningBudget::Generations(_) => {}
        }
        if self.stuck_cycles == 0 {
            return Err(Error::argument("stuck_cycles", "must be at least 1"));
        }
        if self.plan_every_cycles == 0 {
            return Err(Error::argument("plan_every_cycles", "must be at least 1"));
        }
        if !(self.plan_point_spacing_m.is_finite() && self.plan_point_spacing_m >= 0.0) {
            return Err(Error::argument("plan_point_spacing_m", "must be finite and >= 0"));
        }
        self.planner.ga.validate().map_err(|e| e.in_field("planner.ga"))?;
        Ok(())
    }
}

/// How a simulation ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimStatus {
    /// The vehicle is in the goal region.
    Reached,
    /// The vehicle stood still `stuck_cycles` cycles (no valid plan, or the next pose
    /// would hit a known obstacle).
    Stopped,
    /// `max_time_s` passed.
    Timeout,
    /// The vehicle touched an obstacle the planner did not know (the sensor saw it
    /// too late) or one that appeared on top of it.
    Collision,
    /// [`SimConfig::stop`] was set.
    Interrupted,
}

impl SimStatus {
    pub fn as_str(self) -> &'static str {
        match self {
            SimStatus::Reached => "reached",
            SimStatus::Stopped => "stopped",
            SimStatus::Timeout => "timeout",
            SimStatus::Collision => "collision",
            SimStatus::Interrupted => "interrupted",
        }
    }
}

/// A scripted event as it was applied.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AppliedEvent {
    /// Simulation time it took effect (the first cycle boundary at or after its time).
    pub time: f64,
    /// The time the script gave.
    pub scheduled: f64,
    /// `add`, `move` or `remove`.
    pub action: String,
    pub id: u64,
    /// The obstacle after the event (for `add` and `move`), in the true world.
    pub obstacle: Option<Obstacle>,
    /// Whether the planner was told (not for unseen hidden obstacles).
    pub known_to_planner: bool,
    /// Set when the event could not be applied (e.g. its obstacle is gone).
    pub error: Option<String>,
}

/// One answer of the planner to a change: a world update (event or sensor) or a
/// re-root whose old plan suffix was no longer valid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimReplan {
    pub time: f64,
    /// `event add 7`, `sensor add 12`, `re-root`.
    pub cause: String,
    /// Wall-clock milliseconds until a valid plan existed (or the planner gave up);
    /// `null` when timing is off.
    pub latency_ms: Option<f64>,
    pub valid: bool,
    /// See `ReplanRecord::method`.
    pub method: String,
    /// Bank paths removed because they now collide.
    pub invalidated: usize,
}

/// The plan at one cycle (thinned), as driven from that cycle on.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimPlan {
    pub time: f64,
    /// `[x, y]` points (m).
    pub points: Vec<[f64; 2]>,
}

/// A moving obstacle the sensor saw at one cycle: where, and the velocity estimated
/// from its last two sightings one cycle apart.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimSighting {
    pub time: f64,
    pub id: u64,
    /// `[x, y, theta]` (m, rad).
    pub pose: [f64; 3],
    /// `[vx, vy]` (m/s).
    pub velocity: [f64; 2],
}

/// A hidden obstacle and when the sensor revealed it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HiddenObstacle {
    pub obstacle: Obstacle,
    pub revealed_at: Option<f64>,
}

/// The settings a log was made with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimSettings {
    /// The effective cycle (whole plan steps).
    pub cycle_s: f64,
    pub budget: PlanningBudget,
    pub sensor: RangeSensor,
    pub max_time_s: f64,
    pub stuck_cycles: usize,
    pub population: usize,
}

/// Everything a simulation did (sim.json).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimLog {
    pub scenario: String,
    pub seed: u64,
    pub settings: SimSettings,
    pub vehicle: Vehicle,
    /// `reached`, `stopped`, `timeout` or `collision`.
    pub status: SimStatus,
    /// Why it ended, in words.
    pub reason: String,
    /// Simulated seconds at the end.
    pub time_s: f64,
    pub cycles: usize,
    /// Metres driven.
    pub distance_m: f64,
    /// Cycles the vehicle stood still (no valid plan or a known obstacle ahead).
    pub stopped_cycles: usize,
    /// `[t, x, y, theta]` rows, one per driven plan step (and per cycle stood still).
    pub trajectory: Vec<[f64; 4]>,
    pub events: Vec<AppliedEvent>,
    pub replans: Vec<SimReplan>,
    pub plans: Vec<SimPlan>,
    pub hidden: Vec<HiddenObstacle>,
    /// Every sighting of a moving obstacle, cycle by cycle.
    pub sightings: Vec<SimSighting>,
    /// `[t, v]` rows: the vehicle's speed (m/s) at each row of `trajectory`.
    pub speeds: Vec<[f64; 2]>,
    /// Every obstacle of the true world at the end (for independent checks).
    pub final_obstacles: Vec<Obstacle>,
    /// Planner progress at the end: generations, evaluations, bank size, ...
    pub planner_progress: std::collections::BTreeMap<String, f64>,
}

impl SimLog {
    /// sim.json text (pretty-printed).
    pub fn to_json(&self) -> String {
        // Plain structs of numbers and strings; non-finite numbers become null.
        serde_json::to_string_pretty(self).expect("a simulation log always serializes")
    }
}
