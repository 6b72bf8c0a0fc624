//! From a scenario (and its events) to the schema structs.

use super::schema::*;
use super::{Event, EventAction};
use crate::scenario::Scenario;
use crate::vehicle::Vehicle;
use crate::world::MoveTarget;
use crate::world::{MovingObstacle, Obstacle, Trajectory};

pub(super) fn vehicle_doc(v: &Vehicle) -> Option<VehicleDoc> {
    if let Ok(p) = Vehicle::preset(&v.name) {
        if p == *v {
            return Some(VehicleDoc { preset: Some(v.name.clone()), ..VehicleDoc::default() });
        }
    }
    Some(VehicleDoc {
        preset: None,
        name: Some(v.name.clone()),
        length: Some(v.length),
        width: Some(v.width),
        wheelbase: Some(v.wheelbase),
        rear_overhang: Some(v.rear_overhang),
        max_steer: Some(v.max_steer),
        max_steer_rate: Some(v.max_steer_rate),
        speed: Some(v.speed),
        dt: Some(v.dt),
        max_speed: v.max_speed,
        max_accel: Some(v.max_accel),
        max_brake: Some(v.max_brake),
        max_lateral_accel: v.max_lateral_accel,
    })
}

pub(super) fn event_doc(e: &Event) -> EventDoc {
    let mut d = EventDoc {
        time: e.time,
        action: ActionKind::Remove,
        id: e.obstacle_id().0,
        to: None,
        kind: None,
        center: None,
        radius: None,
        size: None,
        angle: None,
        points: None,
        parts: None,
    };
    let shape = match &e.action {
        EventAction::Add(o) => {
            d.action = ActionKind::Add;
            Some(&o.shape)
        }
        EventAction::Move { target: MoveTarget::To(p), .. } => {
            d.action = ActionKind::Move;
            d.to = Some([p.x, p.y]);
            None
        }
        EventAction::Move { target: MoveTarget::Shape(s), .. } => {
            d.action = ActionKind::Move;
            Some(s)
        }
        EventAction::Remove { .. } => None,
    };
    if let Some(s) = shape {
        let sd = ShapeDoc::from_shape(None, s);
        d.kind = sd.kind;
        d.center = sd.center;
        d.radius = sd.radius;
        d.size = sd.size;
        d.angle = sd.angle;
        d.points = sd.points;
        d.parts = sd.parts;
    }
    d
}

pub(super) fn to_doc(s: &Scenario, events: &[Event], hidden: &[Obstacle]) -> ScenarioDoc {
    let b = s.world.bounds();
    ScenarioDoc {
        name: Some(s.name.clone()),
        bounds: BoundsDoc { min: b.min, max: b.max },
        vehicle: vehicle_doc(&s.problem.vehicle),
        start: StartDoc { x: s.problem.task.start.x, y: s.problem.task.start.y, theta: s.problem.task.start.theta },
        goal: s.problem.task.goal.clone(),
        obstacles: s.world.obstacles().iter().map(|o| ShapeDoc::from_shape(Some(o.id.0), &o.shape)).collect(),
        events: events.iter().map(event_doc).collect(),
        hidden: hidden.iter().map(|o| ShapeDoc::from_shape(Some(o.id.0), &o.shape)).collect(),
        moving: s.world.moving().iter().map(moving_doc).collect(),
    }
}

fn moving_doc(m: &MovingObstacle) -> MovingDoc {
    let (waypoints, start, velocity) = match &m.trajectory {
        Trajectory::Waypoints(w) => (Some(w.clone()), None, None),
        Trajectory::ConstantVelocity { start, velocity } => (None, Some(*start), Some(*velocity)),
    };
    MovingDoc { id: Some(m.id.0), shape: ShapeDoc::from_shape(None, &m.shape), waypoints, start, velocity }
}
