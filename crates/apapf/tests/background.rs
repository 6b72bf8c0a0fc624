//! The background planner: readers on other threads see a best cost that never goes
//! up, stop ends the run, join gives back the planner in the state last published,
//! an iteration budget gives the foreground plan, and a panicking planner is reported
//! instead of tearing the process down.

use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::background::{BackgroundConfig, BackgroundPlanner};
use apapf::planner::naive::NaiveApf;
use apapf::planner::rrt::{RrtConfig, RrtPlanner};
use apapf::planner::{Plan, Planner, Progress, Status, Termination};
use apapf::scenario::builtin;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A small population keeps debug-build generations short.
fn apa_apf(spec: &str, seed: u64) -> ApaApf {
    let s = builtin::load(spec).unwrap();
    let config =
        ApaApfConfig { ga: GaConfig { population: 24, elites: 2, ..GaConfig::default() }, ..ApaApfConfig::default() };
    ApaApf::new(&s, seed, config).unwrap()
}

fn wait_for(bg: &BackgroundPlanner, what: &str, limit: Duration, done: impl Fn(&BackgroundPlanner) -> bool) {
    let started = Instant::now();
    while !done(bg) {
        assert!(started.elapsed() < limit, "gave up waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

#[test]
fn readers_on_three_threads_never_see_the_best_cost_increase() {
    let bg = Arc::new(
        BackgroundPlanner::spawn(Box::new(apa_apf("paper-city:seed=1", 3)), Termination::time_secs(2.0)).unwrap(),
    );
    let readers: Vec<_> = (0..3)
        .map(|r| {
            let bg = Arc::clone(&bg);
            std::thread::spawn(move || {
                let (mut reads, mut last_cost, mut last_generation) = (0u64, f64::INFINITY, 0.0);
                let mut saw_plan = false;
                loop {
                    // Alternate between the snapshot and the single-value getters.
                    let (cost, generation, plan, running) = if reads % 2 == 0 {
                        let s = bg.snapshot();
                        (s.progress["best cost"], s.progress["generations"], s.best.clone(), s.running)
                    } else {
                        let p = bg.progress();
                        (p["best cost"], p["generations"], bg.best(), bg.is_running())
                    };
                    reads += 1;
                    assert!(cost <= last_cost, "reader {r}: best cost went up from {last_cost} to {cost}");
                    assert!(generation >= last_generation, "reader {r}: generations went back");
                    if let Some(p) = plan {
                        assert_eq!(p.status, Status::Reached, "only valid plans are published as best");
                        saw_plan = true;
                    }
                    (last_cost, last_generation) = (cost, generation);
                    if !running {
                        return (reads, saw_plan, last_cost);
                    }
                }
            })
        })
        .collect();
    for h in readers {
        let (reads, saw_plan, cost) = h.join().expect("a reader panicked");
        assert!(reads >= 1000, "only {reads} reads while the planner ran");
        assert!(saw_plan && cost.is_finite(), "readers saw a plan");
    }
    assert!(bg.wait(Duration::from_secs(10)));
    assert!(!bg.is_running());
    assert!(bg.snapshot().slices >= 2, "published more than once");
}

#[test]
fn stop_ends_the_run_and_join_returns_the_planner_as_last_published() {
    let bg =
        BackgroundPlanner::spawn(Box::new(apa_apf("paper-city:seed=2", 5)), Termination::time_secs(600.0)).unwrap();
    wait_for(&bg, "two generations", Duration::from_secs(120), |b| b.progress()["generations"] >= 2.0);
    assert!(bg.is_running());
    let asked = Instant::now();
    bg.stop();
    assert!(asked.elapsed() < Duration::from_millis(100), "stop() returns at once");
    assert!(bg.wait(Duration::from_secs(10)), "the worker ends after stop()");
    assert!(!bg.is_running());
    let last = bg.snapshot();
    assert!(last.error.is_none());
    assert!(last.elapsed_s < 600.0);
    let planner = bg.join().unwrap();
    assert_eq!(planner.best(), last.best, "joined planner's best is the last snapshot's");
    assert_eq!(planner.progress(), last.progress);
}

#[test]
fn an_iteration_budget_gives_the_same_plan_as_a_foreground_solve() {
    let mut foreground = apa_apf("paper-city:seed=1", 11);
    foreground.solve(&Termination::Iterations(4));
    let expected = foreground.best();
    assert!(expected.is_some());
    // A 1 ms slice forces one generation per slice; the default lets slices grow.
    for slice in [Duration::from_millis(1), Duration::from_millis(20)] {
        let bg = BackgroundPlanner::spawn_with(
            Box::new(apa_apf("paper-city:seed=1", 11)),
            Termination::Iterations(4),
            BackgroundConfig { slice },
        )
        .unwrap();
        assert!(bg.wait(Duration::from_secs(120)));
        let planner = bg.join().unwrap();
        assert_eq!(planner.progress()["generations"], foreground.progress()["generations"]);
        assert_eq!(planner.best(), expected, "slice {slice:?}");
    }
}

#[test]
fn slices_of_growing_size_keep_rrt_deterministic() {
    let s = builtin::load("paper-city:seed=3").unwrap();
    let make = || RrtPlanner::new(&s, 9, RrtConfig::default()).unwrap();
    let mut foreground = make();
    foreground.solve(&Termination::Iterations(3000));
    let bg = BackgroundPlanner::spawn_with(
        Box::new(make()),
        Termination::Iterations(3000),
        BackgroundConfig { slice: Duration::from_millis(2) },
    )
    .unwrap();
    assert!(bg.wait(Duration::from_secs(120)));
    let slices = bg.snapshot().slices;
    let planner = bg.join().unwrap();
    assert!(slices > 1, "ran in several slices");
    assert_eq!(planner.progress(), foreground.progress());
    assert_eq!(planner.best(), foreground.best());
}

#[test]
fn a_planner_with_nothing_left_to_do_finishes_before_its_budget() {
    let s = builtin::load("trap").unwrap();
    let bg = BackgroundPlanner::spawn(Box::new(NaiveApf::new(&s)), Termination::time_secs(600.0)).unwrap();
    assert!(bg.wait(Duration::from_secs(10)), "naive APF does one rollout, then the worker ends");
    let snap = bg.snapshot();
    assert!(matches!(snap.status, Status::LocalMinimum { .. }), "naive APF is caught in the trap: {}", snap.status);
    assert!(snap.best.is_some(), "naive APF shows its caught rollout");
}

#[test]
fn an_invalid_start_ends_the_run_at_once() {
    let s = builtin::load("trap").unwrap();
    // A start pose whose footprint overlaps an obstacle (the scenario checks reject
    // it, so it is set directly: the planner must cope on its own).
    let fp = s.problem.vehicle.footprint();
    let b = s.world.bounds();
    let start = (0..100 * 100)
        .map(|i| {
            apapf::geometry::Pose::new(
                b.min[0] + (i % 100) as f64 * (b.max[0] - b.min[0]) / 100.0,
                b.min[1] + (i / 100) as f64 * (b.max[1] - b.min[1]) / 100.0,
                0.0,
            )
        })
        .find(|p| s.world.collides(&fp, p))
        .expect("trap has obstacles");
    let mut blocked = s.clone();
    blocked.problem.task.start = start;
    let bg = BackgroundPlanner::spawn(
        Box::new(ApaApf::new(&blocked, 0, ApaApfConfig::default()).unwrap()),
        Termination::time_secs(600.0),
    )
    .unwrap();
    assert!(bg.wait(Duration::from_secs(10)));
    assert_eq!(bg.status(), Status::InvalidStart);
    assert!(bg.best().is_none());
}

#[test]
fn dropping_a_running_planner_stops_its_thread() {
    let stopped = Arc::new(AtomicBool::new(false));
    let planner = Counting { stopped: Arc::clone(&stopped), solves: 0, panic_at: None };
    let bg = BackgroundPlanner::spawn(Box::new(planner), Termination::time_secs(600.0)).unwrap();
    wait_for(&bg, "a few slices", Duration::from_secs(10), |b| b.snapshot().slices >= 3);
    drop(bg);
    assert!(stopped.load(Ordering::SeqCst), "the planner was dropped with the worker");
}

#[test]
fn a_panicking_planner_is_reported_as_an_error() {
    let planner = Counting { stopped: Arc::new(AtomicBool::new(false)), solves: 0, panic_at: Some(3) };
    let bg = BackgroundPlanner::spawn(Box::new(planner), Termination::time_secs(600.0)).unwrap();
    assert!(bg.wait(Duration::from_secs(10)), "a panic ends the run");
    let snap = bg.snapshot();
    assert!(!snap.running);
    assert!(snap.error.as_deref().is_some_and(|m| m.contains("boom on solve 3")), "{:?}", snap.error);
    assert_eq!(snap.slices, 2, "the two slices before the panic were published");
    // The snapshot lock survived: reads still work, and so does join.
    assert!(bg.best().is_none());
    let planner = bg.join().unwrap();
    assert_eq!(planner.name(), "counting");
}

/// A planner that counts its `solve` calls (progress changes every slice), can panic
/// on a chosen call, and tells when it is dropped.
struct Counting {
    stopped: Arc<AtomicBool>,
    solves: u64,
    panic_at: Option<u64>,
}

impl Drop for Counting {
    fn drop(&mut self) {
        self.stopped.store(true, Ordering::SeqCst);
    }
}

impl Planner for Counting {
    fn name(&self) -> &str {
        "counting"
    }
    fn solve(&mut self, termination: &Termination) -> Status {
        self.solves += 1;
        if self.panic_at == Some(self.solves) {
            panic!("boom on solve {}", self.solves);
        }
        let mut state = termination.start();
        while !state.done() {
            std::thread::sleep(Duration::from_micros(200));
            state.iteration(f64::INFINITY);
        }
        Status::Timeout
    }
    fn best(&self) -> Option<Plan> {
        None
    }
    fn clear(&mut self) {
        self.solves = 0;
    }
    fn progress(&self) -> Progress {
        Progress::from([("solves".to_string(), self.solves as f64)])
    }
}

#[test]
fn a_handle_on_another_thread_stops_and_outlives_the_planner() {
    let planner = Counting { stopped: Arc::new(AtomicBool::new(false)), solves: 0, panic_at: None };
    let bg = BackgroundPlanner::spawn(Box::new(planner), Termination::time_secs(600.0)).unwrap();
    let handle = bg.handle();
    let stopper = std::thread::spawn(move || {
        wait_for_handle(&handle);
        handle.stop();
        assert!(handle.wait(Duration::from_secs(10)));
        handle
    });
    let handle = stopper.join().unwrap();
    assert!(!bg.is_running());
    let last = bg.snapshot();
    drop(bg.join().unwrap());
    assert_eq!(handle.snapshot().slices, last.slices, "the handle still reads the final snapshot");
}

fn wait_for_handle(handle: &apapf::planner::background::BackgroundHandle) {
    let started = Instant::now();
    while handle.snapshot().slices < 2 {
        assert!(started.elapsed() < Duration::from_secs(10), "no slices published");
        std::thread::sleep(Duration::from_millis(2));
    }
}

#[test]
fn the_first_plan_is_published_before_the_first_generation_ends() {
    let s = builtin::load("paper-city:seed=1").unwrap();
    // Default population: a generation takes far longer than the first plan.
    let bg = BackgroundPlanner::spawn(
        Box::new(ApaApf::new(&s, 3, ApaApfConfig::default()).unwrap()),
        Termination::time_secs(600.0),
    )
    .unwrap();
    let started = Instant::now();
    let first = loop {
        let snap = bg.snapshot();
        if snap.best.is_some() {
            break snap;
        }
        assert!(started.elapsed() < Duration::from_secs(60), "no plan within 60 s");
        std::thread::sleep(Duration::from_millis(1));
    };
    bg.stop();
    assert_eq!(first.progress["generations"], 0.0, "published at the first solution, not after a generation");
    assert!(bg.wait(Duration::from_secs(30)));
}

#[test]
fn the_plan_listener_sees_every_new_best_plan_as_it_is_found() {
    use std::sync::Mutex;
    let mut p = apa_apf("paper-city:seed=1", 4);
    let seen: Arc<Mutex<Vec<Plan>>> = Arc::default();
    let sink = Arc::clone(&seen);
    p.set_plan_listener(Some(Box::new(move |plan: &Plan| sink.lock().unwrap().push(plan.clone()))));
    p.solve(&Termination::Iterations(3));
    let seen = seen.lock().unwrap();
    assert!(!seen.is_empty());
    assert_eq!(seen.last(), p.best().as_ref(), "the last plan heard is the best");
    assert!(seen.iter().all(|plan| plan.status == Status::Reached));
    let h = p.history();
    let mut lowest = f64::INFINITY;
    let improvements = h
        .iter()
        .filter(|r| {
            let better = r.best_cost < lowest;
            lowest = lowest.min(r.best_cost);
            better
        })
        .count();
    assert_eq!(seen.len(), improvements, "one call per improvement, no more");
}

/// A reactive replan is readable from the snapshot at once, not when the slice (here
/// a generation of 2000) ends: the slice count has not moved when it appears. The
/// update is sent as a slice begins, so a first plan found late in its slice cannot
/// let that slice end before the replan (as under a loaded machine it once did).
#[test]
fn a_replan_after_a_world_update_is_published_before_the_slice_ends() {
    use apapf::geometry::Shape;
    use apapf::optimize::evaluate_in;
    use apapf::world::{Obstacle, WorldUpdate};
    let s = builtin::load("paper-city:seed=1").unwrap();
    let config =
        ApaApfConfig { ga: GaConfig { population: 2000, elites: 2, ..GaConfig::default() }, ..ApaApfConfig::default() };
    let planner = ApaApf::new(&s, 4, config).unwrap();
    let sender = planner.update_sender();
    let bg = BackgroundPlanner::spawn(Box::new(planner), Termination::time_secs(120.0)).unwrap();
    wait_for(&bg, "a first plan", Duration::from_secs(60), |bg| bg.best().is_some());
    let before = bg.snapshot().slices;
    wait_for(&bg, "the next slice", Duration::from_secs(60), |bg| bg.snapshot().slices > before);
    let slices = bg.snapshot().slices;
    let plan = bg.best().unwrap();
    let mid = plan.poses[plan.poses.len() / 2];
    let mut world = s.world.clone();
    let post = Obstacle::new(77_000, Shape::Circle { center: [mid.x, mid.y], radius: 1.0 });
    WorldUpdate::Add(post.clone()).apply(&mut world).unwrap();
    assert!(!evaluate_in(&world, &s.problem, &plan.poses, &Default::default()).is_valid(), "the post blocks the plan");
    sender.send(WorldUpdate::Add(post));
    wait_for(&bg, "a plan valid in the new world", Duration::from_secs(60), |bg| {
        bg.best().is_some_and(|p| evaluate_in(&world, &s.problem, &p.poses, &Default::default()).is_valid())
    });
    assert_eq!(bg.snapshot().slices, slices, "published from inside the slice");
    bg.stop();
    bg.join().unwrap();
}
