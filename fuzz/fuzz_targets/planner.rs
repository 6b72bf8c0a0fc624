//! Planner entry points with arbitrary numbers: the fuzzer's bytes are read as f64s
//! (any bit pattern: NaN, infinities, subnormals, huge values) for the start, goal,
//! weights and poses. Scenario construction either validates or says why; rollout,
//! evaluation and a tiny APA-APF solve (population 4, one generation) must never
//! panic, and the evaluator never calls a non-finite plan collision-free.
#![no_main]
use apapf::field::Weights;
use apapf::geometry::{vec2, Pose, Shape};
use apapf::optimize::evaluate;
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::rollout::{rollout, RolloutConfig};
use apapf::planner::{Planner, Termination};
use apapf::scenario::{GoalRegion, Scenario, Task};
use apapf::vehicle::Vehicle;
use apapf::world::{Bounds, Obstacle, World};
use libfuzzer_sys::fuzz_target;

struct Numbers<'a>(&'a [u8]);

impl Numbers<'_> {
    fn next(&mut self) -> f64 {
        if self.0.len() < 8 {
            return 0.0;
        }
        let (head, rest) = self.0.split_at(8);
        self.0 = rest;
        f64::from_le_bytes(head.try_into().unwrap())
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&mode, rest)) = data.split_first() else { return };
    let mut n = Numbers(rest);
    let world = World::new(
        Bounds::new(0.0, 0.0, 60.0, 40.0),
        vec![
            Obstacle::new(1, Shape::Circle { center: [30.0, 20.0], radius: 4.0 }),
            Obstacle::new(2, Shape::Rectangle { center: [45.0, 10.0], size: [6.0, 3.0], angle: 0.3 }),
        ],
    )
    .unwrap();
    let start = Pose::new(n.next(), n.next(), n.next());
    let goal = GoalRegion::point(n.next(), n.next(), n.next());
    let scenario = match Scenario::new("fuzz", world.clone(), Vehicle::small_robot(), Task { start, goal }) {
        Ok(s) => s,
        Err(e) => {
            assert!(e.is_user_error(), "{e}");
            // Not a valid task: fall back to a fixed one so the weights and poses still get exercised.
            let task = Task { start: Pose::new(5.0, 20.0, 0.0), goal: GoalRegion::point(55.0, 20.0, 2.0) };
            Scenario::new("fuzz", world, Vehicle::small_robot(), task).unwrap()
        }
    };
    let weights = Weights {
        attractive: n.next(),
        directive: n.next(),
        repulsive: vec![n.next(), n.next()],
        default_repulsive: n.next(),
    };
    let prior = [scenario.problem.task.start.position(), vec2(n.next(), n.next()), scenario.problem.task.goal.position()];
    let config = RolloutConfig { max_steps: Some(300), ..RolloutConfig::default() };
    let r = rollout(&scenario, &weights, if mode & 1 == 0 { None } else { Some(&prior) }, &config);
    assert!(r.poses.len() <= 301 + 1, "{} poses for 300 steps", r.poses.len());
    let _ = evaluate(&scenario, &r.poses);

    // Bit 6 keeps the raw numbers (NaN, 1e308: up to a million samples per segment,
    // slow); otherwise they are folded into the world box (NaN and inf stay so).
    let raw = mode & 0x40 != 0;
    let mut coord = |m: f64| {
        let v = n.next();
        if raw {
            v
        } else {
            v.rem_euclid(m)
        }
    };
    let poses: Vec<Pose> = (0..(mode as usize % 8)).map(|_| Pose::new(coord(100.0), coord(60.0), coord(7.0))).collect();
    let m = evaluate(&scenario, &poses);
    if poses.iter().any(|p| !p.is_finite()) {
        assert!(!m.collision_free, "non-finite poses reported collision-free");
    }

    if mode & 0x80 != 0 {
        let cfg = ApaApfConfig {
            ga: GaConfig { population: 4, elites: 1, ..GaConfig::default() },
            rollout: config,
            max_rrt_iterations: 2,
            ..ApaApfConfig::default()
        };
        let seed = n.next().to_bits();
        if let Ok(mut planner) = ApaApf::new(&scenario, seed, cfg) {
            let _ = planner.solve(&Termination::Iterations(1));
            if let Some(plan) = planner.best() {
                assert!(evaluate(&scenario, &plan.poses).is_valid(), "best plan is not valid");
            }
        }
    }
});
