//! # apapf — Adaptive motion planning with Artificial Potential Fields using a prior path
//!
//! Pure Rust core of the APA-APF planner (Amiryan & Jamzad): an artificial potential
//! field (paper eq. 2) whose local minima are removed by a *directive force* along a
//! prior path (eq. 3-5) found by RRT with elliptic sampling limits, with force weights
//! tuned by a genetic algorithm (section IV).
//!
//! Module map (one concept per module):
//! - [`geometry`]: vectors, poses, obstacle shapes, the vehicle footprint.
//! - [`world`]: bounds and obstacles with stable ids, collision / clearance queries.
//! - [`vehicle`]: kinematic single-track model and the paper's transfer function.
//! - [`field`]: attractive, repulsive and directive forces.
//! - [`planner`]: rollout, naive APF, RRT family, APA-APF, terminations.
//! - [`optimize`]: the one evaluator, the prior-path bank, the genetic algorithm.
//! - [`problem`]: vehicle + task + objective, and the validity checker.
//! - [`scenario`]: scenario = world + problem, and the built-in scenarios.
//! - [`io`]: scenario files, MovingAI maps, ROS map_server maps.
//! - [`sim`]: closed-loop driving simulation.

pub mod error;
pub mod field;
pub mod geometry;
pub mod io;
pub mod optimize;
pub mod planner;
pub mod problem;
pub mod scenario;
pub mod sim;
pub mod vehicle;
pub mod world;

pub use error::{Error, Result};
