//! The planning world: rectangular bounds, obstacles with stable ids and obstacles
//! moving in time, with the collision, clearance and nearest-point queries every
//! planner and the evaluator share. A parry BVH over obstacle AABBs keeps query cost independent of the number
//! of far-away obstacles.

pub mod clearance;
mod distance_transform;
mod model;
mod moving;
mod obstacle;
mod update;

pub use clearance::{ClearanceMap, ClearanceUpdate};
pub use model::{Bounds, Neighbourhood, Proximity, World};
pub use moving::{MovingObstacle, Trajectory};
pub use obstacle::{Obstacle, ObstacleId};
pub use update::{MoveTarget, WorldUpdate, WorldUpdateSender};
