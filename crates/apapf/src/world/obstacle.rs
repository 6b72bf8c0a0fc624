use crate::geometry::Shape;
use serde::{Deserialize, Serialize};

/// Stable identifier of an obstacle: survives additions and removals of others, so
/// a repulsive weight or a scripted event can refer to "obstacle 7".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ObstacleId(pub u64);

impl std::fmt::Display for ObstacleId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A static obstacle: its id and its shape.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    pub id: ObstacleId,
    #[serde(flatten)]
    pub shape: Shape,
}

impl Obstacle {
    pub fn new(id: u64, shape: Shape) -> Self {
        Obstacle { id: ObstacleId(id), shape }
    }
}
