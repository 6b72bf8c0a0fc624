//! RRT* (Karaman & Frazzoli 2011) and Informed RRT* (Gammell et al. 2014) in the
//! plane, as anytime baselines for the prior-path planner: the tree keeps growing
//! and rewiring, and the best path length never increases.

use super::sampling::{Ellipse, SamplingRegion};
use super::setup::PlannerSetup;
use super::tree::{NodeGrid, Tree};
use crate::error::{require_finite, require_positive, Error, Result};
use crate::geometry::Vec2;
use crate::planner::{Plan, Planner, Progress, Status, Termination};
use crate::scenario::Scenario;
use crate::world::World;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of RRT* and Informed RRT*. Distances in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct RrtStarConfig {
    /// Largest edge length of an extension; also caps the rewiring radius (as OMPL's `range`).
    pub step_size: f64,
    /// Probability of sampling the goal instead of the region.
    pub goal_bias: f64,
    /// Nodes this close to the goal try a straight edge to the exact goal point.
    pub goal_tolerance: f64,
    /// The tree stops growing at this many nodes.
    pub max_nodes: usize,
    /// Added to the vehicle's half-width to get the disc radius checked along edges.
    pub margin: f64,
    /// `gamma = gamma_factor * gamma*` with Karaman-Frazzoli's bound
    /// `gamma* = 2 (1 + 1/d)^(1/d) (mu(X_free) / zeta_d)^(1/d)`, `d = 2`, `zeta_2 = pi`.
    /// Must exceed 1 for asymptotic optimality.
    pub gamma_factor: f64,
}

impl Default for RrtStarConfig {
    fn default() -> Self {
        RrtStarConfig {
            step_size: 10.0,
            goal_bias: 0.05,
            goal_tolerance: 3.0,
            max_nodes: 100_000,
            margin: 0.0,
            gamma_factor: 1.1,
        }
    }
}

impl RrtStarConfig {
    /// Checks every parameter; errors name the field.
    pub fn validate(&self) -> Result<()> {
        require_positive("step_size", self.step_size)?;
        require_finite("goal_bias", self.goal_bias)?;
        if !(0.0..=1.0).contains(&self.goal_bias) {
            return Err(Error::argument(
                "goal_bias",
                format!("must be in [0, 1], got {}", crate::error::Num(self.goal_bias)),
            ));
        }
        require_positive("goal_tolerance", self.goal_tolerance)?;
        if self.max_nodes < 2 {
            return Err(Error::argument("max_nodes", "must be at least 2"));
        }
        require_finite("margin", self.margin)?;
        if self.margin < 0.0 {
            return Err(Error::argument(
                "margin",
                format!("must not be negative, got {}", crate::error::Num(self.margin)),
            ));
        }
        require_positive("gamma_factor", self.gamma_factor)?;
        Ok(())
    }
}

/// An RRT* tree (optionally informed) from `start` toward `goal`.
#[derive(Clone, Debug)]
pub struct StarSearch {
    tree: Tree,
    grid: NodeGrid,
    children: Vec<Vec<usize>>,
    start: Vec2,
    goal: Vec2,
    radius: f64,
    informed: bool,
    region: SamplingRegion,
    free_measure: f64,
    goal_candidates: Vec<usize>,
    best_cost: f64,
    best_path: Option<Vec<Vec2>>,
    cost_history: Vec<(u64, f64)>,
    samples: u64,
    collision_checks: u64,
    near: Vec<usize>,
}

impl StarSearch {
    /// A tree holding only `start`. With `informed`, samples come from the ellipse
    /// `|p - start| + |p - goal| <= best cost` (intersected with the bounds) once a path exists.
    pub fn new(world: &World, start: Vec2, goal: Vec2, radius: f64, informed: bool, config: &RrtStarConfig) -> Self {
        let bounds = *world.bounds();
        let area = bounds.width() * bounds.height();
        let free_measure = area * (1.0 - world.coverage()).clamp(0.01, 1.0);
        let tree = Tree::new(start);
        let mut grid = NodeGrid::new(&bounds, 0.25 * config.step_size);
        grid.insert(0, tree.points());
        StarSearch {
            tree,
            grid,
            children: vec![Vec::new()],
            start,
            goal,
            radius,
            informed,
            region: SamplingRegion::new(bounds),
            free_measure,
            goal_candidates: Vec::new(),
            best_cost: f64::INFINITY,
            best_path: None,
            cost_history: Vec::new(),
            samples: 0,
            collision_checks: 0,
            near: Vec::new(),
        }
    }

    /// The rewiring radius for `n` nodes: `min(step_size, gamma sqrt(ln n / n))`. For
    /// the informed variant the measure is the smaller of the free area and the ellipse.
    pub fn rewire_radius(&self, n: usize, config: &RrtStarConfig) -> f64 {
        if n < 2 {
            return config.step_size;
        }
        let measure = match self.region.ellipses().first() {
            Some(e) if self.informed => self.free_measure.min(e.area()),
            _ => self.free_measure,
        };
        let gamma_star = 2.0 * (1.5f64).sqrt() * (measure / std::f64::consts::PI).sqrt();
        let n = n as f64;
        (config.gamma_factor * gamma_star * (n.ln() / n).sqrt()).min(config.step_size)
    }

    /// True when the tree holds `max_nodes` and cannot grow further.
    pub fn is_full(&self, config: &RrtStarConfig) -> bool {
        self.tree.len() >= config.max_nodes
    }

    fn check(&mut self, world: &World, a: Vec2, b: Vec2) -> bool {
        self.collision_checks += 1;
        !world.segment_collides(a, b, self.radius)
    }

    /// One sample: extend, choose the cheapest parent among the near nodes, rewire them.
    pub fn step<R: Rng + ?Sized>(&mut self, world: &World, config: &RrtStarConfig, rng: &mut R) {
        if self.is_full(config) {
            return;
        }
        self.samples += 1;
        let target = if rng.random::<f64>() < config.goal_bias {
            self.goal
        } else {
            match self.region.sample(rng) {
                Some(p) => p,
                None => return,
            }
        };
        let Some(nearest) = self.grid.nearest(target) else { return };
        let from = self.tree.points()[nearest];
        let d = target - from;
        let dist = d.length();
        if dist < 1e-9 {
            return;
        }
        let new = if dist <= config.step_size { target } else { from + d * (config.step_size / dist) };
        if !self.check(world, from, new) {
            return;
        }
        let r = self.rewire_radius(self.tree.len() + 1, config);
        let mut near = std::mem::take(&mut self.near);
        near.clear();
        self.grid.within(new, r, &mut near);

        // Choose the parent: candidates in increasing cost, the first with a free edge wins
        // (the nearest node's edge is already known to be free).
        let via_nearest = self.tree.costs()[nearest] + (new - from).length();
        let mut candidates: Vec<(f64, usize)> = near
            .iter()
            .filter(|&&x| x != nearest)
            .map(|&x| (self.tree.costs()[x] + (new - self.tree.points()[x]).length(), x))
            .filter(|&(c, _)| c < via_nearest)
            .collect();
        candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
        let (mut parent, mut cost) = (nearest, via_nearest);
        for (c, x) in candidates {
            let p = self.tree.points()[x];
            if self.check(world, p, new) {
                parent = x;
                cost = c;
                break;
            }
        }
        let idx = self.tree.push(new, parent, cost);
        self.children.push(Vec::new());
        self.children[parent].push(idx);
        self.grid.insert(idx, self.tree.points());

        // Rewire near nodes through the new one when that is shorter.
        for &x in &near {
            if x == parent {
                continue;
            }
            let px = self.tree.points()[x];
            let through_new = cost + (px - new).length();
            if through_new < self.tree.costs()[x] - 1e-9 && self.check(world, new, px) {
                let old_parent = self.tree.parents()[x].expect("only the root has no parent, and it costs 0");
                if let Some(pos) = self.children[old_parent].iter().position(|&c| c == x) {
                    self.children[old_parent].swap_remove(pos);
                }
                self.children[idx].push(x);
                let delta = through_new - self.tree.costs()[x];
                self.tree.set_parent(x, idx, through_new);
                let mut stack: Vec<usize> = self.children[x].clone();
                while let Some(y) = stack.pop() {
                    self.tree.set_cost(y, self.tree.costs()[y] + delta);
                    stack.extend_from_slice(&self.children[y]);
                }
            }
        }
        self.near = near;

        let to_goal = (self.goal - new).length();
        if to_goal <= 1e-9 || (to_goal <= config.goal_tolerance && self.check(world, new, self.goal)) {
            self.goal_candidates.push(idx);
        }
        self.update_best();
    }

    fn update_best(&mut self) {
        let best = self
            .goal_candidates
            .iter()
            .map(|&c| (self.tree.costs()[c] + (self.goal - self.tree.points()[c]).length(), c))
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let Some((cost, node)) = best {
            if cost < self.best_cost - 1e-9 {
                self.best_cost = cost;
                let mut path = self.tree.path_to(node);
                if (*path.last().expect("a tree path has its root") - self.goal).length() > 1e-9 {
                    path.push(self.goal);
                }
                self.best_path = Some(path);
                self.cost_history.push((self.samples, cost));
                if self.informed {
                    self.region.restrict(Ellipse::new(self.start, self.goal, cost));
                }
            }
        }
    }

    pub fn tree(&self) -> &Tree {
        &self.tree
    }

    /// Best path length so far (infinite before the first path).
    pub fn best_cost(&self) -> f64 {
        self.best_cost
    }

    pub fn best_path(&self) -> Option<&[Vec2]> {
        self.best_path.as_deref()
    }

    /// `(samples drawn, best cost)` at every improvement: non-increasing by construction.
    pub fn cost_history(&self) -> &[(u64, f64)] {
        &self.cost_history
    }

    pub fn samples(&self) -> u64 {
        self.samples
    }

    pub fn collision_checks(&self) -> u64 {
        self.collision_checks
    }

    /// The sampling region (the informed ellipse, once a path exists, for Informed RRT*).
    pub fn region(&self) -> &SamplingRegion {
        &self.region
    }
}

/// Shared state of the two star planners.
#[derive(Clone, Debug)]
struct StarPlanner {
    setup: PlannerSetup,
    config: RrtStarConfig,
    informed: bool,
    search: StarSearch,
    rng: ChaCha8Rng,
}

/// The planner name of RRT* or, `informed`, Informed RRT*.
fn label(informed: bool) -> &'static str {
    if informed {
        "informed-rrt-star"
    } else {
        "rrt-star"
    }
}

impl StarPlanner {
    fn new(scenario: &Scenario, seed: u64, config: RrtStarConfig, informed: bool) -> Result<Self> {
        config.validate()?;
        let setup = PlannerSetup::new(scenario, config.margin, label(informed));
        let search =
            StarSearch::new(setup.world(), setup.start.position(), setup.goal, setup.radius, informed, &config);
        Ok(StarPlanner { setup, config, informed, search, rng: ChaCha8Rng::seed_from_u64(seed) })
    }

    fn label(&self) -> &'static str {
        label(self.informed)
    }

    fn solve(&mut self, termination: &Termination) -> Status {
        if let Some((s, _)) = &self.setup.known {
            return *s;
        }
        let mut state = termination.start();
        while !state.done() {
            if self.search.is_full(&self.config) {
                break;
            }
            let before = self.search.best_cost();
            self.search.step(self.setup.world(), &self.config, &mut self.rng);
            state.iteration(self.search.best_cost());
            if self.search.best_cost() != before {
                self.setup.report_cost(&mut state, self.label(), self.search.best_path());
            }
        }
        if state.flags().iter().any(|f| f.is_set()) {
            return Status::Interrupted;
        }
        let without = if self.search.is_full(&self.config) { Status::NoPriorPath } else { Status::Timeout };
        self.setup.status(self.label(), self.search.best_path(), without, PlannerSetup::proof_allowance(&state))
    }

    fn clear(&mut self) {
        let s = &self.setup;
        self.search = StarSearch::new(s.world(), s.start.position(), s.goal, s.radius, self.informed, &self.config);
    }

    fn progress(&self) -> Progress {
        let mut p = Progress::new();
        p.insert("best cost".into(), self.search.best_cost());
        p.insert("iterations".into(), self.search.samples() as f64);
        p.insert("nodes".into(), self.search.tree().len() as f64);
        p.insert("samples".into(), self.search.samples() as f64);
        p.insert("collision checks".into(), self.search.collision_checks() as f64);
        p
    }
}

macro_rules! star_planner {
    ($(#[$doc:meta])* $name:ident, $label:literal, $informed:literal) => {
        $(#[$doc])*
        #[derive(Clone, Debug)]
        pub struct $name(StarPlanner);

        impl $name {
            pub fn new(scenario: &Scenario, seed: u64, config: RrtStarConfig) -> Result<Self> {
                StarPlanner::new(scenario, seed, config, $informed).map($name)
            }

            /// The growing tree, for drawing.
            pub fn tree(&self) -> &Tree {
                self.0.search.tree()
            }

            /// The search itself (cost history, region, counters).
            pub fn search(&self) -> &StarSearch {
                &self.0.search
            }

            /// Disc radius used for collision checks (m).
            pub fn radius(&self) -> f64 {
                self.0.setup.radius
            }
        }

        impl Planner for $name {
            fn name(&self) -> &str {
                $label
            }
            fn solve(&mut self, termination: &Termination) -> Status {
                self.0.solve(termination)
            }
            fn best(&self) -> Option<Plan> {
                self.0.setup.best($label, self.0.search.best_path())
            }
            fn status_detail(&self) -> Option<String> {
                self.0.setup.unreachable.get().cloned().flatten().map(|d| d.message())
            }
            fn clear(&mut self) {
                self.0.clear()
            }
            fn progress(&self) -> Progress {
                self.0.progress()
            }
            fn tree_edges(&self) -> Vec<[Vec2; 2]> {
                self.0.search.tree().edges().map(|(a, b)| [a, b]).collect()
            }
        }
    };
}

star_planner!(
    /// The `rrt-star` planner: anytime RRT*; one termination iteration is one sample.
    /// Progress: `best cost` (m), `iterations` (= samples), `nodes`, `samples`, `collision checks`.
    RrtStarPlanner,
    "rrt-star",
    false
);

star_planner!(
    /// The `informed-rrt-star` planner: RRT* that, once a path of cost `c` exists,
    /// samples only the ellipse `|p - start| + |p - goal| <= c` (direct sampling, no
    /// tree pruning). Same progress values as `rrt-star`.
    InformedRrtStarPlanner,
    "informed-rrt-star",
    true
);
