//! Bidirectional RRT (RRT-Connect, Kuffner & LaValle 2000) as a prior-path source
//! for worlds too large for a clearance map in memory: one tree grows from the
//! start and one from the goal; each sample extends one tree a step and the other
//! greedily toward the new node, and the trees swap roles.

use super::simplify::simplify_path;
use super::source::prior_path_radius;
use super::tree::{NodeGrid, Tree};
use super::RrtConfig;
use crate::error::{require_finite, Error, Num, Result};
use crate::geometry::Vec2;
use crate::optimize::bank::PriorPathSource;
use crate::scenario::Scenario;
use crate::world::World;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One tree and its neighbour index.
struct Growing {
    tree: Tree,
    grid: NodeGrid,
}

impl Growing {
    fn new(world: &World, root: Vec2, step: f64) -> Self {
        let tree = Tree::new(root);
        let mut grid = NodeGrid::new(world.bounds(), 0.5 * step);
        grid.insert(0, tree.points());
        Growing { tree, grid }
    }

    /// One step of at most `step` from the node nearest to `target`; the new node, if free.
    fn extend(&mut self, world: &World, target: Vec2, step: f64, radius: f64, checks: &mut u64) -> Option<usize> {
        let near = self.grid.nearest(target)?;
        let from = self.tree.points()[near];
        let d = target - from;
        let dist = d.length();
        if dist < 1e-9 {
            return Some(near);
        }
        let new = if dist <= step { target } else { from + d * (step / dist) };
        *checks += 1;
        if world.segment_collides(from, new, radius) {
            return None;
        }
        let idx = self.tree.push(new, near, self.tree.costs()[near] + (new - from).length());
        self.grid.insert(idx, self.tree.points());
        Some(idx)
    }
}

/// Outcome of one [`rrt_connect`] search.
#[derive(Clone, Debug, PartialEq)]
pub struct ConnectResult {
    /// The simplified path from start to goal, if the trees met.
    pub path: Option<Vec<Vec2>>,
    pub samples: u64,
    /// Nodes of both trees.
    pub nodes: usize,
    pub collision_checks: u64,
}

/// RRT-Connect from `start` to `goal` for a disc of `radius`, with `config`'s step
/// size, sample and node budgets and shortcut settings (goal bias and elliptic
/// limits do not apply: the goal tree replaces them).
pub fn rrt_connect<R: Rng + ?Sized>(
    world: &World,
    start: Vec2,
    goal: Vec2,
    radius: f64,
    config: &RrtConfig,
    rng: &mut R,
) -> ConnectResult {
    let mut checks = 2;
    let result = |path, samples, nodes, checks| ConnectResult { path, samples, nodes, collision_checks: checks };
    if world.disc_collides(start, radius) || world.disc_collides(goal, radius) {
        return result(None, 0, 0, checks);
    }
    checks += 1;
    if !world.segment_collides(start, goal, radius) {
        return result(Some(vec![start, goal]), 0, 2, checks);
    }
    let step = config.step_size;
    let mut trees = [Growing::new(world, start, step), Growing::new(world, goal, step)];
    let b = *world.bounds();
    let mut samples = 0;
    while samples < config.max_samples && trees[0].tree.len() + trees[1].tree.len() < config.max_nodes {
        samples += 1;
        let q = Vec2::new(b.min[0] + rng.random::<f64>() * b.width(), b.min[1] + rng.random::<f64>() * b.height());
        let (a, other) = trees.split_at_mut(1);
        let (grow, reach) = (&mut a[0], &mut other[0]);
        if let Some(new) = grow.extend(world, q, step, radius, &mut checks) {
            let target = grow.tree.points()[new];
            // Connect: the other tree steps toward the new node until it is blocked or there.
            let mut met = None;
            while let Some(k) = reach.extend(world, target, step, radius, &mut checks) {
                if (reach.tree.points()[k] - target).length() <= 1e-9 {
                    met = Some(k);
                    break;
                }
                if reach.tree.len() + grow.tree.len() >= config.max_nodes {
                    break;
                }
            }
            if let Some(k) = met {
                let mut half_a = grow.tree.path_to(new);
                let mut half_b = reach.tree.path_to(k);
                half_b.pop(); // the meeting point is in both halves
                half_b.reverse();
                half_a.extend(half_b);
                // The tree grown from the goal holds the path reversed.
                if half_a.first() != Some(&start) {
                    half_a.reverse();
                }
                let nodes = trees[0].tree.len() + trees[1].tree.len();
                let path = if config.simplify {
                    let s = simplify_path(world, &half_a, radius, config.shortcut_attempts, rng);
                    checks += s.collision_checks;
                    s.points
                } else {
                    half_a
                };
                return result(Some(path), samples, nodes, checks);
            }
        }
        trees.swap(0, 1);
    }
    let nodes = trees[0].tree.len() + trees[1].tree.len();
    result(None, samples, nodes, checks)
}

/// [`PriorPathSource`] running one seeded [`rrt_connect`] search per call.
#[derive(Clone, Debug)]
pub struct RrtConnectSource {
    radius: f64,
    config: RrtConfig,
    rng: ChaCha8Rng,
    last: Option<ConnectResult>,
}

impl RrtConnectSource {
    /// A source for a disc of `radius` (m), seeded with `seed`.
    ///
    /// # Errors
    /// When `config` is invalid or `radius` negative or not finite.
    pub fn new(radius: f64, config: RrtConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        require_finite("radius", radius)?;
        if radius < 0.0 {
            return Err(Error::argument("radius", format!("must not be negative, got {}", Num(radius))));
        }
        Ok(RrtConnectSource { radius, config, rng: ChaCha8Rng::seed_from_u64(seed), last: None })
    }

    /// A source for the scenario's vehicle, with the radius of [`prior_path_radius`].
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn for_scenario(scenario: &Scenario, config: RrtConfig, seed: u64) -> Result<Self> {
        let radius = prior_path_radius(&scenario.world, &scenario.problem, config.margin);
        Self::new(radius, config, seed)
    }

    /// The last search's statistics.
    pub fn last(&self) -> Option<&ConnectResult> {
        self.last.as_ref()
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl PriorPathSource for RrtConnectSource {
    fn next_path(&mut self, world: &World, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>> {
        let r = rrt_connect(world, start, goal, self.radius, &self.config, &mut self.rng);
        let path = r.path.clone();
        self.last = Some(r);
        path
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::world::{Bounds, Obstacle};

    /// Two walls with offset gaps: a path must zigzag through both.
    fn zigzag() -> World {
        let rect = |x0, y0, x1, y1| Shape::aabb_rect(vec2(x0, y0), vec2(x1, y1));
        World::new(
            Bounds::new(0.0, 0.0, 100.0, 60.0),
            vec![Obstacle::new(0, rect(30.0, 0.0, 33.0, 50.0)), Obstacle::new(1, rect(65.0, 10.0, 68.0, 60.0))],
        )
        .unwrap()
    }

    #[test]
    fn connects_through_offset_gaps_and_is_reproducible() {
        let w = zigzag();
        let (a, b) = (vec2(5.0, 30.0), vec2(95.0, 30.0));
        let config = RrtConfig::default();
        let run = |seed| rrt_connect(&w, a, b, 1.5, &config, &mut ChaCha8Rng::seed_from_u64(seed));
        let r = run(3);
        let path = r.path.clone().expect("a path through both gaps");
        assert_eq!((path[0], *path.last().unwrap()), (a, b));
        for s in path.windows(2) {
            assert!(!w.segment_collides(s[0], s[1], 1.5));
        }
        assert_eq!(run(3), r, "same seed, same search");
        let mut src = RrtConnectSource::new(1.5, config, 3).unwrap();
        assert!(src.next_path(&w, a, b).is_some());
        assert!(src.last().unwrap().nodes >= 2);
    }

    #[test]
    fn a_walled_off_goal_exhausts_the_budget() {
        let mut w = zigzag();
        w.add(Obstacle::new(5, Shape::aabb_rect(vec2(80.0, 0.0), vec2(82.0, 60.0)))).unwrap();
        let config = RrtConfig { max_samples: 2000, ..RrtConfig::default() };
        let r = rrt_connect(&w, vec2(5.0, 30.0), vec2(95.0, 30.0), 1.5, &config, &mut ChaCha8Rng::seed_from_u64(1));
        assert_eq!(r.path, None);
        assert_eq!(r.samples, 2000);
    }
}
