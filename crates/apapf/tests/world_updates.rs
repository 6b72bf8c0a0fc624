//! Dynamic worlds (paper section V, Fig. 10): obstacles added, moved and removed while
//! APA-APF plans, from the same thread or from another one during `solve`.

use apapf::geometry::{Pose, Shape};
use apapf::optimize::evaluate_in;
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig, ReplanMethod};
use apapf::planner::{Planner, Termination};
use apapf::scenario::builtin;
use apapf::world::{MoveTarget, Obstacle, ObstacleId, WorldUpdate};
use std::collections::BTreeSet;

mod common;

fn config() -> ApaApfConfig {
    ApaApfConfig { ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() }, ..ApaApfConfig::default() }
}

/// A parked car (2 x 4.5 m) centred on `pose`, along its heading.
fn parked_car(id: u64, pose: &Pose) -> Obstacle {
    Obstacle::new(id, Shape::Rectangle { center: [pose.x, pose.y], size: [4.5, 2.0], angle: pose.theta })
}

#[test]
fn an_obstacle_dropped_on_the_plan_is_avoided() {
    let s = builtin::load("paper-city:seed=1").unwrap();
    let mut p = ApaApf::new(&s, 4, config()).unwrap();
    p.solve(&Termination::Iterations(2));
    let plan = p.best().expect("a plan before the change");
    let on_plan = plan.poses[plan.poses.len() / 2];
    let id = p.world().fresh_id();
    let r = p.apply_update(&WorldUpdate::Add(parked_car(id.0, &on_plan))).unwrap();
    assert_eq!(r.cause, format!("add {id}"));
    assert!(r.latency_s.is_finite() && r.latency_s >= 0.0);
    assert!(r.valid, "a safe route exists around a parked car: {r:?}");
    let new = p.best().unwrap();
    assert_ne!(new.poses, plan.poses, "the old plan went through the car");
    let m = evaluate_in(p.world(), &s.problem, &new.poses, &Default::default());
    assert!(m.is_valid() && m.drivable, "replanned plan valid in the new world: {m:?}");
    // Evolution continues in the new world.
    p.solve(&Termination::Iterations(2));
    let m = evaluate_in(p.world(), &s.problem, &p.best().unwrap().poses, &Default::default());
    assert!(m.is_valid());
}

#[test]
fn removing_or_moving_away_keeps_a_valid_plan_and_bad_updates_change_nothing() {
    let s = builtin::load("paper-city:seed=2").unwrap();
    let mut p = ApaApf::new(&s, 1, config()).unwrap();
    p.solve(&Termination::Iterations(1));
    let plan = p.best().unwrap();
    let pose = plan.poses[plan.poses.len() / 3];
    let id = p.world().fresh_id();
    p.apply_update(&WorldUpdate::Add(parked_car(id.0, &pose))).unwrap();
    let far = s.world.obstacles()[0].shape.center();
    let r = p.apply_update(&WorldUpdate::Move { id, target: MoveTarget::To(far) }).unwrap();
    assert!(r.valid);
    let r = p.apply_update(&WorldUpdate::Remove { id }).unwrap();
    assert!(r.valid && r.method == ReplanMethod::StillValid, "{r:?}");
    let n = p.world().obstacles().len();
    let e = p.apply_update(&WorldUpdate::Remove { id: ObstacleId(999_999) }).unwrap_err();
    assert!(e.to_string().contains("no obstacle with id 999999"), "{e}");
    assert_eq!(p.world().obstacles().len(), n, "a rejected update leaves the world as it was");
    assert!(p.best().is_some());
}

#[test]
fn chromosomes_stay_as_long_as_the_world_through_adds_and_removes() {
    let s = builtin::load("trap").unwrap();
    let mut p = ApaApf::new(&s, 1, config()).unwrap();
    p.solve(&Termination::Iterations(2));
    let genes = s.world.obstacles().len() + 1;
    // A post in a corner, far from the plan, added and removed again and again (a
    // viewer session): each add brings a gene, each remove takes it away.
    let b = *s.world.bounds();
    let corner = [b.min[0] + 1.0, b.min[1] + 1.0];
    for _ in 0..200 {
        let id = p.world().fresh_id();
        p.apply_update(&WorldUpdate::Add(Obstacle::new(id.0, Shape::Circle { center: corner, radius: 0.3 }))).unwrap();
        assert_eq!(p.best_plan().unwrap().genes.len(), genes + 1);
        p.apply_update(&WorldUpdate::Remove { id }).unwrap();
    }
    p.solve(&Termination::Iterations(1));
    assert_eq!(p.best_plan().expect("a plan").genes.len(), genes);
    assert!(p.ga().population().iter().all(|i| i.genes.len() == genes), "every chromosome lost the removed genes");
    assert!(p.best().unwrap().metrics.as_ref().is_some_and(|m| m.is_valid()));
}

#[test]
fn thousands_of_updates_from_another_thread_during_solve_are_all_applied() {
    let s = builtin::load("paper-city:seed=3").unwrap();
    let mut p = ApaApf::new(&s, 2, ApaApfConfig { threads: 2, ..config() }).unwrap();
    p.solve(&Termination::Iterations(1));
    // Small posts inside the first buildings: they change no street, so the plan stays valid.
    let centres = common::building_centres(&s, 20);
    let sender = p.update_sender();
    let n_updates = 2000u64;
    let base = 100_000u64;
    let producer = std::thread::spawn(move || {
        let mut expected = BTreeSet::new();
        for i in 0..n_updates {
            let id = base + i % 400;
            if expected.contains(&id) {
                sender.send(WorldUpdate::Remove { id: ObstacleId(id) });
                expected.remove(&id);
            } else {
                let c = centres[(i as usize) % centres.len()];
                sender.send(WorldUpdate::Add(Obstacle::new(id, Shape::Circle { center: c, radius: 0.5 })));
                expected.insert(id);
            }
        }
        expected
    });
    let status = p.solve(&Termination::Iterations(3));
    let expected = producer.join().unwrap();
    p.solve(&Termination::Iterations(1)); // drains whatever arrived after the first solve
    assert!(status.is_success());
    let present: BTreeSet<u64> = p.world().obstacles().iter().map(|o| o.id.0).filter(|id| *id >= base).collect();
    assert_eq!(present, expected, "no update lost or applied twice");
    assert_eq!(p.replans().len() as u64, n_updates, "one record per update");
    assert!(p.replans().iter().all(|r| r.error.is_none()), "all updates were valid");
    let m = evaluate_in(p.world(), &s.problem, &p.best().unwrap().poses, &Default::default());
    assert!(m.is_valid());
}
