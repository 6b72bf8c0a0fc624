//! APA-APF benchmarks (DESIGN.md targets): one GA generation of 200 individuals on
//! 2 threads, and the time to the first valid plan on paper-city.
//!
//! `cargo bench -p apapf --bench apa_apf -- --warm-up-time 1 --measurement-time 5`

use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::{ApaApf, ApaApfConfig};
use apapf::planner::{Planner, Termination};
use apapf::scenario::builtin;
use criterion::{criterion_group, criterion_main, BatchSize, Criterion};

fn generation(c: &mut Criterion) {
    let s = builtin::load("paper-city:seed=1").expect("built-in");
    let mut group = c.benchmark_group("apa_apf");
    group.sample_size(10);
    for threads in [1usize, 2] {
        let config = ApaApfConfig {
            threads,
            ga: GaConfig { population: 200, ..GaConfig::default() },
            ..ApaApfConfig::default()
        };
        // A planner past its first generation; each sample runs one more.
        let mut warm = ApaApf::new(&s, 7, config.clone()).expect("planner");
        warm.solve(&Termination::Iterations(1));
        group.bench_function(format!("generation_200_threads_{threads}"), |b| {
            b.iter_batched(
                || warm_clone(&s, &config),
                |mut p| p.solve(&Termination::Iterations(1)),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

fn warm_clone(s: &apapf::scenario::Scenario, config: &ApaApfConfig) -> ApaApf {
    let mut p = ApaApf::new(s, 7, config.clone()).expect("planner");
    p.solve(&Termination::Iterations(1));
    p
}

fn first_valid_plan(c: &mut Criterion) {
    let mut group = c.benchmark_group("apa_apf");
    group.sample_size(20);
    for seed in [0u64, 1, 2] {
        let s = builtin::load(&format!("paper-city:seed={seed}")).expect("built-in");
        group.bench_function(format!("first_valid_plan_paper_city_seed_{seed}"), |b| {
            b.iter_batched(
                || ApaApf::new(&s, 3, ApaApfConfig::default()).expect("planner"),
                |mut p| {
                    let st = p.solve(&Termination::FirstSolution.or(Termination::time_secs(10.0)));
                    assert!(st.is_success());
                    st
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, generation, first_valid_plan);
criterion_main!(benches);
