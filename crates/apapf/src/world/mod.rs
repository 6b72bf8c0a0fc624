//! The planning world: rectangular bounds and obstacles with stable ids, with the
//! collision, clearance and nearest-point queries every planner and the evaluator
//! share. A parry BVH over obstacle AABBs keeps query cost independent of the number
//! of far-away obstacles.

pub mod clearance;
mod distance_transform;
mod model;
mod obstacle;
mod update;

pub use clearance::{ClearanceMap, ClearanceUpdate};
pub use model::{Bounds, Neighbourhood, Proximity, World};
pub use obstacle::{Obstacle, ObstacleId};
pub use update::{MoveTarget, WorldUpdate, WorldUpdateSender};
