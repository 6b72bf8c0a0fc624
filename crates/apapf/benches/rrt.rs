//! RRT first path on paper-city (paper Fig. 9's "path planning time") and one
//! roulette-wheel choice from a full 100-path bank.
//!
//! `cargo bench -p apapf --bench rrt -- --warm-up-time 1 --measurement-time 3`

use apapf::geometry::vec2;
use apapf::optimize::bank::PriorPathBank;
use apapf::planner::rrt::{RrtConfig, RrtSearch, SamplingRegion, SearchState};
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;

fn rrt_first_path(c: &mut Criterion) {
    let city = apapf::scenario::builtin::load("paper-city").expect("built-in scenario");
    let radius = 0.5 * city.problem.vehicle.width;
    let (start, goal) = (city.problem.task.start.position(), city.problem.task.goal.position());
    let config = RrtConfig::default();
    let mut seed = 0u64;
    c.bench_function("rrt first path, paper-city (raw tree path)", |b| {
        b.iter_batched(
            || {
                seed += 1;
                ChaCha8Rng::seed_from_u64(seed)
            },
            |mut rng| {
                let mut search =
                    RrtSearch::new(start, goal, radius, SamplingRegion::new(*city.world.bounds()), &config);
                let state = search.run(&city.world, &config, &mut rng);
                assert_eq!(state, SearchState::Reached);
                black_box(search.tree().len())
            },
            BatchSize::SmallInput,
        )
    });
}

fn bank_selection(c: &mut Criterion) {
    let (start, goal) = (vec2(0.0, 0.0), vec2(100.0, 0.0));
    let mut bank = PriorPathBank::new(start, goal).expect("valid endpoints");
    let mut h = 1.0;
    while bank.len() < 100 {
        bank.insert(vec![start, vec2(30.0, h), vec2(70.0, -h), goal]).expect("finite path");
        h += 1.0;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    c.bench_function("bank select, 100 paths", |b| b.iter(|| black_box(bank.select(&mut rng).map(|p| p.id))));
}

criterion_group!(benches, rrt_first_path, bank_selection);
criterion_main!(benches);
