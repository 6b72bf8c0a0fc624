//! Core costs on paper-city: one naive-APF rollout, one APA-APF rollout along an
//! elliptic-RRT prior path, footprint clearance and collision queries, and one
//! evaluation of a ~300 m plan (DESIGN.md, "Performance"; results in
//! docs/benchmarks.md, "Core (criterion)").
//!
//! `cargo bench -p apapf --bench core -- --warm-up-time 1 --measurement-time 3`
//!
//! Each benchmark prints what it measures (status, length, steps) to stderr once
//! before timing, so the medians can be turned into per-step costs.

use apapf::field::{DirectiveForce, FieldConfig, Weights};
use apapf::geometry::{Pose, Vec2};
use apapf::optimize::bank::PriorPathSource;
use apapf::optimize::{evaluate, evaluate_known, resample, EvaluatorConfig, KnownClearances};
use apapf::planner::rollout::{rollout, Rollout, RolloutConfig};
use apapf::planner::rrt::{EllipticRrtSource, RrtConfig};
use apapf::scenario::Scenario;
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// The city layout of the APA-APF benchmark (`paper-city:seed=CITY_SEED`).
const CITY_SEED: u64 = 1;
/// Seed of the elliptic RRT that finds its prior path.
const RRT_SEED: u64 = 1;
/// Number of footprint queries per clearance/collision benchmark iteration.
const QUERY_POSES: usize = 1000;
/// Length of the plan the evaluator benchmark scores (m).
const EVALUATED_LENGTH: f64 = 300.0;

fn city(seed: u64) -> Scenario {
    apapf::scenario::builtin::load(&format!("paper-city:seed={seed}")).expect("built-in scenario")
}

fn describe(label: &str, scenario: &Scenario, r: &Rollout) {
    let steps = r.poses.len() - 1;
    let length = steps as f64 * scenario.problem.vehicle.step_length();
    eprintln!(
        "[core] {label}: {} status {}, {steps} steps, {length:.1} m, {} footprint queries (start-goal {:.1} m)",
        scenario.name,
        r.status.as_str(),
        r.checks,
        (scenario.problem.task.goal.position() - scenario.problem.task.start.position()).length()
    );
}

/// The first simplified prior path of the elliptic RRT (margin 1 m) on `scenario`.
fn prior_path(scenario: &Scenario) -> Vec<Vec2> {
    let config = RrtConfig { margin: 1.0, ..Default::default() };
    let mut source = EllipticRrtSource::for_scenario(scenario, config, RRT_SEED).expect("valid RRT config");
    source
        .next_path(&scenario.world, scenario.problem.task.start.position(), scenario.problem.task.goal.position())
        .expect("paper-city has a street path")
}

fn naive_rollout(c: &mut Criterion) {
    let s = city(0);
    let weights = Weights::naive_default(s.world.obstacles().len());
    let config = RolloutConfig::default();
    describe("naive APF rollout", &s, &rollout(&s, &weights, None, &config));
    c.bench_function("naive APF rollout, paper-city", |b| {
        b.iter(|| black_box(rollout(black_box(&s), &weights, None, &config).poses.len()))
    });
}

fn apa_rollout(c: &mut Criterion) {
    let s = city(CITY_SEED);
    let path = prior_path(&s);
    eprintln!(
        "[core] prior path (RRT seed {RRT_SEED}, margin 1 m): {} vertices, {:.1} m",
        path.len(),
        apapf::geometry::polyline_length(&path)
    );
    let weights = Weights::apa_default(s.world.obstacles().len());
    let config = RolloutConfig::default();
    let r = rollout(&s, &weights, Some(&path), &config);
    describe("APA-APF rollout", &s, &r);
    assert!(r.status.is_success(), "the benchmark needs a rollout that reaches the goal, got {}", r.status.as_str());
    c.bench_function("APA-APF rollout, paper-city", |b| {
        b.iter(|| black_box(rollout(black_box(&s), &weights, Some(&path), &config).poses.len()))
    });
}

/// `QUERY_POSES` free poses evenly spaced along the APA-APF rollout (on the streets,
/// heading along them).
fn street_poses(s: &Scenario) -> Vec<Pose> {
    let path = prior_path(s);
    let r = rollout(s, &Weights::apa_default(s.world.obstacles().len()), Some(&path), &RolloutConfig::default());
    let (dense, length) = resample(&r.poses, 0.1);
    let poses: Vec<Pose> = (0..QUERY_POSES).map(|i| dense[i * (dense.len() - 1) / (QUERY_POSES - 1)]).collect();
    let fp = s.problem.vehicle.footprint();
    assert!(poses.iter().all(|p| !s.world.collides(&fp, p)), "query poses must be free");
    eprintln!("[core] {} query poses along {length:.1} m of street", poses.len());
    poses
}

fn footprint_queries(c: &mut Criterion) {
    let s = city(CITY_SEED);
    let fp = s.problem.vehicle.footprint();
    let poses = street_poses(&s);
    let mean: f64 = poses.iter().map(|p| s.world.clearance(&fp, p, 20.0)).sum::<f64>() / poses.len() as f64;
    eprintln!("[core] mean footprint clearance at the query poses (cap 20 m): {mean:.2} m");
    c.bench_function("clearance (cap 20 m), 1000 poses", |b| {
        b.iter(|| poses.iter().map(|p| s.world.clearance(&fp, black_box(p), 20.0)).sum::<f64>())
    });
    c.bench_function("collides, 1000 poses", |b| {
        b.iter(|| poses.iter().filter(|p| s.world.collides(&fp, black_box(p))).count())
    });
    // The two parts of one rollout step's field evaluation, for the per-step breakdown:
    // the repulsive neighbours within the field's cutoff, and the directive force.
    let field = FieldConfig::default();
    c.bench_function("proximity (10 m cutoff), 1000 poses", |b| {
        b.iter(|| {
            let mut n = 0usize;
            for p in &poses {
                s.world.for_each_near(&fp, black_box(p), field.cutoff, |_| n += 1);
            }
            n
        })
    });
    let prior = prior_path(&s);
    let directive = DirectiveForce::subdivided(&prior, field.directive_max_segment).expect("non-degenerate prior path");
    eprintln!("[core] directive force over {} subdivided segments", directive.segment_count());
    c.bench_function("directive force, 1000 poses", |b| {
        b.iter(|| {
            poses
                .iter()
                .map(|p| directive.converging_at(black_box(p.position()), field.directive_lateral_length))
                .fold(Vec2::ZERO, |a, v| a + v)
        })
    });
}

fn evaluation(c: &mut Criterion) {
    let s = city(CITY_SEED);
    let path = prior_path(&s);
    let r = rollout(&s, &Weights::apa_default(s.world.obstacles().len()), Some(&path), &RolloutConfig::default());
    let step = s.problem.vehicle.step_length();
    let n = ((EVALUATED_LENGTH / step).round() as usize + 1).min(r.poses.len());
    let plan = &r.poses[..n];
    let m = evaluate(&s, plan);
    eprintln!(
        "[core] evaluated plan: {} poses, {:.1} m, min clearance {:.2} m, cost {:.3}, collision free {}",
        plan.len(),
        m.length,
        m.min_clearance,
        m.cost,
        m.collision_free
    );
    c.bench_function("evaluate 300 m plan, paper-city", |b| b.iter(|| black_box(evaluate(black_box(&s), plan).cost)));
    // As the GA scores a rollout: with the clearances the rollout measured at its poses.
    let known = KnownClearances { values: &r.clearances[..n], below: RolloutConfig::default().field.cutoff };
    let config = EvaluatorConfig::default();
    c.bench_function("evaluate 300 m rollout with its clearances, paper-city", |b| {
        b.iter(|| black_box(evaluate_known(&s.world, &s.problem, black_box(plan), Some(known), &config).cost))
    });
}

criterion_group!(benches, naive_rollout, apa_rollout, footprint_queries, evaluation);
criterion_main!(benches);
