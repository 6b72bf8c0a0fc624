//! Planners, shaped like OMPL's: `solve(termination)` is resumable, `best()` gives
//! the best plan so far, `progress()` named progress values.
//!
//! - [`rollout`]: one APF rollout through the transfer function (paper section II).
//! - [`naive`]: naive APF (eq. 2).
//! - [`rrt`]: RRT with elliptic sampling limits, RRT*, Informed RRT*, shortcutting.
//! - [`apa_apf`]: the anytime APA-APF planner (sections III-IV).
//! - [`route`]: shortest routes on the clearance map, a prior-path source.
//! - [`prior`]: choosing the prior-path source (`--prior auto|grid|rrt|rrt-connect`).
//! - [`diagnosis`]: proving a goal unreachable, or the start blocked, before planning.
//! - [`speed_profile`]: when the vehicle is where along a path, among moving obstacles.

pub mod anytime;
pub mod apa_apf;
pub mod background;
pub mod diagnosis;
pub mod naive;
pub mod prior;
pub mod registry;
pub mod repair;
pub mod replanning;
pub mod rollout;
pub mod route;
pub mod rrt;
pub mod speed_profile;

mod plan;
mod status;
mod termination;

pub use plan::Plan;
pub use status::{Status, STATUS_NAMES};
pub use termination::{StopFlag, Termination, TerminationState};

use crate::geometry::Vec2;
use std::collections::BTreeMap;

/// Named progress values (OMPL's "progress properties"), e.g. `best cost`,
/// `generations`, `evaluations`, `collision checks`.
pub type Progress = BTreeMap<String, f64>;

/// Called with every new best plan the moment a planner has it, from inside `solve`
/// (see [`Planner::set_plan_listener`]).
pub type PlanListener = Box<dyn FnMut(&Plan) + Send>;

/// Called with each new progress record (see [`apa_apf::ApaApf::set_on_improvement`]).
pub type ImprovementListener = Box<dyn FnMut(&ProgressRecord) + Send>;

/// One point of a planner's anytime curve (progress.csv, Fig. 11): written when
/// the best plan improves and after each iteration (a GA generation).
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressRecord {
    /// Seconds of solving so far (summed over `solve` calls).
    pub time_s: f64,
    pub generation: u64,
    pub evaluations: u64,
    /// Infinite before the first valid plan.
    pub best_cost: f64,
    /// Length, safety and smoothness terms of the best plan.
    pub objectives: [f64; 3],
    pub bank_size: usize,
}

/// The interface every planner implements.
pub trait Planner: Send {
    /// Short name used on the command line and in logs (`naive-apf`, `rrt`, ...).
    fn name(&self) -> &str;
    /// Runs until `termination` holds; calling again continues from where it stopped.
    fn solve(&mut self, termination: &Termination) -> Status;
    /// The best plan found so far, if any.
    fn best(&self) -> Option<Plan>;
    /// Forgets everything found so far (the next `solve` starts afresh).
    fn clear(&mut self);
    /// Current progress values.
    fn progress(&self) -> Progress;
    /// The search tree to draw as `[parent, child]` segments, if the planner has one
    /// (RRT family: the latest tree); empty otherwise.
    fn tree_edges(&self) -> Vec<[Vec2; 2]> {
        Vec::new()
    }
    /// A handle to send world updates from other threads, also while the planner
    /// runs in the background, if the planner reacts to them (APA-APF); `None` else.
    fn update_sender(&self) -> Option<crate::world::WorldUpdateSender> {
        None
    }
    /// Why the last status holds, when the planner knows more than the status says
    /// (`unreachable`: the free-space component sizes; `blocked_start`: how far the
    /// car got).
    fn status_detail(&self) -> Option<String> {
        None
    }
    /// The prior paths the planner holds now (APA-APF: its bank, shortest first), to
    /// show what was tried; empty for planners without prior paths.
    fn prior_paths(&self) -> Vec<Vec<Vec2>> {
        Vec::new()
    }
    /// The anytime curve so far (empty for planners that do not record one).
    fn history(&self) -> &[ProgressRecord] {
        &[]
    }
    /// Installs (or with `None` removes) a listener for new best plans, so a caller
    /// running `solve` on another thread can publish them at once instead of when
    /// `solve` returns (the background planner does: a plan after a world update is
    /// then readable within milliseconds). Planners without the hook ignore it.
    fn set_plan_listener(&mut self, _listener: Option<PlanListener>) {}
}
