//! RRT for a disc of the vehicle's half-width, repeated with elliptic sampling
//! limits (paper section III, Fig. 3, 6, 7).

use super::sampling::{Ellipse, SamplingRegion};
use super::setup::PlannerSetup;
use super::simplify::simplify_path;
use super::tree::{NodeGrid, Tree};
use crate::error::{require_finite, require_positive, Error, Result};
use crate::geometry::{polyline_length, Vec2};
use crate::planner::{Plan, Planner, Progress, Status, Termination};
use crate::scenario::Scenario;
use crate::world::{Bounds, World};
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Parameters of RRT with elliptic limits. Distances in metres.
#[derive(Clone, Debug, PartialEq)]
pub struct RrtConfig {
    /// Largest edge length: a new node is at most this far from its parent.
    pub step_size: f64,
    /// Probability of sampling the goal instead of the region.
    pub goal_bias: f64,
    /// A new node this close to the goal tries a straight edge to the exact goal point.
    pub goal_tolerance: f64,
    /// Samples one tree may draw before the iteration is declared failed.
    pub max_samples: u64,
    /// Nodes one tree may hold before the iteration is declared failed.
    pub max_nodes: usize,
    /// Added to the vehicle's half-width to get the disc radius checked along edges.
    pub margin: f64,
    /// Simplify each found path by shortcuts (paper Fig. 8e).
    pub simplify: bool,
    /// Random shortcut attempts after the line-of-sight pass (0 = greedy only).
    pub shortcut_attempts: usize,
    /// Restrict each iteration's sampling to the previous paths' ellipse (paper Fig. 3);
    /// `false` gives plain restarts, the baseline of Fig. 6/7.
    pub elliptic_limit: bool,
    /// Which length of iteration k's path is the major axis `l_k` of `E_k`.
    pub limit_length: LimitLength,
}

/// The path length that sets the next ellipse's major axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LimitLength {
    /// The simplified path's length: the tightest region that still contains every
    /// path at least as short as the best one found.
    Simplified,
    /// The raw tree path's length: a looser region. Near the optimum the simplified
    /// ellipse leaves only a thin band around the shortest path, which RRT needs
    /// many nodes to thread; this keeps more room (the default).
    #[default]
    Raw,
}

impl Default for RrtConfig {
    fn default() -> Self {
        RrtConfig {
            step_size: 3.0,
            goal_bias: 0.05,
            goal_tolerance: 3.0,
            max_samples: 200_000,
            max_nodes: 50_000,
            margin: 0.0,
            simplify: true,
            shortcut_attempts: 100,
            elliptic_limit: true,
            limit_length: LimitLength::Raw,
        }
    }
}

impl RrtConfig {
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
        if self.max_samples == 0 {
            return Err(Error::argument("max_samples", "must be at least 1"));
        }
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
        Ok(())
    }
}

/// Where one tree search stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SearchState {
    Growing,
    Reached,
    /// Sample or node budget used up, the region is empty, or start/goal collide.
    Exhausted,
}

/// One RRT tree growing from `start` toward `goal` inside a sampling region.
#[derive(Clone, Debug)]
pub struct RrtSearch {
    tree: Tree,
    grid: NodeGrid,
    start: Vec2,
    goal: Vec2,
    radius: f64,
    region: SamplingRegion,
    goal_node: Option<usize>,
    samples: u64,
    collision_checks: u64,
    state: SearchState,
}

impl RrtSearch {
    /// A tree holding only `start`. `radius` is the disc swept along edges.
    pub fn new(start: Vec2, goal: Vec2, radius: f64, region: SamplingRegion, config: &RrtConfig) -> Self {
        let grid = NodeGrid::new(region.bounds(), 0.5 * config.step_size);
        let mut search = RrtSearch {
            tree: Tree::new(start),
            grid,
            start,
            goal,
            radius,
            region,
            goal_node: None,
            samples: 0,
            collision_checks: 0,
            state: SearchState::Growing,
        };
        search.grid.insert(0, search.tree.points());
        search
    }

    /// Draws one sample and extends the tree toward it by at most `step_size`.
    pub fn step<R: Rng + ?Sized>(&mut self, world: &World, config: &RrtConfig, rng: &mut R) -> SearchState {
        if self.state != SearchState::Growing {
            return self.state;
        }
        if self.samples == 0 && self.tree.len() == 1 {
            self.collision_checks += 2;
            if world.disc_collides(self.start, self.radius) || world.disc_collides(self.goal, self.radius) {
                self.state = SearchState::Exhausted;
                return self.state;
            }
        }
        if self.samples >= config.max_samples || self.tree.len() >= config.max_nodes {
            self.state = SearchState::Exhausted;
            return self.state;
        }
        self.samples += 1;
        let target = if rng.random::<f64>() < config.goal_bias {
            self.goal
        } else {
            match self.region.sample(rng) {
                Some(p) => p,
                None => {
                    self.state = SearchState::Exhausted;
                    return self.state;
                }
            }
        };
        let Some(near) = self.grid.nearest(target) else {
            return self.state;
        };
        let from = self.tree.points()[near];
        let d = target - from;
        let dist = d.length();
        if dist < 1e-9 {
            return self.state;
        }
        let new = if dist <= config.step_size { target } else { from + d * (config.step_size / dist) };
        self.collision_checks += 1;
        if world.segment_collides(from, new, self.radius) {
            return self.state;
        }
        let cost = self.tree.costs()[near] + (new - from).length();
        let idx = self.tree.push(new, near, cost);
        self.grid.insert(idx, self.tree.points());
        let to_goal = (self.goal - new).length();
        if to_goal <= 1e-9 {
            self.goal_node = Some(idx);
            self.state = SearchState::Reached;
        } else if to_goal <= config.goal_tolerance {
            self.collision_checks += 1;
            if !world.segment_collides(new, self.goal, self.radius) {
                let g = self.tree.push(self.goal, idx, cost + to_goal);
                self.grid.insert(g, self.tree.points());
                self.goal_node = Some(g);
                self.state = SearchState::Reached;
            }
        }
        self.state
    }

    /// Steps until the goal is reached or the budget is used up.
    pub fn run<R: Rng + ?Sized>(&mut self, world: &World, config: &RrtConfig, rng: &mut R) -> SearchState {
        while self.step(world, config, rng) == SearchState::Growing {}
        self.state
    }

    pub fn state(&self) -> SearchState {
        self.state
    }

    /// The tree path from start to goal, once reached.
    pub fn path(&self) -> Option<Vec<Vec2>> {
        self.goal_node.map(|g| self.tree.path_to(g))
    }

    pub fn tree(&self) -> &Tree {
        &self.tree
    }

    pub fn into_tree(self) -> Tree {
        self.tree
    }

    pub fn samples(&self) -> u64 {
        self.samples
    }

    pub fn collision_checks(&self) -> u64 {
        self.collision_checks
    }

    pub fn region(&self) -> &SamplingRegion {
        &self.region
    }
}

/// The outcome of one elliptic-limit iteration (one tree), as plotted in Fig. 6/7.
#[derive(Clone, Debug, PartialEq)]
pub struct RrtIteration {
    /// 0-based iteration number `k`.
    pub index: usize,
    /// Major axis of the ellipse this iteration sampled in (`None`: the bounds, `C_0`).
    pub major_axis: Option<f64>,
    /// Nodes in the tree when the iteration ended (root and goal included).
    pub nodes: usize,
    pub samples: u64,
    /// Checks made growing the tree and simplifying its path.
    pub collision_checks: u64,
    /// The tree path, if the goal was reached.
    pub raw_path: Option<Vec<Vec2>>,
    /// The simplified path (equal to `raw_path` when simplification is off).
    pub path: Option<Vec<Vec2>>,
    pub raw_length: Option<f64>,
    pub length: Option<f64>,
    /// The iteration's tree, for drawing.
    pub tree: Tree,
}

/// What one [`EllipticRrt::step`] did.
#[derive(Clone, Debug, PartialEq)]
pub enum RrtStep {
    /// One sample drawn; the current tree is still growing.
    Sampled,
    /// The current tree finished (reached the goal or used its budget).
    Finished(Box<RrtIteration>),
}

/// RRT repeated with elliptic sampling limits (paper section III).
///
/// Iteration `k + 1` samples in `C_{k+1} = C_k ∩ E_k`. By default the major axis `l_k`
/// of `E_k` is the raw tree path's length ([`LimitLength::Raw`]), which leaves RRT
/// room to thread the region; [`LimitLength::Simplified`] uses the shorter simplified
/// path (like any path it lies inside the ellipse of its own length, so the optimum is
/// never cut off, but near the optimum the band gets too thin for RRT). Since
/// all ellipses share the foci, the intersection is the one with the smallest major
/// axis. A failed iteration leaves the region unchanged.
#[derive(Clone, Debug)]
pub struct EllipticRrt {
    start: Vec2,
    goal: Vec2,
    radius: f64,
    config: RrtConfig,
    region: SamplingRegion,
    current: Option<RrtSearch>,
    best: Option<Vec<Vec2>>,
    finished: usize,
    samples: u64,
    collision_checks: u64,
}

impl EllipticRrt {
    /// Iterations from `start` to `goal` for a disc of `radius` inside `bounds`.
    pub fn new(bounds: Bounds, start: Vec2, goal: Vec2, radius: f64, config: RrtConfig) -> Result<Self> {
        config.validate()?;
        bounds.validate().map_err(|e| e.in_field("bounds"))?;
        require_finite("radius", radius)?;
        if radius < 0.0 {
            return Err(Error::argument("radius", format!("must not be negative, got {}", crate::error::Num(radius))));
        }
        for (name, p) in [("start", start), ("goal", goal)] {
            if !(p.x.is_finite() && p.y.is_finite()) {
                return Err(Error::argument(name, "must be finite"));
            }
        }
        Ok(EllipticRrt {
            start,
            goal,
            radius,
            config,
            region: SamplingRegion::new(bounds),
            current: None,
            best: None,
            finished: 0,
            samples: 0,
            collision_checks: 0,
        })
    }

    /// One sample of the current tree; starts a new tree (in the current region) first if none grows.
    pub fn step<R: Rng + ?Sized>(&mut self, world: &World, rng: &mut R) -> RrtStep {
        let config = &self.config;
        let search = self
            .current
            .get_or_insert_with(|| RrtSearch::new(self.start, self.goal, self.radius, self.region.clone(), config));
        let before = (search.samples(), search.collision_checks());
        let state = search.step(world, config, rng);
        self.samples += search.samples() - before.0;
        self.collision_checks += search.collision_checks() - before.1;
        if state == SearchState::Growing {
            return RrtStep::Sampled;
        }
        let search = self.current.take().expect("a search was just stepped");
        RrtStep::Finished(Box::new(self.finish(world, search, rng)))
    }

    fn finish<R: Rng + ?Sized>(&mut self, world: &World, search: RrtSearch, rng: &mut R) -> RrtIteration {
        let major_axis = search.region().major_axis_for(self.start, self.goal);
        let raw_path = search.path();
        let mut checks = search.collision_checks();
        let path = raw_path.as_ref().map(|raw| {
            if self.config.simplify {
                let s = simplify_path(world, raw, self.radius, self.config.shortcut_attempts, rng);
                checks += s.collision_checks;
                self.collision_checks += s.collision_checks;
                s.points
            } else {
                raw.clone()
            }
        });
        let length = path.as_deref().map(polyline_length);
        let raw_length = raw_path.as_deref().map(polyline_length);
        if let (Some(p), Some(l), Some(raw_l)) = (&path, length, raw_length) {
            if self.config.elliptic_limit {
                let axis = match self.config.limit_length {
                    LimitLength::Simplified => l,
                    LimitLength::Raw => raw_l,
                };
                self.region.restrict(Ellipse::new(self.start, self.goal, axis));
            }
            if !matches!(self.best_length(), Some(b) if b <= l) {
                self.best = Some(p.clone());
            }
        }
        let index = self.finished;
        self.finished += 1;
        RrtIteration {
            index,
            major_axis,
            nodes: search.tree().len(),
            samples: search.samples(),
            collision_checks: checks,
            raw_length,
            raw_path,
            path,
            length,
            tree: search.into_tree(),
        }
    }

    /// Runs one whole iteration (one tree).
    pub fn iterate<R: Rng + ?Sized>(&mut self, world: &World, rng: &mut R) -> RrtIteration {
        loop {
            if let RrtStep::Finished(it) = self.step(world, rng) {
                return *it;
            }
        }
    }

    /// Runs `iterations` whole iterations and returns each one's result (Fig. 6/7).
    pub fn run<R: Rng + ?Sized>(&mut self, world: &World, iterations: usize, rng: &mut R) -> Vec<RrtIteration> {
        (0..iterations).map(|_| self.iterate(world, rng)).collect()
    }

    /// The same problem and configuration with nothing found yet (counters at zero).
    pub fn restarted(&self) -> Self {
        EllipticRrt {
            region: SamplingRegion::new(*self.region.bounds()),
            current: None,
            best: None,
            finished: 0,
            samples: 0,
            collision_checks: 0,
            config: self.config.clone(),
            ..*self
        }
    }

    /// Forgets the ellipses and the best path (after a world change made them invalid).
    pub fn reset(&mut self) {
        self.region.reset();
        self.current = None;
        self.best = None;
    }

    /// Shortest (simplified) path found so far.
    pub fn best_path(&self) -> Option<&[Vec2]> {
        self.best.as_deref()
    }

    pub fn best_length(&self) -> Option<f64> {
        self.best.as_deref().map(polyline_length)
    }

    /// The region the next tree samples in.
    pub fn region(&self) -> &SamplingRegion {
        &self.region
    }

    /// The tree currently growing, if any.
    pub fn current_tree(&self) -> Option<&Tree> {
        self.current.as_ref().map(RrtSearch::tree)
    }

    /// Iterations finished so far (successful or not).
    pub fn finished_iterations(&self) -> usize {
        self.finished
    }

    /// Samples drawn over all iterations.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// Collision checks over all iterations (growth and simplification).
    pub fn collision_checks(&self) -> u64 {
        self.collision_checks
    }

    pub fn start(&self) -> Vec2 {
        self.start
    }

    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    pub fn radius(&self) -> f64 {
        self.radius
    }

    pub fn config(&self) -> &RrtConfig {
        &self.config
    }
}

/// The `rrt` planner: RRT restarted with elliptic limits, keeping the shortest
/// simplified path. One termination iteration is one sample. Progress: `best cost`
/// (length in m, infinite before the first path), `iterations` (finished trees),
/// `nodes` (in the current tree, or the last finished one), `samples`, `collision checks`.
#[derive(Clone, Debug)]
pub struct RrtPlanner {
    setup: PlannerSetup,
    rrt: EllipticRrt,
    rng: ChaCha8Rng,
    history: Vec<RrtIteration>,
    last_tree: Tree,
}

impl RrtPlanner {
    pub fn new(scenario: &Scenario, seed: u64, config: RrtConfig) -> Result<Self> {
        config.validate()?;
        let setup = PlannerSetup::new(scenario, config.margin, "rrt");
        let rrt = EllipticRrt::new(*setup.world().bounds(), setup.start.position(), setup.goal, setup.radius, config)?;
        Ok(RrtPlanner {
            last_tree: Tree::new(setup.start.position()),
            setup,
            rrt,
            rng: ChaCha8Rng::seed_from_u64(seed),
            history: Vec::new(),
        })
    }

    /// Finished iterations. To bound memory only the latest keeps its tree; the
    /// others have an empty `tree`.
    pub fn iterations(&self) -> &[RrtIteration] {
        &self.history
    }

    /// The tree growing now, or the last finished one.
    pub fn latest_tree(&self) -> &Tree {
        match self.rrt.current_tree() {
            Some(t) if t.len() > 1 => t,
            _ => &self.last_tree,
        }
    }

    /// The underlying iterations (region, best path, counters).
    pub fn elliptic_rrt(&self) -> &EllipticRrt {
        &self.rrt
    }

    /// Disc radius used for collision checks (m).
    pub fn radius(&self) -> f64 {
        self.setup.radius
    }
}

impl Planner for RrtPlanner {
    fn name(&self) -> &str {
        "rrt"
    }

    fn solve(&mut self, termination: &Termination) -> Status {
        if let Some((s, _)) = &self.setup.known {
            return *s;
        }
        let mut state = termination.start();
        while !state.done() {
            let before = self.rrt.best_length();
            let step = self.rrt.step(self.setup.world(), &mut self.rng);
            state.iteration(self.rrt.best_length().unwrap_or(f64::INFINITY));
            if self.rrt.best_length() != before {
                self.setup.report_cost(&mut state, "rrt", self.rrt.best_path());
            }
            if let RrtStep::Finished(mut it) = step {
                if it.path.is_none() && self.rrt.best_path().is_none() {
                    self.last_tree = std::mem::take(&mut it.tree);
                    self.history.push(*it);
                    return self.setup.status(
                        self.name(),
                        None,
                        Status::NoPriorPath,
                        PlannerSetup::proof_allowance(&state),
                    );
                }
                if let Some(prev) = self.history.last_mut() {
                    prev.tree = Tree::default();
                }
                self.last_tree = it.tree.clone();
                self.history.push(*it);
            }
        }
        if state.flags().iter().any(|f| f.is_set()) {
            return Status::Interrupted;
        }
        self.setup.status(self.name(), self.rrt.best_path(), Status::Timeout, PlannerSetup::proof_allowance(&state))
    }

    fn best(&self) -> Option<Plan> {
        self.setup.best(self.name(), self.rrt.best_path())
    }

    fn status_detail(&self) -> Option<String> {
        self.setup.unreachable.get().cloned().flatten().map(|d| d.message())
    }

    fn clear(&mut self) {
        self.rrt = self.rrt.restarted();
        self.history.clear();
        self.last_tree = Tree::new(self.setup.start.position());
    }

    fn progress(&self) -> Progress {
        let mut p = Progress::new();
        p.insert("best cost".into(), self.rrt.best_length().unwrap_or(f64::INFINITY));
        p.insert("iterations".into(), self.rrt.finished_iterations() as f64);
        p.insert("nodes".into(), self.latest_tree().len() as f64);
        p.insert("samples".into(), self.rrt.samples() as f64);
        p.insert("collision checks".into(), self.rrt.collision_checks() as f64);
        p
    }

    /// The tree growing now, or the last finished one (as [`Self::latest_tree`]).
    fn tree_edges(&self) -> Vec<[Vec2; 2]> {
        self.latest_tree().edges().map(|(a, b)| [a, b]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Pose, Shape};
    use crate::planner::rrt::{InformedRrtStarPlanner, RrtStarConfig, RrtStarPlanner};
    use crate::scenario::{GoalRegion, Task};
    use crate::vehicle::Vehicle;
    use crate::world::Obstacle;

    /// 100 x 100 m with two walls between start (5, 5) and goal (95, 95).
    fn walled_scenario() -> Scenario {
        let rect = |id, min: [f64; 2], max: [f64; 2]| {
            Obstacle::new(id, Shape::aabb_rect(vec2(min[0], min[1]), vec2(max[0], max[1])))
        };
        let world = World::new(
            Bounds::new(0.0, 0.0, 100.0, 100.0),
            vec![rect(1, [30.0, 0.0], [40.0, 70.0]), rect(2, [60.0, 30.0], [70.0, 100.0])],
        )
        .unwrap();
        let task = Task { start: Pose::new(5.0, 5.0, 0.0), goal: GoalRegion::point(95.0, 95.0, 2.0) };
        Scenario::new("walled", world, Vehicle::paper_car(), task).unwrap()
    }

    #[test]
    fn every_rrt_planner_exposes_a_collision_free_tree_after_solving() {
        let scenario = walled_scenario();
        let radius = 0.5 * scenario.problem.vehicle.width;
        let mut planners: Vec<Box<dyn Planner>> = vec![
            Box::new(RrtPlanner::new(&scenario, 1, RrtConfig::default()).unwrap()),
            Box::new(RrtStarPlanner::new(&scenario, 1, RrtStarConfig::default()).unwrap()),
            Box::new(InformedRrtStarPlanner::new(&scenario, 1, RrtStarConfig::default()).unwrap()),
        ];
        for p in &mut planners {
            assert!(p.tree_edges().is_empty(), "{}: no tree before solving", p.name());
            let status = p.solve(&Termination::Iterations(3000).or(Termination::time_secs(30.0)));
            let plan = p.best().unwrap_or_else(|| panic!("{}: no path ({status:?})", p.name()));
            // The status is the validity checker's verdict on the plan.
            assert_eq!(plan.status, status, "{}", p.name());
            assert_eq!(status == Status::Reached, plan.metrics.as_ref().unwrap().valid, "{}", p.name());
            let edges = p.tree_edges();
            assert!(edges.len() > 10, "{}: {} edges", p.name(), edges.len());
            // Independent check: discs at <= 0.1 m spacing along every edge.
            for [a, b] in &edges {
                let n = ((*b - *a).length() / 0.1).ceil().max(1.0) as usize;
                for k in 0..=n {
                    let q = *a + (*b - *a) * (k as f64 / n as f64);
                    assert!(
                        !scenario.world.disc_collides(q, radius),
                        "{}: edge {a:?}-{b:?} collides at {q:?}",
                        p.name()
                    );
                }
            }
        }
    }
}
