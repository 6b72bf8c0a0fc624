//! Scenario files (TOML / JSON): the shipped fixtures, round trips, and a battery of
//! malformed files, each of which must be rejected whole with one message naming the
//! file, the field and the reason.

use apapf::geometry::Pose;
use apapf::geometry::Shape;
use apapf::io::{
    grid_world, load_movingai_map, load_scenario_file, load_scenario_file_with_events, save_scenario_file,
    save_scenario_file_with_events, scenario_to_json, scenario_to_toml, EventAction, GridConversion, MoveTarget,
    ScenarioFile,
};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{Bounds, Obstacle, World};
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data").join(name)
}

fn scratch(tag: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("scenario-files-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_same(a: &Scenario, b: &Scenario) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.world.bounds(), b.world.bounds());
    assert_eq!(a.world.obstacles(), b.world.obstacles());
    assert_eq!(a.problem.vehicle, b.problem.vehicle);
    assert_eq!(a.problem.task, b.problem.task);
}

#[test]
fn toml_and_json_fixtures_describe_the_same_scenario() {
    let t = load_scenario_file_with_events(&fixture("scene.toml")).unwrap();
    let j = load_scenario_file_with_events(&fixture("scene.json")).unwrap();
    assert_same(&t.scenario, &j.scenario);
    assert_eq!(t.events, j.events);
    let s = &t.scenario;
    assert_eq!(s.name, "my-scene");
    assert_eq!(s.world.obstacles().len(), 4);
    assert!(matches!(s.world.obstacles()[3].shape, Shape::Compound { ref parts } if parts.len() == 2));
    assert_eq!(s.problem.task.goal.tolerance, 2.0);
    assert_eq!(t.events.len(), 3);
    assert!(matches!(t.events[1].action, EventAction::Move { target: MoveTarget::To(p), .. } if p.x == 62.0));
    // The events replay on the world.
    let mut w = s.world.clone();
    for e in &t.events {
        e.apply(&mut w).unwrap();
    }
    assert_eq!(w.obstacles().len(), 4, "one added, one removed");
}

#[test]
fn save_then_load_gives_the_same_scenario_and_events() {
    let d = scratch("roundtrip");
    let original = load_scenario_file_with_events(&fixture("scene.toml")).unwrap();
    for ext in ["toml", "json"] {
        let p = d.join(format!("saved.{ext}"));
        save_scenario_file_with_events(&original, &p).unwrap();
        let back = load_scenario_file_with_events(&p).unwrap();
        assert_same(&original.scenario, &back.scenario);
        assert_eq!(original.events, back.events);
        // Saving what was loaded is a fixed point.
        save_scenario_file(&back.scenario, &p).unwrap();
        assert_same(&original.scenario, &load_scenario_file(&p).unwrap());
    }
    let names: Vec<_> = std::fs::read_dir(&d).unwrap().map(|e| e.unwrap().file_name().into_string().unwrap()).collect();
    assert!(names.iter().all(|n| !n.contains(".tmp")), "no temporary files left: {names:?}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn a_custom_vehicle_and_a_grid_world_round_trip() {
    let grid = load_movingai_map(&fixture("tiny.map"), 1.5).unwrap();
    let world = grid_world(&grid, &GridConversion::default()).unwrap();
    let vehicle = Vehicle {
        name: "tiny".into(),
        length: 0.6,
        width: 0.4,
        wheelbase: 0.4,
        rear_overhang: 0.1,
        max_lateral_accel: Some(1.5),
        ..Vehicle::small_robot()
    };
    let task = Task {
        start: Pose::new(1.0, 0.75, 0.1),
        goal: GoalRegion { heading: Some(1.0), ..GoalRegion::point(8.25, 0.75, 0.5) },
    };
    let s = Scenario::new("grid scene", world, vehicle, task).unwrap();
    let d = scratch("grid");
    for ext in ["toml", "json"] {
        let p = d.join(format!("grid.{ext}"));
        save_scenario_file(&s, &p).unwrap();
        assert_same(&s, &load_scenario_file(&p).unwrap());
    }
    std::fs::remove_dir_all(&d).unwrap();
}

fn arb_scenario() -> impl Strategy<Value = Scenario> {
    // Obstacles in the right half; the car starts in the left half.
    let obstacle = (0u8..3, 55.0..95.0f64, 5.0..55.0f64, 0.1..4.0f64, 0.1..4.0f64, -3.2..3.2f64);
    (prop::collection::vec(obstacle, 0..8), 10.0..40.0f64, 10.0..50.0f64, -3.1..3.1f64).prop_map(|(obs, sx, sy, th)| {
        let obstacles = obs
            .into_iter()
            .enumerate()
            .map(|(i, (kind, x, y, a, b, ang))| {
                let shape = match kind {
                    0 => Shape::Circle { center: [x, y], radius: a },
                    1 => Shape::Rectangle { center: [x, y], size: [a, b], angle: ang },
                    _ => Shape::Polygon { points: vec![[x, y], [x + a, y], [x + a * 0.5, y + b]] },
                };
                Obstacle::new(3 * i as u64 + 7, shape)
            })
            .collect();
        let world = World::new(Bounds::new(0.0, 0.0, 100.0, 60.0), obstacles).unwrap();
        let task = Task { start: Pose::new(sx, sy, th), goal: GoalRegion::point(sx + 1.0 / 3.0, sy + 0.1, 1.7) };
        Scenario::new("random", world, Vehicle::small_robot(), task).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]
    /// Every f64 survives TOML and JSON text exactly.
    #[test]
    fn random_scenarios_round_trip_exactly(s in arb_scenario()) {
        let back = apapf::io::parse_scenario_str(&scenario_to_toml(&s), apapf::io::ScenarioFormat::Toml, "p.toml").unwrap();
        prop_assert_eq!(back.world.obstacles(), s.world.obstacles());
        prop_assert_eq!(&back.problem.task, &s.problem.task);
        let back = apapf::io::parse_scenario_str(&scenario_to_json(&s), apapf::io::ScenarioFormat::Json, "p.json").unwrap();
        prop_assert_eq!(back.world.obstacles(), s.world.obstacles());
        prop_assert_eq!(&back.problem.task, &s.problem.task);
    }
}

const BASE: &str = r#"name = "base"

[bounds]
min = [0, 0]
max = [100, 60]

[vehicle]
preset = "paper-car"

[start]
x = 5
y = 30
theta = 0

[goal]
x = 95
y = 30
tolerance = 2

[[obstacles]]
id = 1
type = "rectangle"
center = [50, 30]
size = [4, 20]
angle = 0

[[obstacles]]
id = 2
type = "circle"
center = [20, 10]
radius = 3

[[obstacles]]
id = 3
type = "polygon"
points = [[70, 40], [80, 40], [75, 50]]
"#;

const BASE_JSON: &str = r#"{
  "bounds": { "min": [0, 0], "max": [100, 60] },
  "start": { "x": 5, "y": 30, "theta": 0 },
  "goal": { "x": 95, "y": 30 },
  "obstacles": [ { "type": "circle", "center": [20, 10], "radius": 3 } ]
}
"#;

/// One malformed file: how to break the base file, and what the message must say.
struct Case {
    file: &'static str,
    from: &'static str,
    to: &'static str,
    field: &'static str,
    reason: &'static str,
}

const fn case(
    file: &'static str,
    from: &'static str,
    to: &'static str,
    field: &'static str,
    reason: &'static str,
) -> Case {
    Case { file, from, to, field, reason }
}

const CASES: &[Case] = &[
    case("missing-start.toml", "[start]\nx = 5\ny = 30\ntheta = 0\n", "", "start", "missing required field"),
    case("missing-theta.toml", "theta = 0\n", "", "start.theta", "missing required field"),
    case("wrong-type.toml", "radius = 3", "radius = \"big\"", "obstacles[1].radius", "wrong type"),
    case("unknown-field.toml", "radius = 3", "radius = 3\ncolour = \"red\"", "obstacles[1].colour", "unknown field"),
    case("unknown-top-level.toml", "name = \"base\"", "nmae = \"base\"", "nmae", "unknown field"),
    case("nan.toml", "center = [20, 10]", "center = [nan, 10]", "obstacles[1].center[0]", "finite number"),
    case("inf.toml", "radius = 3", "radius = inf", "obstacles[1].radius", "finite number"),
    case("zero-size.toml", "size = [4, 20]", "size = [0, 20]", "obstacles[0].size[0]", "must be positive"),
    case("negative-radius.toml", "radius = 3", "radius = -3", "obstacles[1].radius", "must be positive"),
    case(
        "bowtie.toml",
        "[[70, 40], [80, 40], [75, 50]]",
        "[[70, 40], [80, 50], [80, 40], [70, 46]]",
        "obstacles[2].points",
        "self-intersecting",
    ),
    case(
        "collinear.toml",
        "[[70, 40], [80, 40], [75, 50]]",
        "[[70, 40], [75, 40], [80, 40]]",
        "obstacles[2].points",
        "zero area",
    ),
    case(
        "two-points.toml",
        "[[70, 40], [80, 40], [75, 50]]",
        "[[70, 40], [80, 40]]",
        "obstacles[2].points",
        "at least 3 vertices",
    ),
    case("start-outside.toml", "x = 5\n", "x = -5\n", "start", "outside the world bounds"),
    case("start-in-obstacle.toml", "x = 5\ny = 30\n", "x = 20\ny = 10\n", "start", "overlaps an obstacle"),
    case("goal-in-obstacle.toml", "x = 95\ny = 30\n", "x = 75\ny = 43\n", "goal", "inside an obstacle"),
    case("goal-outside.toml", "x = 95\ny = 30\n", "x = 95\ny = 61\n", "goal", "outside the world bounds"),
    case(
        "unknown-preset.toml",
        "preset = \"paper-car\"",
        "preset = \"tank\"",
        "vehicle.preset",
        "unknown vehicle preset 'tank'",
    ),
    case("duplicate-id.toml", "id = 2\n", "id = 1\n", "obstacles[1].id", "duplicate obstacle id 1"),
    case("mixed-ids.toml", "id = 3\n", "", "obstacles[2].id", "either every obstacle has an id"),
    case(
        "field-for-other-shape.toml",
        "radius = 3",
        "radius = 3\nsize = [1, 1]",
        "obstacles[1].size",
        "does not apply to a circle",
    ),
    case(
        "unknown-shape.toml",
        "type = \"circle\"",
        "type = \"triangle\"",
        "obstacles[1].type",
        "unknown value \"triangle\"",
    ),
    case("missing-shape-field.toml", "radius = 3\n", "", "obstacles[1].radius", "missing required field for a circle"),
    case(
        "vehicle-incomplete.toml",
        "preset = \"paper-car\"",
        "length = 5.0\nwidth = 2.0",
        "vehicle.wheelbase",
        "missing required field",
    ),
    case(
        "vehicle-bad-steer.toml",
        "preset = \"paper-car\"",
        "preset = \"paper-car\"\nmax_steer = 2.0",
        "vehicle.max_steer",
        "below pi/2",
    ),
    case("inverted-bounds.toml", "max = [100, 60]", "max = [100, -60]", "bounds.max", "max > min"),
    case("wrong-length.toml", "center = [20, 10]", "center = [20, 10, 0]", "obstacles[1].center", "wrong length"),
    case("negative-tolerance.toml", "tolerance = 2", "tolerance = -2", "goal.tolerance", "must be positive"),
    case(
        "move-missing-obstacle.toml",
        "[[obstacles]]\nid = 1\n",
        "[[events]]\ntime = 1\naction = \"move\"\nid = 9\nto = [1, 1]\n\n[[obstacles]]\nid = 1\n",
        "events[0].id",
        "no obstacle 9 exists",
    ),
    case(
        "event-negative-time.toml",
        "[[obstacles]]\nid = 1\n",
        "[[events]]\ntime = -1\naction = \"remove\"\nid = 1\n\n[[obstacles]]\nid = 1\n",
        "events[0].time",
        "must be >= 0",
    ),
    case(
        "event-bad-action.toml",
        "[[obstacles]]\nid = 1\n",
        "[[events]]\ntime = 1\naction = \"explode\"\nid = 1\n\n[[obstacles]]\nid = 1\n",
        "events[0].action",
        "unknown value \"explode\"",
    ),
    case("toml-syntax.toml", "[bounds]", "[bounds", "", "TOML syntax error at line 3"),
    case("json-wrong-type.json", "\"x\": 5,", "\"x\": \"five\",", "start.x", "wrong type"),
    case("json-nan.json", "\"radius\": 3", "\"radius\": NaN", "", "JSON syntax error"),
    case("json-trailing-comma.json", "\"radius\": 3 }", "\"radius\": 3, }", "", "line 5"),
    case("json-duplicate-key.json", "\"radius\": 3", "\"radius\": 3, \"radius\": 4", "", "duplicate key `radius`"),
    case(
        "json-unknown-field.json",
        "\"radius\": 3",
        "\"radius\": 3, \"height\": 4",
        "obstacles[0].height",
        "unknown field",
    ),
];

#[test]
fn malformed_files_are_rejected_with_file_field_and_reason() {
    assert!(CASES.len() >= 15);
    let d = scratch("malformed");
    // The bases themselves are valid, so every failure below is the edit's doing.
    let base_toml = d.join("base.toml");
    std::fs::write(&base_toml, BASE).unwrap();
    load_scenario_file(&base_toml).unwrap();
    let base_json = d.join("base.json");
    std::fs::write(&base_json, BASE_JSON).unwrap();
    load_scenario_file(&base_json).unwrap();
    for c in CASES {
        let base = if c.file.ends_with(".json") { BASE_JSON } else { BASE };
        assert!(base.contains(c.from), "{}: edit target {:?} not in the base file", c.file, c.from);
        let text = base.replacen(c.from, c.to, 1);
        let path = d.join(c.file);
        std::fs::write(&path, &text).unwrap();
        let err = load_scenario_file(&path).expect_err(c.file);
        assert!(err.is_user_error(), "{}", c.file);
        let msg = err.to_string();
        println!("{msg}");
        let file = path.display().to_string();
        assert!(msg.starts_with(&format!("{file}: ")), "{}: message must start with the file: {msg}", c.file);
        if !c.field.is_empty() {
            assert!(msg.contains(&format!(": {}: ", c.field)), "{}: field {:?} missing in: {msg}", c.file, c.field);
        }
        assert!(msg.contains(c.reason), "{}: reason {:?} missing in: {msg}", c.file, c.reason);
        assert_eq!(msg.lines().count(), 1, "one line: {msg}");
    }
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn file_level_errors_name_the_file() {
    let d = scratch("filelevel");
    let p = d.join("scene.yaml");
    std::fs::write(&p, BASE).unwrap();
    let e = load_scenario_file(&p).unwrap_err().to_string();
    assert!(e.contains("scene.yaml") && e.contains(".toml or .json"), "{e}");
    let e = load_scenario_file(&d.join("absent.toml")).unwrap_err().to_string();
    assert!(e.contains("absent.toml"), "{e}");
    let e = save_scenario_file(&load_scenario_file(&fixture("scene.toml")).unwrap(), &d.join("no/such/dir/x.toml"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.toml"), "{e}");
    let p = d.join("array.json");
    std::fs::write(&p, "[1, 2]").unwrap();
    let e = load_scenario_file(&p).unwrap_err().to_string();
    assert!(e.contains("array.json") && e.contains("must be a table"), "{e}");
    std::fs::remove_dir_all(&d).unwrap();
}

#[test]
fn defaults_fill_optional_fields() {
    let f: ScenarioFile =
        apapf::io::parse_scenario_file_str(BASE_JSON, apapf::io::ScenarioFormat::Json, "dir/plain.json").unwrap();
    assert_eq!(f.scenario.name, "plain", "name defaults to the file stem");
    assert_eq!(f.scenario.problem.vehicle, Vehicle::paper_car(), "vehicle defaults to the paper car");
    assert_eq!(f.scenario.world.obstacles()[0].id.0, 1, "ids default to 1, 2, ...");
    assert_eq!(f.scenario.problem.task.goal.tolerance, 2.0);
    assert!(f.scenario.problem.task.goal.heading.is_none());
    assert!(f.events.is_empty());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Any edit of a valid file either loads or gives one error line naming the origin.
    #[test]
    fn mutated_files_never_panic(at in 0usize..BASE.len(), cut in 0usize..8, insert in "[ -~\n]{0,6}") {
        for (base, format, origin) in [(BASE, apapf::io::ScenarioFormat::Toml, "m.toml"), (BASE_JSON, apapf::io::ScenarioFormat::Json, "m.json")] {
            let at = at.min(base.len());
            let end = (at + cut).min(base.len());
            let text = format!("{}{}{}", &base[..at], insert, &base[end..]);
            if let Err(e) = apapf::io::parse_scenario_str(&text, format, origin) {
                let msg = e.to_string();
                prop_assert!(msg.starts_with(origin), "{}", msg);
                prop_assert_eq!(msg.lines().count(), 1);
            }
        }
    }
}
