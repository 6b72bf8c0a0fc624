//! Integration tests of the prior-path bank (paper section IV): order, capacity,
//! roulette-wheel frequencies, invalidation, and filling it from RRT.

use apapf::geometry::{polyline_length, vec2, Shape, Vec2};
use apapf::optimize::bank::{Insertion, PathId, PriorPathBank, PriorPathSource};
use apapf::planner::rrt::{EllipticRrtSource, RrtConfig};
use apapf::world::{Bounds, Obstacle, World};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::{HashMap, HashSet};

const START: Vec2 = Vec2::new(0.0, 0.0);
const GOAL: Vec2 = Vec2::new(100.0, 0.0);

/// A path start -> (50, h) -> goal.
fn detour(h: f64) -> Vec<Vec2> {
    vec![START, vec2(50.0, h), GOAL]
}

fn assert_sorted(bank: &PriorPathBank) {
    for w in bank.paths().windows(2) {
        assert!(w[0].length <= w[1].length, "{} > {}", w[0].length, w[1].length);
    }
}

#[test]
fn bank_keeps_the_shortest_paths_in_order_up_to_its_capacity() {
    let mut bank = PriorPathBank::new(START, GOAL).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut lengths = vec![100.0];
    for _ in 0..250 {
        let h = rng.random_range(-80.0..80.0);
        let path = detour(h);
        lengths.push(polyline_length(&path));
        bank.insert(path).unwrap();
        assert!(bank.len() <= 100);
        assert_sorted(&bank);
    }
    assert_eq!(bank.len(), 100);
    lengths.sort_by(f64::total_cmp);
    let kept: Vec<f64> = bank.paths().iter().map(|p| p.length).collect();
    assert_eq!(kept, lengths[..100].to_vec(), "the 100 shortest are kept");
    assert!(bank.paths()[0].is_seed, "the straight seed is the shortest possible path");
    let ids: HashSet<PathId> = bank.paths().iter().map(|p| p.id).collect();
    assert_eq!(ids.len(), 100, "ids are unique");
}

#[test]
fn eviction_removes_the_longest_and_duplicates_are_ignored() {
    let mut bank = PriorPathBank::with_capacity(START, GOAL, 3).unwrap();
    let a = bank.insert(detour(10.0)).unwrap().id().unwrap();
    let b = bank.insert(detour(30.0)).unwrap().id().unwrap();
    assert_eq!(bank.insert(detour(10.0)).unwrap(), Insertion::Duplicate(a));
    assert_eq!(bank.len(), 3);
    match bank.insert(detour(20.0)).unwrap() {
        Insertion::Added { evicted: Some(e), .. } => assert_eq!(e.id, b),
        other => panic!("{other:?}"),
    }
    assert_eq!(bank.insert(detour(25.0)).unwrap(), Insertion::TooLong);
    assert_eq!(bank.len(), 3);
    assert!(bank.get(b).is_none() && bank.get(a).is_some());
}

/// Chi-square goodness of fit of 20k roulette-wheel draws against
/// `P_i = (1 / L_i) / sum_j (1 / L_j)`, for a small and a full bank.
#[test]
fn selection_frequencies_follow_inverse_length() {
    for (n_paths, critical) in [(5usize, 18.47), (100, 148.23)] {
        // critical: chi-square quantile at p = 0.001 for n_paths - 1 degrees of freedom
        let mut bank = PriorPathBank::with_capacity(START, GOAL, n_paths).unwrap();
        // Lengths from 100 m (the seed) to about 3.5 times that.
        let mut h = 5.0;
        while bank.len() < n_paths {
            bank.insert(detour(h)).unwrap();
            h += 170.0 / n_paths as f64;
        }
        let probs: HashMap<PathId, f64> = bank.probabilities().into_iter().collect();
        let total_p: f64 = probs.values().sum();
        assert!((total_p - 1.0).abs() < 1e-12);
        for p in bank.paths() {
            let total_w: f64 = bank.paths().iter().map(|q| 1.0 / q.length).sum();
            assert!((probs[&p.id] - (1.0 / p.length) / total_w).abs() < 1e-12);
        }
        let draws = 20_000;
        let mut rng = ChaCha8Rng::seed_from_u64(42);
        let mut counts: HashMap<PathId, usize> = HashMap::new();
        for _ in 0..draws {
            *counts.entry(bank.select(&mut rng).unwrap().id).or_default() += 1;
        }
        let chi2: f64 = bank
            .paths()
            .iter()
            .map(|p| {
                let expected = probs[&p.id] * draws as f64;
                let observed = *counts.get(&p.id).unwrap_or(&0) as f64;
                (observed - expected).powi(2) / expected
            })
            .sum();
        assert!(chi2 < critical, "{n_paths} paths: chi2 = {chi2:.1} >= {critical}");
        // Shorter paths are more likely.
        let ordered: Vec<f64> = bank.paths().iter().map(|p| probs[&p.id]).collect();
        assert!(ordered.windows(2).all(|w| w[0] >= w[1]));
    }
}

#[test]
fn selection_is_reproducible_with_a_seed() {
    let mut bank = PriorPathBank::new(START, GOAL).unwrap();
    for h in [5.0, 10.0, 20.0, 40.0] {
        bank.insert(detour(h)).unwrap();
    }
    let draw = |seed| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..50).map(|_| bank.select(&mut rng).unwrap().id).collect::<Vec<_>>()
    };
    assert_eq!(draw(3), draw(3));
}

fn sampled_collides(world: &World, path: &[Vec2], radius: f64) -> bool {
    path.windows(2).any(|s| {
        let n = ((s[1] - s[0]).length() / 0.1).ceil().max(1.0) as usize;
        (0..=n).any(|k| world.disc_collides(s[0] + (s[1] - s[0]) * (k as f64 / n as f64), radius))
    })
}

#[test]
fn invalidation_removes_exactly_the_paths_a_new_obstacle_blocks() {
    let mut world = World::new(Bounds::new(-10.0, -100.0, 110.0, 100.0), vec![]).unwrap();
    let mut bank = PriorPathBank::new(START, GOAL).unwrap();
    for h in [-60.0, -40.0, -20.0, -5.0, 5.0, 20.0, 40.0, 60.0] {
        bank.insert(detour(h)).unwrap();
    }
    assert_eq!(bank.len(), 9);
    // A box above the line that blocks the seed and the detours through (50, 5) and (50, 20).
    let id = world.fresh_id();
    world.add(Obstacle::new(id.0, Shape::aabb_rect(vec2(45.0, -2.0), vec2(55.0, 25.0)))).unwrap();
    let radius = 1.25;
    let expected: HashSet<PathId> =
        bank.paths().iter().filter(|p| sampled_collides(&world, &p.points, radius)).map(|p| p.id).collect();
    assert!(expected.len() >= 3, "the box blocks several paths: {expected:?}");
    let removed = bank.invalidate_in(&world, radius);
    let removed_ids: HashSet<PathId> = removed.iter().map(|p| p.id).collect();
    assert_eq!(removed_ids, expected);
    assert_eq!(bank.len(), 9 - expected.len());
    for p in bank.paths() {
        assert!(!sampled_collides(&world, &p.points, radius));
    }
    assert_sorted(&bank);
    assert!(!bank.paths().iter().any(|p| p.is_seed), "the seed collides now and is gone");
}

/// A 100 x 100 m world with two walls; start and goal on either side.
fn walled_world() -> World {
    World::new(
        Bounds::new(0.0, 0.0, 100.0, 100.0),
        vec![
            Obstacle::new(1, Shape::aabb_rect(vec2(30.0, 0.0), vec2(35.0, 65.0))),
            Obstacle::new(2, Shape::aabb_rect(vec2(65.0, 35.0), vec2(70.0, 100.0))),
        ],
    )
    .unwrap()
}

#[test]
fn rrt_source_fills_the_bank_with_collision_free_paths() {
    let world = walled_world();
    let (start, goal) = (vec2(10.0, 10.0), vec2(90.0, 90.0));
    let mut bank = PriorPathBank::new(start, goal).unwrap();
    let mut source = EllipticRrtSource::new(1.25, RrtConfig::default(), 9).unwrap();
    let added = bank.fill_from(&mut source, &world, 8);
    assert!(added >= 6, "added {added}");
    assert_sorted(&bank);
    for p in bank.paths().iter().filter(|p| !p.is_seed) {
        assert!(!sampled_collides(&world, &p.points, 1.25));
        assert_eq!((p.points[0], *p.points.last().unwrap()), (start, goal));
    }
    // The seed (straight through the walls) stays: the paper keeps it as the naive-APF fallback.
    assert!(bank.paths().iter().any(|p| p.is_seed));
    let last = source.last_iteration().unwrap();
    assert!(last.major_axis.is_some(), "later iterations sample inside an ellipse");

    // A closure is a source too.
    let mut straight_up = |_: &World, s: Vec2, g: Vec2| Some(vec![s, vec2(s.x, g.y), g]);
    let path = straight_up.next_path(&world, start, goal).unwrap();
    assert!(bank.fill_from(&mut straight_up, &world, 1) == 1 && bank.paths().iter().any(|p| p.points == path));
}

#[test]
fn rrt_source_forgets_its_ellipse_when_the_world_blocks_its_best_path() {
    let mut world = walled_world();
    let (start, goal) = (vec2(10.0, 10.0), vec2(90.0, 90.0));
    let mut source = EllipticRrtSource::new(1.25, RrtConfig::default(), 4).unwrap();
    for _ in 0..3 {
        source.next_path(&world, start, goal).unwrap();
    }
    let best = source.elliptic_rrt().unwrap().best_path().unwrap().to_vec();
    // Block the middle of the best path.
    let mid = best[best.len() / 2];
    let id = world.fresh_id();
    world.add(Obstacle::new(id.0, Shape::Circle { center: [mid.x, mid.y], radius: 3.0 })).unwrap();
    if !world.disc_collides(start, 1.25) && !world.disc_collides(goal, 1.25) {
        let path = source.next_path(&world, start, goal);
        assert_eq!(source.last_iteration().unwrap().major_axis, None, "back to sampling the bounds");
        if let Some(p) = path {
            assert!(!sampled_collides(&world, &p, 1.25));
        }
    }
}

proptest! {
    #[test]
    fn any_insert_sequence_keeps_the_bank_sorted_and_bounded(
        heights in proptest::collection::vec(-50.0..50.0f64, 0..60), capacity in 1usize..20,
    ) {
        let mut bank = PriorPathBank::with_capacity(START, GOAL, capacity).unwrap();
        for h in heights {
            let _ = bank.insert(detour(h)).unwrap();
            prop_assert!(bank.len() <= capacity);
            for w in bank.paths().windows(2) {
                prop_assert!(w[0].length <= w[1].length);
            }
        }
        let ids: HashSet<PathId> = bank.paths().iter().map(|p| p.id).collect();
        prop_assert_eq!(ids.len(), bank.len());
    }
}
