//! Scenario files: one schema, written as TOML or JSON (docs/scenario-format.md).
//!
//! Reading goes text -> [`Node`] tree (syntax errors, with line and column) -> schema
//! structs (field errors, with a dotted path) -> validated [`Scenario`] (semantic
//! errors: sizes, polygons, start/goal placement, ids). Any error rejects the whole
//! file with one message `FILE: FIELD: REASON`; nothing half-loaded escapes.
//!
//! Scripted events (obstacles that appear, move or vanish at a time, for the driving
//! simulation) are not part of [`Scenario`]; they travel next to it in
//! [`ScenarioFile`].

use super::atomic::write_atomic;
use super::tree::{from_node, Node};
use crate::error::{require_finite, Error, Result};
use crate::geometry::{vec2, Pose, Shape};
use crate::scenario::{GoalRegion, Scenario, Task};
use crate::vehicle::Vehicle;
pub use crate::world::MoveTarget;
use crate::world::{Bounds, Obstacle, ObstacleId, World, WorldUpdate};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The two spellings of the schema.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScenarioFormat {
    Toml,
    Json,
}

impl ScenarioFormat {
    /// Format from the file extension (`.toml` or `.json`, any case).
    ///
    /// # Errors
    /// [`Error::Invalid`] naming the file when the extension is neither.
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("toml") => Ok(ScenarioFormat::Toml),
            Some("json") => Ok(ScenarioFormat::Json),
            _ => Err(Error::invalid(
                path.display().to_string(),
                "",
                "unknown scenario file type: the extension must be .toml or .json",
            )),
        }
    }
}

/// A scenario together with its scripted events (sorted by time, stable) and its
/// hidden obstacles.
#[derive(Clone, Debug)]
pub struct ScenarioFile {
    pub scenario: Scenario,
    pub events: Vec<Event>,
    /// Obstacles of the true world that are not on the planner's map (`[[hidden]]`):
    /// the closed-loop simulation reveals each one when the vehicle's sensor sees it.
    /// Planning without simulation ignores them.
    pub hidden: Vec<Obstacle>,
}

/// A scripted world change at simulation time `time` (seconds from the start).
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub time: f64,
    pub action: EventAction,
}

/// What an [`Event`] does: a [`WorldUpdate`] (the same type planners take live).
pub type EventAction = WorldUpdate;

impl Event {
    /// The obstacle this event is about.
    pub fn obstacle_id(&self) -> ObstacleId {
        self.action.obstacle_id()
    }

    /// Applies the event to `world`.
    ///
    /// # Errors
    /// When the id is missing (move/remove) or already present (add).
    pub fn apply(&self, world: &mut World) -> Result<()> {
        self.action.apply(world)
    }
}

// ---------------------------------------------------------------------------
// The schema as written in files.

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    bounds: BoundsDoc,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    vehicle: Option<VehicleDoc>,
    start: StartDoc,
    goal: GoalRegion,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    obstacles: Vec<ShapeDoc>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    events: Vec<EventDoc>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    hidden: Vec<ShapeDoc>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BoundsDoc {
    min: [f64; 2],
    max: [f64; 2],
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StartDoc {
    x: f64,
    y: f64,
    theta: f64,
}

/// A preset, full parameters, or a preset with some parameters overridden.
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct VehicleDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    preset: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    name: Option<String>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    length: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    width: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    wheelbase: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rear_overhang: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_steer: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    max_steer_rate: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    speed: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    dt: Option<f64>,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "snake_case")]
enum ShapeKind {
    Circle,
    Rectangle,
    Polygon,
    Compound,
}

impl ShapeKind {
    fn name(self) -> &'static str {
        match self {
            ShapeKind::Circle => "circle",
            ShapeKind::Rectangle => "rectangle",
            ShapeKind::Polygon => "polygon",
            ShapeKind::Compound => "compound",
        }
    }

    fn fields(self) -> &'static [&'static str] {
        match self {
            ShapeKind::Circle => &["center", "radius"],
            ShapeKind::Rectangle => &["center", "size", "angle"],
            ShapeKind::Polygon => &["points"],
            ShapeKind::Compound => &["parts"],
        }
    }
}

/// An obstacle (with optional `id`) or a part of a compound obstacle (no `id`).
#[derive(Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ShapeDoc {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    id: Option<u64>,
    #[serde(rename = "type")]
    kind: Option<ShapeKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    points: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    parts: Option<Vec<ShapeDoc>>,
}

#[derive(Serialize, Deserialize, Clone, Copy, PartialEq, Eq, Debug)]
#[serde(rename_all = "snake_case")]
enum ActionKind {
    Add,
    Move,
    Remove,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EventDoc {
    time: f64,
    action: ActionKind,
    id: u64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<[f64; 2]>,
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    kind: Option<ShapeKind>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    center: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    radius: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    size: Option<[f64; 2]>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    angle: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    points: Option<Vec<[f64; 2]>>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    parts: Option<Vec<ShapeDoc>>,
}

impl EventDoc {
    fn has_shape_fields(&self) -> bool {
        self.center.is_some()
            || self.radius.is_some()
            || self.size.is_some()
            || self.angle.is_some()
            || self.points.is_some()
            || self.parts.is_some()
    }

    fn shape_doc(&self) -> ShapeDoc {
        ShapeDoc {
            id: None,
            kind: self.kind,
            center: self.center,
            radius: self.radius,
            size: self.size,
            angle: self.angle,
            points: self.points.clone(),
            parts: self.parts.as_ref().map(|p| p.iter().map(ShapeDoc::clone_fields).collect()),
        }
    }
}

impl ShapeDoc {
    fn clone_fields(&self) -> ShapeDoc {
        ShapeDoc {
            id: self.id,
            kind: self.kind,
            center: self.center,
            radius: self.radius,
            size: self.size,
            angle: self.angle,
            points: self.points.clone(),
            parts: self.parts.as_ref().map(|p| p.iter().map(ShapeDoc::clone_fields).collect()),
        }
    }

    fn present_fields(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.center.is_some() {
            v.push("center");
        }
        if self.radius.is_some() {
            v.push("radius");
        }
        if self.size.is_some() {
            v.push("size");
        }
        if self.angle.is_some() {
            v.push("angle");
        }
        if self.points.is_some() {
            v.push("points");
        }
        if self.parts.is_some() {
            v.push("parts");
        }
        v
    }

    /// The shape described by these fields, validated. Errors name fields relative
    /// to this table. `nested` is true for compound parts (no compound inside).
    fn to_shape(&self, nested: bool) -> Result<Shape> {
        let kind = self.kind.ok_or_else(|| {
            Error::argument("type", "missing required field (one of: circle, rectangle, polygon, compound)")
        })?;
        for f in self.present_fields() {
            if !kind.fields().contains(&f) {
                return Err(Error::argument(
                    f,
                    format!(
                        "does not apply to a {} (a {} has: {})",
                        kind.name(),
                        kind.name(),
                        kind.fields().join(", ")
                    ),
                ));
            }
        }
        let missing = |f: &str| Error::argument(f, format!("missing required field for a {}", kind.name()));
        let shape = match kind {
            ShapeKind::Circle => Shape::Circle {
                center: self.center.ok_or_else(|| missing("center"))?,
                radius: self.radius.ok_or_else(|| missing("radius"))?,
            },
            ShapeKind::Rectangle => Shape::Rectangle {
                center: self.center.ok_or_else(|| missing("center"))?,
                size: self.size.ok_or_else(|| missing("size"))?,
                angle: self.angle.unwrap_or(0.0),
            },
            ShapeKind::Polygon => Shape::Polygon { points: self.points.clone().ok_or_else(|| missing("points"))? },
            ShapeKind::Compound => {
                if nested {
                    return Err(Error::argument("type", "a compound part cannot itself be a compound"));
                }
                let docs = self.parts.as_ref().ok_or_else(|| missing("parts"))?;
                let mut parts = Vec::with_capacity(docs.len());
                for (i, d) in docs.iter().enumerate() {
                    let field = format!("parts[{i}]");
                    if d.id.is_some() {
                        return Err(Error::argument(format!("{field}.id"), "a compound part has no id of its own"));
                    }
                    parts.push(d.to_shape(true).map_err(|e| e.in_field(&field))?);
                }
                Shape::Compound { parts }
            }
        };
        shape.validate()?;
        Ok(shape)
    }

    fn from_shape(id: Option<u64>, shape: &Shape) -> ShapeDoc {
        let mut d = ShapeDoc { id, ..ShapeDoc::default() };
        match shape {
            Shape::Circle { center, radius } => {
                d.kind = Some(ShapeKind::Circle);
                d.center = Some(*center);
                d.radius = Some(*radius);
            }
            Shape::Rectangle { center, size, angle } => {
                d.kind = Some(ShapeKind::Rectangle);
                d.center = Some(*center);
                d.size = Some(*size);
                d.angle = Some(*angle);
            }
            Shape::Polygon { points } => {
                d.kind = Some(ShapeKind::Polygon);
                d.points = Some(points.clone());
            }
            Shape::Compound { parts } => {
                d.kind = Some(ShapeKind::Compound);
                d.parts = Some(parts.iter().map(|p| ShapeDoc::from_shape(None, p)).collect());
            }
        }
        d
    }
}

// ---------------------------------------------------------------------------
// Document -> scenario.

fn vehicle_from_doc(doc: Option<VehicleDoc>) -> Result<Vehicle> {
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
            }
        }
    };
    let overridden =
        [doc.length, doc.width, doc.wheelbase, doc.rear_overhang, doc.max_steer, doc.max_steer_rate, doc.speed, doc.dt]
            .iter()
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
    match doc.name {
        Some(n) => v.name = n,
        // A modified preset is no longer that preset.
        None if overridden && doc.preset.is_some() => v.name = format!("{} (modified)", v.name),
        None => {}
    }
    v.validate()?;
    Ok(v)
}

fn obstacles_from_docs(docs: &[ShapeDoc]) -> Result<Vec<Obstacle>> {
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
fn hidden_from_docs(docs: &[ShapeDoc], obstacles: &[Obstacle], events: &[Event]) -> Result<Vec<Obstacle>> {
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
fn update_from_doc(d: &EventDoc) -> Result<WorldUpdate> {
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

fn events_from_docs(docs: &[EventDoc], obstacles: &[Obstacle]) -> Result<Vec<Event>> {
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

fn default_name(origin: &str) -> String {
    Path::new(origin)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "scenario".to_string())
}

fn doc_to_scenario_file(doc: ScenarioDoc, origin: &str) -> Result<ScenarioFile> {
    let vehicle = vehicle_from_doc(doc.vehicle).map_err(|e| e.in_field("vehicle"))?;
    let obstacles = obstacles_from_docs(&doc.obstacles)?;
    let events = events_from_docs(&doc.events, &obstacles)?;
    let hidden = hidden_from_docs(&doc.hidden, &obstacles, &events)?;
    let bounds = Bounds { min: doc.bounds.min, max: doc.bounds.max };
    let world = World::new(bounds, obstacles)?;
    let task = Task { start: Pose::new(doc.start.x, doc.start.y, doc.start.theta), goal: doc.goal };
    let name = doc.name.unwrap_or_else(|| default_name(origin));
    let scenario = Scenario::new(name, world, vehicle, task)?;
    Ok(ScenarioFile { scenario, events, hidden })
}

fn line_col(text: &str, byte: usize) -> (usize, usize) {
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

fn parse_tree(text: &str, format: ScenarioFormat, origin: &str) -> Result<Node> {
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

// ---------------------------------------------------------------------------
// Public API.

/// Parses a scenario file's text, keeping its events.
///
/// # Arguments
/// * `origin` - the name used in error messages (usually the file path); its stem is
///   the scenario name when the file has no `name`.
///
/// # Errors
/// [`Error::Invalid`] `origin: field: reason` for syntax errors, schema errors
/// (missing / unknown field, wrong type, NaN or infinite number) and semantic errors
/// (non-positive size, bad polygon, start or goal outside the bounds or in an
/// obstacle, unknown vehicle preset, duplicate id, inconsistent events).
pub fn parse_scenario_file_str(text: &str, format: ScenarioFormat, origin: &str) -> Result<ScenarioFile> {
    let node = parse_tree(text, format, origin)?;
    let doc: ScenarioDoc = from_node(&node).map_err(|e| Error::invalid(origin, e.field(), e.reason))?;
    doc_to_scenario_file(doc, origin).map_err(|e| e.in_source(origin))
}

/// Parses one live world update: an `[[events]]` table of the scenario format
/// without its `time`, as TOML or JSON text, e.g.
/// `{"action": "add", "id": 7, "type": "circle", "center": [5, 5], "radius": 1}`.
/// Whether the id exists is checked when the update is applied, not here.
///
/// # Errors
/// [`Error::Invalid`] `origin: field: reason` as for scenario files; a `time` field
/// is rejected (a live update applies when it is sent).
pub fn parse_world_update_str(text: &str, format: ScenarioFormat, origin: &str) -> Result<WorldUpdate> {
    let node = parse_tree(text, format, origin)?;
    let Node::Map(mut fields) = node else {
        return Err(Error::invalid(origin, "", "a world update must be a table of fields (action, id, shape)"));
    };
    if fields.iter().any(|(k, _)| k == "time") {
        return Err(Error::invalid(origin, "time", "a live update applies when it is sent; remove `time`"));
    }
    fields.push(("time".to_string(), Node::Float(0.0)));
    let node = Node::Map(fields);
    let doc: EventDoc = from_node(&node).map_err(|e| Error::invalid(origin, e.field(), e.reason))?;
    update_from_doc(&doc).map_err(|e| e.in_source(origin))
}

/// Parses a scenario file's text; events, if any, are dropped (see
/// [`parse_scenario_file_str`] to keep them).
pub fn parse_scenario_str(text: &str, format: ScenarioFormat, origin: &str) -> Result<Scenario> {
    parse_scenario_file_str(text, format, origin).map(|f| f.scenario)
}

/// Loads a `.toml` or `.json` scenario file with its events.
///
/// # Errors
/// [`Error::Io`] when the file cannot be read; otherwise as [`parse_scenario_file_str`],
/// with the path as origin.
pub fn load_scenario_file_with_events(path: &Path) -> Result<ScenarioFile> {
    let format = ScenarioFormat::from_path(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_scenario_file_str(&text, format, &path.display().to_string())
}

/// Loads a `.toml` or `.json` scenario file (events are dropped; planners do not use
/// them).
///
/// # Example
/// ```no_run
/// let s = apapf::io::load_scenario_file(std::path::Path::new("scene.toml"))?;
/// println!("{}: {} obstacles", s.name, s.world.obstacles().len());
/// # Ok::<(), apapf::Error>(())
/// ```
pub fn load_scenario_file(path: &Path) -> Result<Scenario> {
    load_scenario_file_with_events(path).map(|f| f.scenario)
}

/// Parses a vehicle table as in scenario files (`preset` and / or every parameter):
/// the document's `[vehicle]` table when it has one (so a scenario file serves
/// too), else the whole document.
///
/// # Errors
/// [`Error::Invalid`] `origin: vehicle.field: reason` for syntax errors, unknown or
/// missing fields, an unknown preset or an invalid parameter.
pub fn parse_vehicle_str(text: &str, format: ScenarioFormat, origin: &str) -> Result<Vehicle> {
    let node = parse_tree(text, format, origin)?;
    let table = match &node {
        Node::Map(fields) => fields.iter().find(|(k, _)| k == "vehicle").map(|(_, v)| v).unwrap_or(&node),
        _ => &node,
    };
    let doc: VehicleDoc =
        from_node(table).map_err(|e| Error::invalid(origin, e.field(), e.reason).in_field("vehicle"))?;
    vehicle_from_doc(Some(doc)).map_err(|e| e.in_field("vehicle").in_source(origin))
}

/// A vehicle by preset name (`paper-car`, ...) or from a `.toml` / `.json` file
/// holding a vehicle table (see [`parse_vehicle_str`]).
///
/// # Errors
/// An unknown preset, an unreadable file, or an invalid vehicle table.
pub fn load_vehicle(spec: &str) -> Result<Vehicle> {
    let path = Path::new(spec);
    let is_file = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml") || e.eq_ignore_ascii_case("json"));
    if !is_file {
        return Vehicle::preset(spec);
    }
    let format = ScenarioFormat::from_path(path)?;
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    parse_vehicle_str(&text, format, spec)
}

fn vehicle_doc(v: &Vehicle) -> Option<VehicleDoc> {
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
    })
}

fn event_doc(e: &Event) -> EventDoc {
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

fn to_doc(s: &Scenario, events: &[Event], hidden: &[Obstacle]) -> ScenarioDoc {
    let b = s.world.bounds();
    ScenarioDoc {
        name: Some(s.name.clone()),
        bounds: BoundsDoc { min: b.min, max: b.max },
        vehicle: vehicle_doc(&s.vehicle),
        start: StartDoc { x: s.task.start.x, y: s.task.start.y, theta: s.task.start.theta },
        goal: s.task.goal.clone(),
        obstacles: s.world.obstacles().iter().map(|o| ShapeDoc::from_shape(Some(o.id.0), &o.shape)).collect(),
        events: events.iter().map(event_doc).collect(),
        hidden: hidden.iter().map(|o| ShapeDoc::from_shape(Some(o.id.0), &o.shape)).collect(),
    }
}

/// The scenario (and events) as TOML text in the documented schema.
pub fn scenario_file_to_toml(file: &ScenarioFile) -> String {
    // Serializing plain structs of strings, numbers and arrays cannot fail.
    toml::to_string(&to_doc(&file.scenario, &file.events, &file.hidden))
        .expect("scenario documents always serialize to TOML")
}

/// The scenario (and events) as pretty-printed JSON text in the documented schema.
pub fn scenario_file_to_json(file: &ScenarioFile) -> String {
    serde_json::to_string_pretty(&to_doc(&file.scenario, &file.events, &file.hidden))
        .expect("scenario documents always serialize to JSON")
}

/// The scenario as TOML text (no events).
pub fn scenario_to_toml(s: &Scenario) -> String {
    toml::to_string(&to_doc(s, &[], &[])).expect("scenario documents always serialize to TOML")
}

/// The scenario as pretty-printed JSON text (no events).
pub fn scenario_to_json(s: &Scenario) -> String {
    serde_json::to_string_pretty(&to_doc(s, &[], &[])).expect("scenario documents always serialize to JSON")
}

/// Saves a scenario with its events, atomically, as TOML or JSON by the extension.
pub fn save_scenario_file_with_events(file: &ScenarioFile, path: &Path) -> Result<()> {
    let text = match ScenarioFormat::from_path(path)? {
        ScenarioFormat::Toml => scenario_file_to_toml(file),
        ScenarioFormat::Json => scenario_file_to_json(file) + "\n",
    };
    write_atomic(path, text.as_bytes())
}

/// Saves a scenario atomically as TOML or JSON by the extension; loading it back
/// gives the same scenario.
pub fn save_scenario_file(s: &Scenario, path: &Path) -> Result<()> {
    let text = match ScenarioFormat::from_path(path)? {
        ScenarioFormat::Toml => scenario_to_toml(s),
        ScenarioFormat::Json => scenario_to_json(s) + "\n",
    };
    write_atomic(path, text.as_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASIC: &str = r#"
name = "my-scene"
bounds = { min = [0, 0], max = [100, 60] }
vehicle = { preset = "paper-car" }
start = { x = 5, y = 30, theta = 0 }
goal = { x = 95, y = 30, tolerance = 2 }

[[obstacles]]
type = "rectangle"
center = [50, 30]
size = [4, 20]

[[obstacles]]
type = "circle"
center = [20, 10]
radius = 3
"#;

    #[test]
    fn ids_are_assigned_sequentially_when_absent() {
        let s = parse_scenario_str(BASIC, ScenarioFormat::Toml, "basic.toml").unwrap();
        let ids: Vec<u64> = s.world.obstacles().iter().map(|o| o.id.0).collect();
        assert_eq!(ids, vec![1, 2]);
        assert_eq!(s.vehicle, Vehicle::paper_car());
        assert_eq!(s.name, "my-scene");
    }

    #[test]
    fn mixed_ids_are_rejected() {
        let text = BASIC.replacen("type = \"circle\"", "id = 7\ntype = \"circle\"", 1);
        let e = parse_scenario_str(&text, ScenarioFormat::Toml, "mixed.toml").unwrap_err().to_string();
        assert!(e.starts_with("mixed.toml: obstacles[1].id: either every obstacle"), "{e}");
    }

    #[test]
    fn preset_with_override_is_renamed() {
        let text = BASIC.replace("{ preset = \"paper-car\" }", "{ preset = \"paper-car\", speed = 3 }");
        let s = parse_scenario_str(&text, ScenarioFormat::Toml, "o.toml").unwrap();
        assert_eq!(s.vehicle.speed, 3.0);
        assert_eq!(s.vehicle.name, "paper-car (modified)");
        // Round trip writes the full parameters since it is no longer the preset.
        let back = parse_scenario_str(&scenario_to_toml(&s), ScenarioFormat::Toml, "o2.toml").unwrap();
        assert_eq!(back.vehicle, s.vehicle);
    }

    #[test]
    fn events_apply_in_time_order() {
        let text = format!(
            "{BASIC}\n[[events]]\ntime = 2\naction = \"remove\"\nid = 3\n\n[[events]]\ntime = 1\naction = \"add\"\nid = 3\ntype = \"circle\"\ncenter = [70, 50]\nradius = 1\n\n[[events]]\ntime = 1.5\naction = \"move\"\nid = 3\nto = [72, 50]\n"
        );
        let f = parse_scenario_file_str(&text, ScenarioFormat::Toml, "ev.toml").unwrap();
        let times: Vec<f64> = f.events.iter().map(|e| e.time).collect();
        assert_eq!(times, vec![1.0, 1.5, 2.0]);
        let mut w = f.scenario.world.clone();
        f.events[0].apply(&mut w).unwrap();
        f.events[1].apply(&mut w).unwrap();
        let i = w.index_of(ObstacleId(3)).unwrap();
        assert_eq!(w.obstacles()[i].shape, Shape::Circle { center: [72.0, 50.0], radius: 1.0 });
        f.events[2].apply(&mut w).unwrap();
        assert!(w.index_of(ObstacleId(3)).is_none());
        // Removing before adding is caught at load time.
        let bad = text.replace("time = 2\n", "time = 0.5\n");
        let e = parse_scenario_file_str(&bad, ScenarioFormat::Toml, "ev.toml").unwrap_err().to_string();
        assert!(e.contains("events[0].id") && e.contains("no obstacle 3 exists"), "{e}");
    }

    #[test]
    fn line_and_column_of_syntax_errors() {
        let e =
            parse_scenario_str("name = \"x\"\nbounds = {\n", ScenarioFormat::Toml, "syn.toml").unwrap_err().to_string();
        assert!(e.starts_with("syn.toml: TOML syntax error at line 2"), "{e}");
    }

    #[test]
    fn a_vehicle_table_alone_or_inside_a_scenario_file() {
        let alone =
            parse_vehicle_str("preset = \"paper-car\"\nspeed = 3.0\n", ScenarioFormat::Toml, "car.toml").unwrap();
        assert_eq!(alone.speed, 3.0);
        assert_eq!(alone.name, "paper-car (modified)");
        let nested =
            parse_vehicle_str("[vehicle]\npreset = \"small-robot\"\n", ScenarioFormat::Toml, "s.toml").unwrap();
        assert_eq!(nested, Vehicle::preset("small-robot").unwrap());
        let bad = parse_vehicle_str("preset = \"paper-car\"\nspeed = -1.0\n", ScenarioFormat::Toml, "car.toml");
        let message = bad.unwrap_err().to_string();
        assert!(message.contains("car.toml") && message.contains("vehicle"), "{message}");
        let unknown = parse_vehicle_str("wheels = 4\n", ScenarioFormat::Toml, "car.toml").unwrap_err().to_string();
        assert!(unknown.contains("wheels"), "{unknown}");
        assert_eq!(load_vehicle("paper-car").unwrap(), Vehicle::paper_car());
    }
}
