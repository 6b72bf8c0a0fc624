//! The anytime planner under everything at once: two threads sending world updates,
//! three threads reading the best plan and progress, one thread stopping the run,
//! while APA-APF solves on its background thread with two workers. No deadlock
//! (every wait has a deadline), no lost or doubled update, only valid plans published.
//! Also run under ThreadSanitizer (docs/reliability.md, `scripts/tsan.sh`).

use apapf::geometry::Shape;
use apapf::io::{parse_world_update_str, ScenarioFormat};
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::background::BackgroundPlanner;
use apapf::planner::{Planner, Status, Termination};
use apapf::scenario::builtin;
use apapf::world::{Obstacle, ObstacleId, WorldUpdate};
use std::collections::BTreeSet;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

mod common;

#[test]
fn updates_stops_and_reads_from_six_threads_lose_nothing_and_never_deadlock() {
    let s = builtin::load("paper-city:seed=3").unwrap();
    let config = ApaApfConfig {
        threads: 2,
        ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() },
        ..ApaApfConfig::default()
    };
    let planner = ApaApf::new(&s, 5, config).unwrap();
    let sender = Planner::update_sender(&planner).expect("APA-APF takes world updates");
    let centres = common::building_centres(&s, 16);
    let bg = Arc::new(BackgroundPlanner::spawn(Box::new(planner), Termination::time_secs(30.0)).unwrap());
    let done = Arc::new(AtomicBool::new(false));

    let producers: Vec<_> = (0..2u64)
        .map(|t| {
            let (sender, centres) = (sender.clone(), centres.clone());
            std::thread::spawn(move || {
                // Each producer owns its id range; adds and removes interleave.
                let mut present = BTreeSet::new();
                for i in 0..300u64 {
                    let id = 1_000_000 * (t + 1) + i % 50;
                    if present.remove(&id) {
                        sender.send(WorldUpdate::Remove { id: ObstacleId(id) });
                    } else {
                        let c = centres[(i as usize + t as usize) % centres.len()];
                        sender.send(WorldUpdate::Add(Obstacle::new(id, Shape::Circle { center: c, radius: 0.4 })));
                        present.insert(id);
                    }
                    if i % 25 == 0 {
                        std::thread::sleep(Duration::from_millis(2));
                    }
                }
                present
            })
        })
        .collect();
    let readers: Vec<_> = (0..3)
        .map(|_| {
            let (bg, done) = (Arc::clone(&bg), Arc::clone(&done));
            std::thread::spawn(move || {
                let mut reads = 0u64;
                while !done.load(Ordering::SeqCst) {
                    let snap = bg.snapshot();
                    if let Some(p) = &snap.best {
                        assert_eq!(p.status, Status::Reached, "only valid plans are published as best");
                        assert!(p.poses.len() >= 2);
                    }
                    let _ = (bg.progress(), bg.best(), bg.is_running(), bg.status());
                    reads += 1;
                }
                reads
            })
        })
        .collect();
    let stopper = {
        let bg = Arc::clone(&bg);
        std::thread::spawn(move || {
            std::thread::sleep(Duration::from_millis(800));
            bg.stop();
        })
    };

    for p in producers {
        p.join().unwrap();
    }
    stopper.join().unwrap();
    assert!(bg.wait(Duration::from_secs(60)), "the run did not end within a minute of stop(): deadlock?");
    done.store(true, Ordering::SeqCst);
    let reads: u64 = readers.into_iter().map(|r| r.join().unwrap()).sum();
    assert!(reads > 0);
    let bg = Arc::try_unwrap(bg).unwrap_or_else(|_| panic!("every reader thread has ended"));
    let mut planner = bg.join().expect("the planner comes back");
    // Updates that arrived after the stop are applied by the next solve.
    let started = Instant::now();
    planner.solve(&Termination::Iterations(1));
    assert!(started.elapsed() < Duration::from_secs(60));
    assert_eq!(planner.progress()["world updates"], 600.0, "every update applied exactly once");
}

/// The same protocol on the concrete type, where the world can be inspected: the
/// obstacles present are exactly what the producers left.
#[test]
fn concurrent_producers_leave_exactly_their_final_obstacles() {
    let s = builtin::load("paper-city:seed=3").unwrap();
    let config = ApaApfConfig {
        threads: 2,
        ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() },
        ..ApaApfConfig::default()
    };
    let mut p = ApaApf::new(&s, 9, config).unwrap();
    p.solve(&Termination::Iterations(1));
    let c = common::building_centres(&s, 1)[0];
    let producers: Vec<_> = (0..3u64)
        .map(|t| {
            let sender = p.update_sender();
            std::thread::spawn(move || {
                let mut present = BTreeSet::new();
                for i in 0..200u64 {
                    let id = 2_000_000 + 1000 * t + i % 30;
                    if present.remove(&id) {
                        sender.send(WorldUpdate::Remove { id: ObstacleId(id) });
                    } else {
                        sender.send(WorldUpdate::Add(Obstacle::new(id, Shape::Circle { center: c, radius: 0.3 })));
                        present.insert(id);
                    }
                }
                present
            })
        })
        .collect();
    let status = p.solve(&Termination::Iterations(3));
    let expected: BTreeSet<u64> = producers.into_iter().flat_map(|h| h.join().unwrap()).collect();
    p.solve(&Termination::Iterations(1));
    assert!(status.is_success());
    let present: BTreeSet<u64> = p.world().obstacles().iter().map(|o| o.id.0).filter(|id| *id >= 2_000_000).collect();
    assert_eq!(present, expected, "no update lost or applied twice");
    assert_eq!(p.replans().len(), 600);
}

#[test]
fn live_updates_parse_like_scenario_events_without_a_time() {
    let add = parse_world_update_str(
        r#"{"action": "add", "id": 7, "type": "circle", "center": [5, 5], "radius": 1}"#,
        ScenarioFormat::Json,
        "update",
    )
    .unwrap();
    assert!(matches!(add, WorldUpdate::Add(ref o) if o.id == ObstacleId(7)));
    let mv =
        parse_world_update_str("action = \"move\"\nid = 7\nto = [6, 5]\n", ScenarioFormat::Toml, "update").unwrap();
    assert!(matches!(mv, WorldUpdate::Move { id: ObstacleId(7), .. }));
    for (text, message) in [
        (r#"{"action": "add", "id": 7, "type": "circle", "center": [5, 5], "radius": -1}"#, "update: radius"),
        (r#"{"time": 1, "action": "remove", "id": 7}"#, "update: time: a live update applies when it is sent"),
        (r#"{"action": "remove", "id": 7, "to": [1, 2]}"#, "update: to: a remove event takes only"),
        (r#"{"action": "jump", "id": 7}"#, "update: action"),
        (r#"[1, 2]"#, "update: the document must be a table"),
    ] {
        let e = parse_world_update_str(text, ScenarioFormat::Json, "update").unwrap_err().to_string();
        assert!(e.starts_with(message), "{text}: {e}");
    }
}
