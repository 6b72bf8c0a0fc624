//! RRT with elliptic limits as a prior-path source for the bank (paper Fig. 4).

use super::basic::{EllipticRrt, RrtConfig, RrtIteration};
use crate::error::{require_finite, Error, Result};
use crate::geometry::Vec2;
use crate::optimize::bank::PriorPathSource;
use crate::problem::Problem;
use crate::scenario::Scenario;
use crate::world::World;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Disc radius prior paths are planned for: the vehicle's half-width plus `margin`,
/// or plus the largest margin that still fits at both the start and the goal.
pub fn prior_path_radius(world: &World, problem: &Problem, margin: f64) -> f64 {
    let half = 0.5 * problem.vehicle.width;
    let room = |p: Vec2| world.point_clearance(p, half + margin + 1.0) - half;
    let fits = room(problem.task.start.position()).min(room(problem.task.goal.position()));
    half + margin.min(fits - 1e-3).max(0.0)
}

/// Each `next_path` call runs one elliptic-limit iteration and returns its
/// (simplified) path. The ellipses are kept while start, goal and bounds stay the
/// same and the shortest path found still is collision-free; when a world change
/// makes that path collide, the region goes back to the bounds, since the ellipse
/// is only justified by an existing path of its length.
#[derive(Clone, Debug)]
pub struct EllipticRrtSource {
    radius: f64,
    config: RrtConfig,
    rng: ChaCha8Rng,
    rrt: Option<EllipticRrt>,
    last: Option<RrtIteration>,
}

impl EllipticRrtSource {
    /// A source for a disc of `radius` (m), seeded with `seed`.
    pub fn new(radius: f64, config: RrtConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        require_finite("radius", radius)?;
        if radius < 0.0 {
            return Err(Error::argument("radius", format!("must not be negative, got {}", crate::error::Num(radius))));
        }
        Ok(EllipticRrtSource { radius, config, rng: ChaCha8Rng::seed_from_u64(seed), rrt: None, last: None })
    }

    /// A source for the scenario's vehicle: radius = half-width + margin, where the
    /// margin is `config.margin` or, when the start or the goal lies closer to a wall
    /// than that (a task on a narrow grid street), the largest margin that still fits
    /// at both ends, so the search can begin at all.
    pub fn for_scenario(scenario: &Scenario, config: RrtConfig, seed: u64) -> Result<Self> {
        let radius = prior_path_radius(&scenario.world, &scenario.problem, config.margin);
        let margin = radius - 0.5 * scenario.problem.vehicle.width;
        Self::new(radius, RrtConfig { margin, ..config }, seed)
    }

    /// The last iteration run (nodes, samples, tree), for drawing and statistics.
    pub fn last_iteration(&self) -> Option<&RrtIteration> {
        self.last.as_ref()
    }

    /// The iterations' state (region, best path), once a path was asked for.
    pub fn elliptic_rrt(&self) -> Option<&EllipticRrt> {
        self.rrt.as_ref()
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }
}

impl PriorPathSource for EllipticRrtSource {
    fn next_path(&mut self, world: &World, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>> {
        let same_problem = self
            .rrt
            .as_ref()
            .is_some_and(|r| r.start() == start && r.goal() == goal && r.region().bounds() == world.bounds());
        if !same_problem {
            self.rrt = Some(EllipticRrt::new(*world.bounds(), start, goal, self.radius, self.config.clone()).ok()?);
        }
        let rrt = self.rrt.as_mut()?;
        let best_collides =
            rrt.best_path().is_some_and(|p| p.windows(2).any(|s| world.segment_collides(s[0], s[1], self.radius)));
        if best_collides {
            rrt.reset();
        }
        let it = rrt.iterate(world, &mut self.rng);
        let path = it.path.clone();
        self.last = Some(it);
        path
    }
}
