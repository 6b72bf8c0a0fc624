//! Changes to a world while planners run on it (paper section V: obstacles that
//! appear or move). Scenario-file events and live updates use the same type.

use super::{Obstacle, ObstacleId, World};
use crate::error::{Error, Result};
use crate::geometry::{Shape, Vec2};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// One change to a world.
#[derive(Clone, Debug, PartialEq)]
pub enum WorldUpdate {
    /// A new obstacle appears (its id must not exist yet).
    Add(Obstacle),
    /// An existing obstacle moves.
    Move { id: ObstacleId, target: MoveTarget },
    /// An existing obstacle disappears.
    Remove { id: ObstacleId },
}

/// Where a moved obstacle goes.
#[derive(Clone, Debug, PartialEq)]
pub enum MoveTarget {
    /// Translate the shape so its reference point ([`Shape::center`]) lands here.
    To(Vec2),
    /// Replace the shape entirely (a move, a turn or a resize).
    Shape(Shape),
}

impl WorldUpdate {
    /// The obstacle this update is about.
    pub fn obstacle_id(&self) -> ObstacleId {
        match self {
            WorldUpdate::Add(o) => o.id,
            WorldUpdate::Move { id, .. } | WorldUpdate::Remove { id } => *id,
        }
    }

    /// Short description for logs (`add 7`, `move 7`, `remove 7`).
    pub fn describe(&self) -> String {
        match self {
            WorldUpdate::Add(o) => format!("add {}", o.id),
            WorldUpdate::Move { id, .. } => format!("move {id}"),
            WorldUpdate::Remove { id } => format!("remove {id}"),
        }
    }

    /// Applies the update to `world`.
    ///
    /// # Errors
    /// When the id is missing (move/remove) or already present (add), or the new
    /// shape is invalid; the world is then unchanged.
    pub fn apply(&self, world: &mut World) -> Result<()> {
        match self {
            WorldUpdate::Add(o) => world.add(o.clone()),
            WorldUpdate::Remove { id } => world.remove(*id).map(|_| ()),
            WorldUpdate::Move { id, target } => {
                let shape = match target {
                    MoveTarget::Shape(s) => s.clone(),
                    MoveTarget::To(p) => {
                        let i = world
                            .index_of(*id)
                            .ok_or_else(|| Error::argument("id", format!("no obstacle with id {id}")))?;
                        let s = &world.obstacles()[i].shape;
                        s.translated(*p - s.center())
                    }
                };
                world.set_shape(*id, shape)
            }
        }
    }
}

#[derive(Default)]
struct UpdateInbox {
    queue: Mutex<Vec<WorldUpdate>>,
    pending: AtomicBool,
}

/// Sends world updates to a planner from any thread, also while it solves.
#[derive(Clone, Default)]
pub struct WorldUpdateSender(Arc<UpdateInbox>);

impl WorldUpdateSender {
    /// Queues `update`; the planner applies queued updates in order.
    pub fn send(&self, update: WorldUpdate) {
        let mut q = self.0.queue.lock().unwrap_or_else(|e| e.into_inner());
        q.push(update);
        self.0.pending.store(true, Ordering::SeqCst);
    }

    /// Every queued update, oldest first; the queue is empty afterwards.
    pub fn take(&self) -> Vec<WorldUpdate> {
        let mut q = self.0.queue.lock().unwrap_or_else(|e| e.into_inner());
        self.0.pending.store(false, Ordering::SeqCst);
        std::mem::take(&mut *q)
    }

    /// Whether updates are queued (cheap: long work polls it).
    pub fn pending(&self) -> bool {
        self.0.pending.load(Ordering::Relaxed)
    }
}
