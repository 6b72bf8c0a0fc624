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

mod read;
mod schema;
mod write;

use super::atomic::write_atomic;
use super::tree::{from_node, Node};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use crate::vehicle::Vehicle;
pub use crate::world::MoveTarget;
use crate::world::{Obstacle, ObstacleId, World, WorldUpdate};
use read::{doc_to_scenario_file, parse_tree, update_from_doc, vehicle_from_doc};
use schema::{EventDoc, ScenarioDoc, VehicleDoc};
use std::path::Path;
use write::to_doc;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;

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
        assert_eq!(s.problem.vehicle, Vehicle::paper_car());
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
        assert_eq!(s.problem.vehicle.speed, 3.0);
        assert_eq!(s.problem.vehicle.name, "paper-car (modified)");
        // Round trip writes the full parameters since it is no longer the preset.
        let back = parse_scenario_str(&scenario_to_toml(&s), ScenarioFormat::Toml, "o2.toml").unwrap();
        assert_eq!(back.problem.vehicle, s.problem.vehicle);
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
