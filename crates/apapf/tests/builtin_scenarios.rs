//! Built-in scenarios: spec parsing and errors, the trap really traps naive APF
//! (paper Fig. 8c) while `open` does not, and paper-city (section V) has the
//! coverage, connectivity, start and goal it promises for every seed.

use apapf::geometry::{vec2, Pose, Shape};
use apapf::scenario::builtin::{self, free_space_connected, FreeSpaceRaster};
use apapf::scenario::Scenario;
use apapf::vehicle::{TransferFunction, VehicleState};

/// Obstacles inflated by the paper car's half-width (1.25 m) plus a 1.5 m margin.
const CAR_CLEARANCE: f64 = 1.25 + 1.5;
const CELL: f64 = 0.5;

/// A minimal naive APF rollout (paper eq. 2), independent of the crate's planner:
/// `F = alpha (s_G - s) + sum_i beta (s - s_ob_i) / |s - s_ob_i|^4`, with `s_ob_i`
/// the point of obstacle i nearest to the footprint, driven through the transfer
/// function. Returns whether the goal was reached and the poses driven.
fn naive_apf_rollout(s: &Scenario, alpha: f64, beta: f64, steps: usize) -> (bool, Vec<Pose>) {
    let tf = TransferFunction::new(&s.problem.vehicle);
    let fp = s.problem.vehicle.footprint();
    let goal = s.problem.task.goal.position();
    let mut state = VehicleState::new(s.problem.task.start);
    let mut poses = vec![state.pose];
    for _ in 0..steps {
        if s.problem.task.goal.contains(&state.pose) {
            return (true, poses);
        }
        if s.world.collides(&fp, &state.pose) {
            return (false, poses);
        }
        let mut force = (goal - state.pose.position()) * alpha;
        s.world.for_each_near(&fp, &state.pose, 20.0, |p| {
            let d = p.distance.max(0.05);
            force += p.away * (beta / (d * d * d));
        });
        state = tf.step(&state, force);
        poses.push(state.pose);
    }
    (false, poses)
}

fn rectangles(s: &Scenario) -> Vec<([f64; 2], [f64; 2])> {
    s.world
        .obstacles()
        .iter()
        .map(|o| match &o.shape {
            Shape::Rectangle { center, size, angle } => {
                assert_eq!(*angle, 0.0, "paper-city buildings are axis-aligned");
                (
                    [center[0] - 0.5 * size[0], center[1] - 0.5 * size[1]],
                    [center[0] + 0.5 * size[0], center[1] + 0.5 * size[1]],
                )
            }
            other => panic!("paper-city building is not a rectangle: {other:?}"),
        })
        .collect()
}

#[test]
fn list_names_every_builtin_and_each_loads() {
    let names: Vec<&str> = builtin::list().iter().map(|(n, _)| *n).collect();
    assert_eq!(names, ["trap", "open", "paper-city"]);
    for (name, description) in builtin::list() {
        assert!(description.len() > 20, "{name}: {description}");
        let s = builtin::load(name).unwrap();
        assert_eq!(s.problem.vehicle, apapf::vehicle::Vehicle::paper_car());
        s.validate().unwrap();
    }
}

#[test]
fn is_builtin_looks_at_the_name_only() {
    assert!(builtin::is_builtin("trap"));
    assert!(builtin::is_builtin("paper-city:seed=7"));
    assert!(builtin::is_builtin("paper-city:bogus=1"), "load reports bad parameters");
    assert!(!builtin::is_builtin("maps/trap.toml"));
    assert!(!builtin::is_builtin("city"));
    assert!(!builtin::is_builtin(""));
}

#[test]
fn bad_specs_give_errors_that_say_what_is_known() {
    let msg = |spec: &str| builtin::load(spec).unwrap_err().to_string();
    assert_eq!(msg("x"), "scenario: unknown built-in scenario 'x' (known: trap, open, paper-city)");
    assert_eq!(
        msg("paper-city:size=3"),
        "scenario: unknown parameter 'size' for built-in scenario 'paper-city' (known: seed)"
    );
    assert_eq!(msg("trap:seed=1"), "scenario: unknown parameter 'seed' for built-in scenario 'trap' (it takes none)");
    assert!(msg("paper-city:seed=-1").contains("seed must be a non-negative integer, got '-1'"));
    assert!(msg("paper-city:seed=abc").contains("'abc'"));
    assert!(msg("paper-city:seed").contains("key=value"));
    assert!(msg("paper-city:seed=1,seed=2").contains("twice"));
    for spec in ["x", "paper-city:seed=abc", "trap:a=b"] {
        assert!(builtin::load(spec).unwrap_err().is_user_error());
    }
}

#[test]
fn the_name_of_a_loaded_builtin_loads_it_again() {
    for spec in ["trap", "open", "paper-city", "paper-city:seed=7", " paper-city : seed = 7 "] {
        let s = builtin::load(spec).unwrap();
        let again = builtin::load(&s.name).unwrap();
        assert_eq!(again.name, s.name);
        assert_eq!(again.world.obstacles(), s.world.obstacles());
        assert_eq!(again.problem.task, s.problem.task);
    }
    assert_eq!(builtin::load("paper-city").unwrap().name, "paper-city:seed=0");
}

#[test]
fn naive_apf_is_caught_in_the_trap() {
    let s = builtin::load("trap").unwrap();
    let u_min = builtin::TRAP_U_MIN;
    let u_max = builtin::TRAP_U_MAX;
    for beta in [10.0, 100.0, 1000.0] {
        let (reached, poses) = naive_apf_rollout(&s, 1.0, beta, 4000);
        assert!(!reached, "beta {beta}: naive APF should not reach the goal behind the U");
        let entered = poses.iter().any(|p| p.x > u_min[0] + 5.0 && p.x < u_max[0] && p.y > u_min[1] && p.y < u_max[1]);
        assert!(entered, "beta {beta}: the vehicle should drive into the cavity");
        assert!(poses.iter().all(|p| p.x < u_max[0]), "beta {beta}: it never gets past the U");
    }
}

#[test]
fn the_car_enters_the_trap_cavity_without_touching_it() {
    let s = builtin::load("trap").unwrap();
    let fp = s.problem.vehicle.footprint();
    let inner_face = builtin::TRAP_U_MAX[0] - builtin::TRAP_WALL;
    let deepest_rear_axle = inner_face - (fp.offset + 0.5 * fp.length) - 0.5;
    let mut x = s.problem.task.start.x;
    while x <= deepest_rear_axle {
        let p = Pose::new(x, s.problem.task.start.y, 0.0);
        assert!(!s.world.collides(&fp, &p), "straight drive collides at {p:?}");
        // Nothing nearer than the closed end ahead (the side walls are 6.75 m away).
        let to_closed_end = inner_face - (x + fp.offset + 0.5 * fp.length);
        let clearance = s.world.clearance(&fp, &p, 10.0);
        assert!(clearance > 6.0_f64.min(to_closed_end - 1e-9), "walls too close at {p:?}: {clearance}");
        x += 0.5;
    }
}

#[test]
fn there_is_plenty_of_room_around_the_trap() {
    let s = builtin::load("trap").unwrap();
    let (u_min, u_max) = (builtin::TRAP_U_MIN, builtin::TRAP_U_MAX);
    // 10 m wide corridors above and below the U, along its whole length.
    for y in [u_max[1] + 5.5, u_min[1] - 5.5] {
        assert!(!s.world.segment_collides(vec2(u_min[0] - 5.0, y), vec2(u_max[0] + 5.0, y), 5.0), "y = {y}");
    }
    let raster = FreeSpaceRaster::new(&s.world, CAR_CLEARANCE, CELL).unwrap();
    assert_eq!(raster.component_sizes().len(), 1);
    let (a, g) = (s.problem.task.start.position(), s.problem.task.goal.position());
    assert!(raster.connects([a.x, a.y], [g.x, g.y]));
}

#[test]
fn naive_apf_reaches_the_goal_in_the_open_world() {
    let s = builtin::load("open").unwrap();
    assert!(free_space_connected(&s.world, CAR_CLEARANCE, CELL).unwrap());
    for beta in [10.0, 100.0, 1000.0] {
        let (reached, poses) = naive_apf_rollout(&s, 1.0, beta, 4000);
        assert!(reached, "beta {beta}: ended at {:?}", poses.last());
    }
}

#[test]
fn paper_city_has_the_promised_coverage_connectivity_start_and_goal() {
    for seed in 0..6u64 {
        let s = builtin::load(&format!("paper-city:seed={seed}")).unwrap();
        let w = &s.world;
        assert_eq!((w.bounds().width(), w.bounds().height()), (300.0, 300.0));

        // Coverage is measured as the sum of areas, which is exact only without overlap.
        let rects = rectangles(&s);
        for (i, a) in rects.iter().enumerate() {
            for b in &rects[i + 1..] {
                let ox = (a.1[0].min(b.1[0]) - a.0[0].max(b.0[0])).max(0.0);
                let oy = (a.1[1].min(b.1[1]) - a.0[1].max(b.0[1])).max(0.0);
                assert!(ox * oy < 1e-9, "seed {seed}: buildings {a:?} and {b:?} overlap");
            }
            assert!(a.0[0] >= 0.0 && a.0[1] >= 0.0 && a.1[0] <= 300.0 && a.1[1] <= 300.0);
        }
        let coverage = w.coverage();
        assert!((coverage - 0.775).abs() <= 0.01, "seed {seed}: coverage {coverage}");
        assert!((20..=200).contains(&w.obstacles().len()), "seed {seed}: {} obstacles", w.obstacles().len());

        let raster = FreeSpaceRaster::new(w, CAR_CLEARANCE, CELL).unwrap();
        assert_eq!(raster.component_sizes().len(), 1, "seed {seed}: {:?}", raster.component_sizes());

        let fp = s.problem.vehicle.footprint();
        let (start, goal) = (s.problem.task.start, s.problem.task.goal.position());
        assert!(!w.collides(&fp, &start));
        assert!(w.clearance(&fp, &start, 10.0) > 2.5, "seed {seed}: start footprint too close to a building");
        assert!(w.point_clearance(start.position(), 10.0) >= 3.0);
        assert!(w.point_clearance(goal, 10.0) >= 3.0);
        assert_eq!(s.problem.task.goal.tolerance, 3.0);
        assert!((goal - start.position()).length() >= 200.0);
        assert!(
            start.x < 60.0 && start.y < 60.0 && goal.x > 240.0 && goal.y > 240.0,
            "seed {seed}: not near opposite corners"
        );
        assert!(raster.connects([start.x, start.y], [goal.x, goal.y]));
        // Heading along the street: a few metres straight ahead are free.
        let ahead = Pose::new(start.x + 5.0 * start.theta.cos(), start.y + 5.0 * start.theta.sin(), start.theta);
        assert!(!w.collides(&fp, &ahead));
        assert!(start.theta == 0.0 || start.theta == std::f64::consts::FRAC_PI_2);
    }
}

#[test]
fn paper_city_is_deterministic_per_seed_and_differs_between_seeds() {
    let maps: Vec<Scenario> = (0..6).map(|seed| builtin::paper_city(seed).unwrap()).collect();
    for (seed, s) in maps.iter().enumerate() {
        let again = builtin::paper_city(seed as u64).unwrap();
        assert_eq!(again.world.obstacles(), s.world.obstacles(), "seed {seed}");
        assert_eq!(again.problem.task, s.problem.task);
        for other in &maps[seed + 1..] {
            assert_ne!(other.world.obstacles(), s.world.obstacles());
        }
    }
}

#[test]
fn paper_city_coverage_holds_for_many_seeds() {
    // Generation alone is cheap; check the coverage solve and the task on more seeds.
    for seed in [6u64, 7, 8, 9, 10, 42, 1000, 123_456_789, u64::MAX] {
        let s = builtin::paper_city(seed).unwrap();
        assert!((s.world.coverage() - 0.775).abs() <= 0.01, "seed {seed}: {}", s.world.coverage());
        assert!((s.problem.task.goal.position() - s.problem.task.start.position()).length() >= 200.0);
    }
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(64))]

    /// For any seed: exact coverage from non-overlapping buildings, a valid task
    /// far across the map (connectivity is checked on fixed seeds above: slower).
    #[test]
    fn any_paper_city_seed_keeps_its_promises(seed in proptest::prelude::any::<u64>()) {
        let s = builtin::paper_city(seed).unwrap();
        proptest::prop_assert!((s.world.coverage() - 0.775).abs() < 1e-6);
        let rects = rectangles(&s);
        let area: f64 = rects.iter().map(|(a, b)| (b[0] - a[0]) * (b[1] - a[1])).sum();
        proptest::prop_assert!((area / 90_000.0 - s.world.coverage()).abs() < 1e-12);
        for (i, a) in rects.iter().enumerate() {
            for b in &rects[i + 1..] {
                let ox = (a.1[0].min(b.1[0]) - a.0[0].max(b.0[0])).max(0.0);
                let oy = (a.1[1].min(b.1[1]) - a.0[1].max(b.0[1])).max(0.0);
                proptest::prop_assert!(ox * oy < 1e-9);
            }
        }
        proptest::prop_assert!((s.problem.task.goal.position() - s.problem.task.start.position()).length() >= 200.0);
        proptest::prop_assert!(s.world.point_clearance(s.problem.task.start.position(), 10.0) >= 3.0);
        proptest::prop_assert!(s.world.point_clearance(s.problem.task.goal.position(), 10.0) >= 3.0);
    }

    /// Any spec string gives a scenario or a user error, never a panic.
    #[test]
    fn any_spec_loads_or_is_a_user_error(spec in "(trap|open|paper-city|[a-z -]{0,8})(:[a-z=,0-9 -]{0,12})?") {
        if let Err(e) = builtin::load(&spec) {
            proptest::prop_assert!(e.is_user_error(), "{e}");
        }
    }
}
