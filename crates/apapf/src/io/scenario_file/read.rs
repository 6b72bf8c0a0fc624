//! From the schema structs to a validated scenario, events and hidden obstacles.

use super::schema::*;
use super::{Event, EventAction, ScenarioFile, ScenarioFormat};
use crate::error::{require_finite, Error, Result};
use crate::geometry::{vec2, Pose};
use crate::io::tree::Node;
use crate::scenario::{Scenario, Task};
use crate::vehicle::{Vehicle, DEFAULT_MAX_ACCEL, DEFAULT_MAX_BRAKE};
use crate::world::{Bounds, MoveTarget, MovingObstacle, Obstacle, ObstacleId, Trajectory, World, WorldUpdate};
use std::path::Path;

pub(super) fn vehicle_from_doc(doc: Option<VehicleDoc>) -> Result<Vehicle> {
    let Some(doc) = doc else {
        return Ok(Vehicle::paper_car());
    };
    let mut v = match &doc.preset {
        Some(name) => Vehicle::preset(name).map_err(|e| match e {
            Error::Invalid { reason, .. } => Error::argument("preset", reason),
            other => other,
        })?,
        None => {
            let need = |value: Option<f64>, f: &str| {
                value.ok_or_else(|| {
                    Error::argument(f, "missing required field (give a preset or every vehicle parameter)")
                })
            };
            Vehicle {
                name: "custom".into(),
                length: need(doc.length, "length")?,
                width: need(doc.width, "width")?,
                wheelbase: need(doc.wheelbase, "wheelbase")?,
                rear_overhang: need(doc.rear_overhang, "rear_overhang")?,
                max_steer: need(doc.max_steer, "max_steer")?,
                max_steer_rate: need(doc.max_steer_rate, "max_steer_rate")?,
                speed: need(doc.speed, "speed")?,
                dt: need(doc.dt, "dt")?,
                max_speed: None,
                max_accel: DEFAULT_MAX_ACCEL,
                max_brake: DEFAULT_MAX_BRAKE,
                max_lateral_accel: None,
            }
        }
    };
    let overridden =
        [doc.length, doc.width, doc.wheelbase, doc.rear_overhang, doc.max_steer, doc.max_steer_rate, doc.speed, doc.dt]
            .iter()
            .chain(&[doc.max_speed, doc.max_accel, doc.max_brake, doc.max_lateral_accel])
            .any(Option::is_some);
    if let Some(x) = doc.length {
        v.length = x;
    }
    if let Some(x) = doc.width {
        v.width = x;
    }
    if let Some(x) = doc.wheelbase {
        v.wheelbase = x;
    }
    if let Some(x) = doc.rear_overhang {
        v.rear_overhang = x;
    }
    if let Some(x) = doc.max_steer {
        v.max_steer = x;
    }
    if let Some(x) = doc.max_steer_rate {
        v.max_steer_rate = x;
    }
    if let Some(x) = doc.speed {
        v.speed = x;
    }
    if let Some(x) = doc.dt {
        v.dt = x;
    }
    if doc.max_speed.is_some() {
        v.max_speed = doc.max_speed;
    }
    if let Some(x) = doc.max_accel {
        v.max_accel = x;
    }
    if let Some(x) = doc.max_brake {
        v.max_brake = x;
    }
    if doc.max_lateral_accel.is_some() {
        v.max_lateral_accel = doc.max_lateral_accel;
    }
    match doc.name {
        Some(n) => v.name = n,
        // A modified preset is no longer that preset.
        None if overridden && doc.preset.is_some() => v.name = format!("{} (modified)", v.name),
        None => {}
    }
    v.validate()?;
    Ok(v)
}

pub(super) fn obstacles_from_docs(docs: &[ShapeDoc]) -> Result<Vec<Obstacle>> {
    let with_ids = docs.iter().filter(|d| d.id.is_some()).count();
    if with_ids != 0 && with_ids != docs.len() {
        let first = docs[0].id.is_some();
        let i = docs.iter().position(|d| d.id.is_some() != first).unwrap_or(0);
        return Err(Error::argument(
            format!("obstacles[{i}].id"),
            "either every obstacle has an id or none does (then they are numbered 1, 2, ...)",
        ));
    }
    let mut out = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let field = format!("obstacles[{i}]");
        let shape = d.to_shape(false).map_err(|e| e.in_field(&field))?;
        let id = d.id.unwrap_or(i as u64 + 1);
        if let Some(j) = out.iter().position(|o: &Obstacle| o.id.0 == id) {
            return Err(Error::argument(
                format!("{field}.id"),
                format!("duplicate obstacle id {id} (also used by obstacles[{j}])"),
            ));
        }
        out.push(Obstacle::new(id, shape));
    }
    Ok(out)
}

/// `[[hidden]]` obstacles: each needs its own `id`, unused by the map's obstacles and
/// by any event (a hidden obstacle is revealed, not added).
pub(super) fn hidden_from_docs(docs: &[ShapeDoc], obstacles: &[Obstacle], events: &[Event]) -> Result<Vec<Obstacle>> {
    let mut out: Vec<Obstacle> = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let field = format!("hidden[{i}]");
        let Some(id) = d.id else {
            return Err(Error::argument(
                format!("{field}.id"),
                "missing required field (every hidden obstacle needs an id)",
            ));
        };
        let shape = d.to_shape(false).map_err(|e| e.in_field(&field))?;
        let taken = obstacles.iter().any(|o| o.id.0 == id)
            || out.iter().any(|o| o.id.0 == id)
            || events.iter().any(|e| e.obstacle_id().0 == id);
        if taken {
            return Err(Error::argument(
                format!("{field}.id"),
                format!("id {id} is already used by an obstacle, an event or another hidden obstacle"),
            ));
        }
        out.push(Obstacle::new(id, shape));
    }
    Ok(out)
}

/// The world change an event (or a live update) describes, without its time.
pub(super) fn update_from_doc(d: &EventDoc) -> Result<WorldUpdate> {
    let id = ObstacleId(d.id);
    let has_shape = d.kind.is_some() || d.has_shape_fields();
    Ok(match d.action {
        ActionKind::Add => {
            if d.to.is_some() {
                return Err(Error::argument("to", "does not apply to an add event (give the shape instead)"));
            }
            EventAction::Add(Obstacle { id, shape: d.shape_doc().to_shape(false)? })
        }
        ActionKind::Move => match (d.to, has_shape) {
            (Some(_), true) => {
                return Err(Error::argument("to", "a move event takes either `to` or a new shape, not both"))
            }
            (None, false) => {
                return Err(Error::argument(
                    "to",
                    "missing required field for a move event (give `to = [x, y]` or a new shape)",
                ))
            }
            (Some(p), false) => {
                require_finite("to[0]", p[0])?;
                require_finite("to[1]", p[1])?;
                EventAction::Move { id, target: MoveTarget::To(vec2(p[0], p[1])) }
            }
            (None, true) => EventAction::Move { id, target: MoveTarget::Shape(d.shape_doc().to_shape(false)?) },
        },
        ActionKind::Remove => {
            if d.to.is_some() || has_shape {
                let f = if d.to.is_some() { "to" } else { "type" };
                return Err(Error::argument(f, "a remove event takes only time, action and id"));
            }
            EventAction::Remove { id }
        }
    })
}

pub(super) fn events_from_docs(docs: &[EventDoc], obstacles: &[Obstacle]) -> Result<Vec<Event>> {
    let mut events: Vec<(usize, Event)> = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let field = format!("events[{i}]");
        let at = |e: Error| e.in_field(&field);
        require_finite("time", d.time).map_err(at)?;
        if d.time < 0.0 {
            return Err(at(Error::argument(
                "time",
                format!("must be >= 0 seconds, got {}", crate::error::Num(d.time)),
            )));
        }
        let action = update_from_doc(d).map_err(at)?;
        events.push((i, Event { time: d.time, action }));
    }
    events.sort_by(|a, b| a.1.time.total_cmp(&b.1.time));
    // Replay ids in time order so every event refers to an obstacle that exists then.
    let mut live: std::collections::HashSet<ObstacleId> = obstacles.iter().map(|o| o.id).collect();
    for (i, e) in &events {
        let id = e.obstacle_id();
        let field = format!("events[{i}].id");
        match e.action {
            EventAction::Add(_) => {
                if !live.insert(id) {
                    return Err(Error::argument(field, format!("obstacle {id} already exists at time {} s", e.time)));
                }
            }
            EventAction::Move { .. } => {
                if !live.contains(&id) {
                    return Err(Error::argument(
                        field,
                        format!("no obstacle {id} exists at time {} s to move", e.time),
                    ));
                }
            }
            EventAction::Remove { .. } => {
                if !live.remove(&id) {
                    return Err(Error::argument(
                        field,
                        format!("no obstacle {id} exists at time {} s to remove", e.time),
                    ));
                }
            }
        }
    }
    Ok(events.into_iter().map(|(_, e)| e).collect())
}

/// `[[moving]]` obstacles; an obstacle without an `id` gets the next one free after
/// every static and hidden obstacle's.
pub(super) fn moving_from_docs(docs: &[MovingDoc], taken: &[Obstacle]) -> Result<Vec<MovingObstacle>> {
    let mut next = taken.iter().map(|o| o.id.0 + 1).max().unwrap_or(1);
    let mut out: Vec<MovingObstacle> = Vec::with_capacity(docs.len());
    for (i, d) in docs.iter().enumerate() {
        let field = format!("moving[{i}]");
        let shape = d.shape.to_shape(false).map_err(|e| e.in_field(&format!("{field}.shape")))?;
        let trajectory =
            match (&d.waypoints, d.start, d.velocity) {
                (Some(w), None, None) => Trajectory::Waypoints(w.clone()),
                (None, Some(start), Some(velocity)) => Trajectory::ConstantVelocity { start, velocity },
                _ => return Err(Error::argument(
                    field,
                    "give either waypoints = [[t, x, y, theta], ...] or start = [x, y, theta] with velocity = [vx, vy]",
                )),
            };
        let id = d.id.unwrap_or_else(|| {
            next += 1;
            next - 1
        });
        if taken.iter().any(|o| o.id.0 == id) || out.iter().any(|m| m.id.0 == id) {
            return Err(Error::argument(format!("{field}.id"), format!("id {id} is already used by another obstacle")));
        }
        out.push(MovingObstacle::new(id, shape, trajectory).map_err(|e| e.in_field(&field))?);
    }
    Ok(out)
}

pub(super) fn default_name(origin: &str) -> String {
    Path::new(origin)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "scenario".to_string())
}

pub(super) fn doc_to_scenario_file(doc: ScenarioDoc, origin: &str) -> Result<ScenarioFile> {
    let vehicle = vehicle_from_doc(doc.vehicle).map_err(|e| e.in_field("vehicle"))?;
    let obstacles = obstacles_from_docs(&doc.obstacles)?;
    let events = events_from_docs(&doc.events, &obstacles)?;
    let hidden = hidden_from_docs(&doc.hidden, &obstacles, &events)?;
    let bounds = Bounds { min: doc.bounds.min, max: doc.bounds.max };
    let taken: Vec<Obstacle> = obstacles.iter().chain(&hidden).cloned().collect();
    let moving = moving_from_docs(&doc.moving, &taken)?;
    let mut world = World::new(bounds, obstacles)?;
    world.set_moving(moving)?;
    let task = Task { start: Pose::new(doc.start.x, doc.start.y, doc.start.theta), goal: doc.goal };
    let name = doc.name.unwrap_or_else(|| default_name(origin));
    let scenario = Scenario::new(name, world, vehicle, task)?;
    Ok(ScenarioFile { scenario, events, hidden })
}

pub(super) fn line_col(text: &str, byte: usize) -> (usize, usize) {
    // Spans are byte offsets; never slice inside a UTF-8 character.
    let mut end = byte.min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    let before = &text[..end];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

pub(super) fn parse_tree(text: &str, format: ScenarioFormat, origin: &str) -> Result<Node> {
    let node: Node = match format {
        ScenarioFormat::Toml => toml::from_str(text).map_err(|e| {
            let place = e
                .span()
                .map(|s| {
                    let (l, c) = line_col(text, s.start);
                    format!(" at line {l}, column {c}")
                })
                .unwrap_or_default();
            Error::invalid(origin, "", format!("TOML syntax error{place}: {}", e.message().trim()))
        })?,
        ScenarioFormat::Json => {
            serde_json::from_str(text).map_err(|e| Error::invalid(origin, "", format!("JSON syntax error: {e}")))?
        }
    };
    if !matches!(node, Node::Map(_)) {
        return Err(Error::invalid(
            origin,
            "",
            "the document must be a table (TOML) or an object (JSON) of scenario fields",
        ));
    }
    Ok(node)
}
