//! The anytime APA-APF planner (paper sections III-IV, Fig. 4).
//!
//! A path generator (RRT with elliptic sampling limits) fills the prior-path bank
//! while a genetic algorithm evolves the force weights; every evaluation picks a
//! prior path from the bank by roulette, rolls the field out through the transfer
//! function and scores the plan with the one evaluator. The best valid plan is
//! available at any moment; invalid plans (collision, local minimum) never are.
//!
//! Fast first plan: as soon as the generator adds a path, the current best weights
//! (the defaults at first) are rolled out on it at once, before a whole generation
//! is spent; the same mechanism answers world changes (reactive replanning,
//! paper section V / Fig. 10): [`ApaApf::apply_update`] changes the world, keeps
//! the best plan if it is still valid, else rolls the best weights out at once in
//! the new field, invalidates the bank paths that now collide and lets evolution
//! continue. Updates can also be sent from another thread while `solve` runs
//! ([`ApaApf::update_sender`]); `solve` applies them between evaluations.
//!
//! Repulsive genes belong to obstacle ids, not positions, so removing an obstacle
//! does not shift every other obstacle's weight; new obstacles get the mean weight.

use super::rollout::{rollout_after, RolloutConfig};
use super::{Plan, Planner, Progress, Status, Termination};
use crate::error::Result;
use crate::field::Weights;
use crate::geometry::{Pose, Vec2};
use crate::optimize::bank::{PathId, PriorPathBank, PriorPathSource};
use crate::optimize::ga::{Evaluation, GaConfig, GeneticAlgorithm};
use crate::optimize::{evaluate_in, EvaluatorConfig, Metrics};
use crate::planner::repair::detours_around;
use crate::planner::rrt::{prior_path_radius, EllipticRrtSource, RrtConfig};
use crate::scenario::Scenario;
use crate::world::{ObstacleId, World, WorldUpdate};
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

/// Parameters of the APA-APF planner.
#[derive(Clone, Debug)]
pub struct ApaApfConfig {
    pub ga: GaConfig,
    pub rollout: RolloutConfig,
    /// Prior-path generator settings; `margin` keeps prior paths away from walls
    /// so a car, not just a disc of its width, can follow them (1 m by default, for
    /// the paper car; [`ApaApfConfig::for_vehicle`] scales it to another vehicle).
    pub rrt: RrtConfig,
    pub bank_capacity: usize,
    /// Path-generator iterations run before each generation (Fig. 4 interleaving).
    pub rrt_iterations_per_generation: usize,
    /// Stop generating prior paths after this many iterations (the bank is full of
    /// near-shortest paths by then).
    pub max_rrt_iterations: usize,
    pub evaluator: EvaluatorConfig,
    /// Worker threads for evaluations (1: everything on the calling thread).
    pub threads: usize,
}

impl Default for ApaApfConfig {
    fn default() -> Self {
        ApaApfConfig {
            ga: GaConfig::default(),
            rollout: RolloutConfig::default(),
            rrt: RrtConfig { margin: 1.0, ..RrtConfig::default() },
            bank_capacity: 100,
            rrt_iterations_per_generation: 1,
            max_rrt_iterations: 30,
            evaluator: EvaluatorConfig::default(),
            threads: 1,
        }
    }
}

/// Prior-path margin per metre of the vehicle's half-width: the defaults' 1 m for the
/// paper car's 1.25 m, so a 0.4 m wide robot keeps 0.16 m and still fits corridors
/// a car-sized margin would close.
pub const PRIOR_MARGIN_PER_HALF_WIDTH: f64 = 0.8;

impl ApaApfConfig {
    /// The defaults scaled to `vehicle`: the prior-path margin
    /// ([`PRIOR_MARGIN_PER_HALF_WIDTH`]), the field and roll-out lengths
    /// ([`RolloutConfig::for_vehicle`]) and the RRT's step and goal tolerance;
    /// `default()` is this for the paper car.
    pub fn for_vehicle(vehicle: &crate::vehicle::Vehicle) -> Self {
        let mut c = ApaApfConfig { rollout: RolloutConfig::for_vehicle(vehicle), ..ApaApfConfig::default() };
        c.rrt.margin = PRIOR_MARGIN_PER_HALF_WIDTH * 0.5 * vehicle.width;
        // The prior-path RRT's step and goal tolerance follow the field's length unit.
        let k = c.rollout.field.length_scale;
        c.rrt.step_size *= k;
        c.rrt.goal_tolerance *= k;
        c
    }
}

/// Called with each new progress record (see [`ApaApf::set_on_improvement`]).
pub type ImprovementListener = Box<dyn FnMut(&ProgressRecord) + Send>;

/// One point of the anytime curve (progress.csv, Fig. 11).
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressRecord {
    /// Seconds of solving so far (summed over `solve` calls).
    pub time_s: f64,
    pub generation: u64,
    pub evaluations: u64,
    /// Infinite before the first valid plan.
    pub best_cost: f64,
    /// Length, safety and smoothness terms of the best plan.
    pub objectives: [f64; 3],
    pub bank_size: usize,
}

/// The payload the GA keeps with each evaluation.
#[derive(Clone, Debug)]
pub struct Candidate {
    pub poses: Vec<Pose>,
    pub status: Status,
    pub metrics: Option<Metrics>,
    pub prior: PathId,
    pub checks: u64,
}

/// The best plan so far with what produced it.
#[derive(Clone, Debug)]
pub struct BestPlan {
    pub plan: Plan,
    pub metrics: Metrics,
    /// The force weights, indexed like the world's obstacles when the plan was found.
    pub weights: Weights,
    /// The chromosome (log10 weights, repulsive genes by obstacle id).
    pub genes: Vec<f64>,
    pub prior: Vec<Vec2>,
}

/// Genes are log10 of (gamma, beta_1, ..., beta_m); alpha stays 1.
pub fn weights_from_genes(genes: &[f64], n_obstacles: usize) -> Weights {
    let identity: Vec<Option<usize>> = (0..n_obstacles).map(Some).collect();
    weights_for(genes, &identity)
}

/// Weights for a world whose obstacle `i` has repulsive gene `gene_of_index[i]`
/// (`None`: an obstacle the chromosome does not know, which gets the mean beta).
pub fn weights_for(genes: &[f64], gene_of_index: &[Option<usize>]) -> Weights {
    let gamma = 10f64.powf(genes.first().copied().unwrap_or(2.3));
    let known: Vec<f64> = genes.iter().skip(1).map(|g| 10f64.powf(*g)).collect();
    let default_repulsive = if known.is_empty() { 20.0 } else { known.iter().sum::<f64>() / known.len() as f64 };
    let betas =
        gene_of_index.iter().map(|g| g.and_then(|g| known.get(g).copied()).unwrap_or(default_repulsive)).collect();
    Weights { attractive: 1.0, directive: gamma, repulsive: betas, default_repulsive }
}

/// What happened when the world changed: how long until a valid plan existed again.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplanRecord {
    /// The update (`add 7`, `move 7`, `remove 7`).
    pub cause: String,
    /// Seconds from applying the update to having a valid plan (or giving up).
    pub latency_s: f64,
    /// Whether a valid plan exists after the update.
    pub valid: bool,
    /// How it was found: `still valid`, `best weights` (reactive roll-out on the same
    /// prior path), `repaired path` (the same path bent around the obstacle), `bank`
    /// (another banked path), `rrt` (a new prior path), `none`.
    pub method: &'static str,
    /// Bank paths removed because they now collide.
    pub invalidated: usize,
    /// Set when the update itself was rejected (unknown id, invalid shape); the world
    /// is then unchanged.
    pub error: Option<String>,
}

#[derive(Default)]
struct UpdateInbox {
    queue: Mutex<Vec<WorldUpdate>>,
    pending: AtomicBool,
}

/// Sends world updates to a planner from any thread, also while it solves.
#[derive(Clone, Default)]
pub struct WorldUpdateSender(Arc<UpdateInbox>);

impl WorldUpdateSender {
    /// Queues `update`; the planner applies queued updates in order.
    pub fn send(&self, update: WorldUpdate) {
        let mut q = self.0.queue.lock().unwrap_or_else(|e| e.into_inner());
        q.push(update);
        self.0.pending.store(true, Ordering::SeqCst);
    }

    fn take(&self) -> Vec<WorldUpdate> {
        let mut q = self.0.queue.lock().unwrap_or_else(|e| e.into_inner());
        self.0.pending.store(false, Ordering::SeqCst);
        std::mem::take(&mut *q)
    }

    fn pending(&self) -> bool {
        self.0.pending.load(Ordering::Relaxed)
    }
}

/// How one `evolve` call ended.
enum Evolved {
    Done,
    /// The time budget ran out mid-generation (generation discarded).
    Deadline,
    /// World updates arrived mid-generation (generation discarded, updates first).
    Interrupted,
}

/// Inverse of [`weights_from_genes`] (alpha is divided out).
pub fn genes_from_weights(w: &Weights, n_obstacles: usize) -> Vec<f64> {
    let a = if w.attractive > 0.0 { w.attractive } else { 1.0 };
    let lg = |x: f64| (x / a).max(1e-12).log10();
    let mut g = vec![lg(w.directive)];
    g.extend((0..n_obstacles).map(|i| lg(w.repulsive(i))));
    g
}

/// The APA-APF planner.
pub struct ApaApf {
    scenario: Scenario,
    world: World,
    config: ApaApfConfig,
    seed: u64,
    bank: PriorPathBank,
    source: Box<dyn PriorPathSource>,
    ga: GeneticAlgorithm<Candidate>,
    pool: Option<rayon::ThreadPool>,
    best: Option<BestPlan>,
    history: Vec<ProgressRecord>,
    solve_time: f64,
    checks: u64,
    rrt_iterations: usize,
    first_solution_s: Option<f64>,
    on_improvement: Option<ImprovementListener>,
    plan_listener: Option<super::PlanListener>,
    /// Obstacle id of each repulsive gene (the world's obstacles at construction).
    gene_ids: Vec<ObstacleId>,
    /// Gene of each current world obstacle.
    gene_of_index: Vec<Option<usize>>,
    inbox: WorldUpdateSender,
    replans: Vec<ReplanRecord>,
    /// The population was evaluated in an older world.
    population_stale: bool,
    /// Path-generator iterations allowed so far (raised after each world change).
    rrt_limit: usize,
}

fn shortfall(poses: &[Pose], goal: Vec2) -> f64 {
    poses.last().map(|p| (p.position() - goal).length()).unwrap_or(f64::INFINITY)
}

/// An individual that was not rolled out (budget over, or no prior path): invalid.
fn unevaluated(status: Status) -> Evaluation<Candidate> {
    Evaluation {
        valid: false,
        objectives: [f64::INFINITY; 3],
        shortfall: f64::INFINITY,
        payload: Candidate { poses: vec![], status, metrics: None, prior: PathId(0), checks: 0 },
    }
}

/// Rolls out `weights` on `prior` and scores the plan.
fn evaluate_weights(
    world: &World,
    scenario: &Scenario,
    config: &ApaApfConfig,
    weights: &Weights,
    prior: &[Vec2],
    prior_id: PathId,
) -> Evaluation<Candidate> {
    evaluate_weights_after(world, scenario, config, weights, prior, prior_id, &[scenario.task.start], 0.0)
}

/// The longest prefix of `poses` whose footprints all stay farther than `margin`
/// metres from `shape`'s bounding box, and the steering angle at its last pose
/// (recovered from the arc into it). At least the first pose.
fn unchanged_prefix(
    poses: &[Pose],
    shape: &crate::geometry::Shape,
    scenario: &Scenario,
    margin: f64,
) -> (Vec<Pose>, f64) {
    let Ok((pose, parry)) = shape.to_parry() else { return (poses[..1.min(poses.len())].to_vec(), 0.0) };
    let aabb = parry.compute_aabb(&pose);
    let fp = scenario.vehicle.footprint();
    let reach = fp.bounding_radius() + margin;
    let far = |p: &Pose| {
        let c = fp.center(p);
        let dx = (aabb.mins.x - c.x).max(c.x - aabb.maxs.x).max(0.0);
        let dy = (aabb.mins.y - c.y).max(c.y - aabb.maxs.y).max(0.0);
        dx.hypot(dy) > reach
    };
    let n = poses.iter().take_while(|p| far(p)).count().max(1).min(poses.len());
    let steer = if n >= 2 {
        let (a, b) = (poses[n - 2], poses[n - 1]);
        let chord = b.position() - a.position();
        let alpha = crate::geometry::angle_diff(chord.y.atan2(chord.x), a.theta);
        let c = chord.length();
        if c > 0.0 {
            (scenario.vehicle.wheelbase * 2.0 * alpha.sin() / c).atan()
        } else {
            0.0
        }
    } else {
        0.0
    };
    (poses[..n].to_vec(), steer)
}

/// As [`evaluate_weights`], continuing after the driven `prefix` (see
/// [`super::rollout::rollout_after`]).
#[allow(clippy::too_many_arguments)]
fn evaluate_weights_after(
    world: &World,
    scenario: &Scenario,
    config: &ApaApfConfig,
    weights: &Weights,
    prior: &[Vec2],
    prior_id: PathId,
    prefix: &[Pose],
    steer: f64,
) -> Evaluation<Candidate> {
    let r = rollout_after(world, scenario, prefix, steer, weights, Some(prior), &config.rollout);
    let goal = scenario.task.goal.position();
    let metrics =
        if r.status.is_success() { Some(evaluate_in(world, scenario, &r.poses, &config.evaluator)) } else { None };
    let valid = metrics.as_ref().is_some_and(|m| m.is_valid() && m.drivable);
    let objectives = metrics.as_ref().map(|m| m.objectives).unwrap_or([f64::INFINITY; 3]);
    Evaluation {
        valid,
        objectives,
        shortfall: shortfall(&r.poses, goal),
        payload: Candidate { poses: r.poses, status: r.status, metrics, prior: prior_id, checks: r.checks },
    }
}

impl ApaApf {
    pub fn new(scenario: &Scenario, seed: u64, config: ApaApfConfig) -> Result<Self> {
        config.ga.validate()?;
        let start = scenario.task.start.position();
        let goal = scenario.task.goal.position();
        let bank = PriorPathBank::with_capacity(start, goal, config.bank_capacity)?;
        let source = EllipticRrtSource::for_scenario(scenario, config.rrt.clone(), seed ^ 0x5E_ED0F_7EE5)?;
        let pool = if config.threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(config.threads)
                    .build()
                    .map_err(|e| crate::Error::Internal(format!("thread pool: {e}")))?,
            )
        } else {
            None
        };
        let rrt_limit = config.max_rrt_iterations;
        Ok(ApaApf {
            scenario: scenario.clone(),
            world: scenario.world.clone(),
            ga: GeneticAlgorithm::new(config.ga.clone(), seed)?,
            config,
            seed,
            bank,
            source: Box::new(source),
            pool,
            best: None,
            history: Vec::new(),
            solve_time: 0.0,
            checks: 0,
            rrt_iterations: 0,
            first_solution_s: None,
            on_improvement: None,
            plan_listener: None,
            gene_ids: scenario.world.obstacles().iter().map(|o| o.id).collect(),
            gene_of_index: (0..scenario.world.obstacles().len()).map(Some).collect(),
            inbox: WorldUpdateSender::default(),
            replans: Vec::new(),
            population_stale: false,
            rrt_limit,
        })
    }

    /// A handle to send world updates from other threads (also during `solve`).
    pub fn update_sender(&self) -> WorldUpdateSender {
        self.inbox.clone()
    }

    /// The world the planner currently plans in.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Every world change so far and how the planner answered it.
    pub fn replans(&self) -> &[ReplanRecord] {
        &self.replans
    }

    fn weights(&self, genes: &[f64]) -> Weights {
        weights_for(genes, &self.gene_of_index)
    }

    fn default_genes(&self) -> Vec<f64> {
        let k = self.gene_ids.len();
        genes_from_weights(&Weights::apa_default(k), k)
    }

    /// Applies a world change now and replans reactively (paper section V): keep the
    /// best plan if it is still valid; else roll the best weights out at once in the
    /// new field on the same prior path; else on the banked paths that stay free;
    /// else on new prior paths. Bank paths that now collide are removed either way.
    ///
    /// # Errors
    /// When the update is invalid (unknown id, bad shape); nothing changes then.
    pub fn apply_update(&mut self, update: &WorldUpdate) -> Result<ReplanRecord> {
        let t0 = Instant::now();
        update.apply(&mut self.world)?;
        if let WorldUpdate::Add(o) = update {
            // The new obstacle gets its own repulsive gene, starting at the mean.
            let mean = {
                let g: Vec<f64> = self.best.as_ref().map(|b| b.genes.clone()).unwrap_or_else(|| self.default_genes());
                let known = &g[1.min(g.len())..];
                if known.is_empty() {
                    1.3
                } else {
                    known.iter().sum::<f64>() / known.len() as f64
                }
            };
            self.gene_ids.push(o.id);
            self.ga.append_gene(mean);
            if let Some(b) = self.best.as_mut() {
                b.genes.push(mean);
            }
        }
        self.gene_of_index =
            self.world.obstacles().iter().map(|o| self.gene_ids.iter().position(|g| *g == o.id)).collect();
        self.population_stale = true;
        self.rrt_limit = self.rrt_iterations + self.config.max_rrt_iterations;
        let old = self.best.take();
        let mut method = "none";
        let mut latency = None;
        // The changed obstacle alone, to test the old plan against it cheaply: a plan
        // valid before an Add/Move is invalid now exactly when it hits that obstacle.
        let changed_shape = self.world.index_of(update.obstacle_id()).map(|i| self.world.obstacles()[i].shape.clone());
        let alone = changed_shape.as_ref().and_then(|shape| {
            World::new(
                *self.world.bounds(),
                vec![crate::world::Obstacle { id: update.obstacle_id(), shape: shape.clone() }],
            )
            .ok()
        });
        let fp = self.scenario.vehicle.footprint();
        if let Some(b) = &old {
            let hit = alone.as_ref().is_some_and(|w| b.plan.poses.iter().any(|p| w.collides(&fp, p)));
            let m = if hit {
                None
            } else {
                Some(evaluate_in(&self.world, &self.scenario, &b.plan.poses, &self.config.evaluator))
            };
            if let Some(m) = m.filter(|m| m.is_valid() && m.drivable) {
                let mut kept = b.clone();
                kept.metrics = m;
                self.best = Some(kept);
                method = "still valid";
                latency = Some(t0.elapsed());
            }
        }
        let mut genes = old.as_ref().map(|b| b.genes.clone()).unwrap_or_else(|| self.default_genes());
        genes.resize(self.gene_ids.len() + 1, genes.last().copied().unwrap_or(1.3));
        // The changed obstacle's gene: its repulsion is what has to bend the plan, so
        // the reactive roll-out tries it at its value and then stronger (log10 steps).
        let changed_gene = self.gene_ids.iter().position(|g| *g == update.obstacle_id()).map(|g| g + 1);
        let radius = prior_path_radius(&self.scenario, self.config.rrt.margin);
        if self.best.is_none() {
            if let Some(b) = old.as_ref().filter(|b| b.prior.len() >= 2) {
                // The same prior path, then the same path bent around the changed
                // obstacle (see `planner::repair`), each with the obstacle's gene at its
                // value and one decade stronger.
                let mut priors = vec![b.prior.clone()];
                if let Some(i) = self.world.index_of(update.obstacle_id()) {
                    let shape = self.world.obstacles()[i].shape.clone();
                    let detours = detours_around(&self.world, &b.prior, &shape, radius, 0.5, 6.0);
                    let blocked = b.prior.windows(2).any(|w| self.world.segment_collides(w[0], w[1], radius));
                    // A path through the obstacle is worth bending before it is retried.
                    if blocked {
                        priors = detours.into_iter().chain(priors).collect();
                    } else {
                        priors.extend(detours);
                    }
                }
                let base = changed_gene.map(|g| genes[g]).unwrap_or(0.0);
                let steps: &[f64] = if changed_gene.is_some() { &[0.0, 1.0] } else { &[0.0] };
                // The old plan up to well before the obstacle is what the new field
                // would drive again (forces there are unchanged: the obstacle is beyond
                // the repulsion cut-off and the path repair starts later), so the
                // roll-out continues from there instead of from the start.
                let (prefix, steer) = match &changed_shape {
                    Some(shape) => {
                        unchanged_prefix(&b.plan.poses, shape, &self.scenario, self.config.rollout.field.cutoff + 15.0)
                    }
                    None => (vec![self.scenario.task.start], 0.0),
                };
                'attempts: for prior in &priors {
                    for step in steps {
                        let mut g = genes.clone();
                        if let Some(k) = changed_gene {
                            g[k] = base + step;
                        }
                        let w = self.weights(&g);
                        let e = evaluate_weights_after(
                            &self.world,
                            &self.scenario,
                            &self.config,
                            &w,
                            prior,
                            PathId(u64::MAX),
                            &prefix,
                            steer,
                        );
                        self.checks += e.payload.checks;
                        if self.offer(&e, &g, prior.clone(), t0) {
                            latency = Some(t0.elapsed());
                            genes = g;
                            method = if *prior == b.prior {
                                "best weights"
                            } else {
                                // Keep the repaired path for the GA too.
                                let _ = self.bank.insert(prior.clone());
                                "repaired path"
                            };
                            break 'attempts;
                        }
                    }
                }
            }
        }
        let invalidated = self.bank.invalidate_in(&self.world, radius).len();
        if self.best.is_none() {
            let w = self.weights(&genes);
            let candidates: Vec<(PathId, Vec<Vec2>)> =
                self.bank.paths().iter().take(8).map(|p| (p.id, p.points.clone())).collect();
            for (id, points) in candidates {
                let e = evaluate_weights(&self.world, &self.scenario, &self.config, &w, &points, id);
                self.checks += e.payload.checks;
                if self.offer(&e, &genes, points, t0) {
                    method = "bank";
                    latency = Some(t0.elapsed());
                    break;
                }
            }
        }
        let mut tries = 0;
        while self.best.is_none() && tries < 5 {
            tries += 1;
            self.generate_prior_path(t0);
            if self.best.is_some() {
                method = "rrt";
                latency = Some(t0.elapsed());
            }
        }
        let record = ReplanRecord {
            cause: update.describe(),
            latency_s: latency.unwrap_or_else(|| t0.elapsed()).as_secs_f64(),
            valid: self.best.is_some(),
            method,
            invalidated,
            error: None,
        };
        self.replans.push(record.clone());
        Ok(record)
    }

    /// Applies every queued update (see [`ApaApf::update_sender`]).
    fn drain_updates(&mut self) {
        for u in self.inbox.take() {
            if let Err(e) = self.apply_update(&u) {
                self.replans.push(ReplanRecord {
                    cause: u.describe(),
                    latency_s: 0.0,
                    valid: self.best.is_some(),
                    method: "none",
                    invalidated: 0,
                    error: Some(e.to_string()),
                });
            }
        }
    }

    /// Uses another prior-path source (any planner that yields polylines).
    pub fn with_source(mut self, source: Box<dyn PriorPathSource>) -> Self {
        self.source = source;
        self
    }

    /// Called with the new progress record each time the best plan improves.
    pub fn set_on_improvement(&mut self, f: ImprovementListener) {
        self.on_improvement = Some(f);
    }

    pub fn bank(&self) -> &PriorPathBank {
        &self.bank
    }

    /// Adds a prior path of the user's (e.g. from another planner) to the bank.
    pub fn add_prior_path(&mut self, points: Vec<Vec2>) -> Result<()> {
        self.bank.insert(points).map(|_| ())
    }

    pub fn best_plan(&self) -> Option<&BestPlan> {
        self.best.as_ref()
    }

    pub fn history(&self) -> &[ProgressRecord] {
        &self.history
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    fn record(&mut self, started: Instant) -> ProgressRecord {
        let (best_cost, objectives) = match &self.best {
            Some(b) => (b.metrics.cost, b.metrics.objectives),
            None => (f64::INFINITY, [f64::INFINITY; 3]),
        };
        ProgressRecord {
            time_s: self.solve_time + started.elapsed().as_secs_f64(),
            generation: self.ga.generation(),
            evaluations: self.ga.evaluations(),
            best_cost,
            objectives,
            bank_size: self.bank.len(),
        }
    }

    /// Takes `e` (made with `genes` on `prior`) as the best plan if it is valid and
    /// cheaper than the current one.
    fn offer(&mut self, e: &Evaluation<Candidate>, genes: &[f64], prior: Vec<Vec2>, started: Instant) -> bool {
        let Some(m) = e.payload.metrics.as_ref() else { return false };
        if !e.valid || self.best.as_ref().is_some_and(|b| b.metrics.cost <= m.cost) {
            return false;
        }
        let plan = Plan::from_poses("apa-apf", Status::Reached, e.payload.poses.clone(), self.scenario.vehicle.dt);
        let weights = self.weights(genes);
        self.best = Some(BestPlan { plan, metrics: m.clone(), weights, genes: genes.to_vec(), prior });
        let rec = self.record(started);
        if self.first_solution_s.is_none() {
            self.first_solution_s = Some(rec.time_s);
        }
        self.history.push(rec.clone());
        if let Some(cb) = self.on_improvement.as_mut() {
            cb(&rec);
        }
        if let (Some(listener), Some(best)) = (self.plan_listener.as_mut(), self.best.as_ref()) {
            listener(&best.plan);
        }
        true
    }

    /// Runs the path generator once; rolls the best-known weights out on a new path.
    fn generate_prior_path(&mut self, started: Instant) {
        if self.rrt_iterations >= self.rrt_limit {
            return;
        }
        self.rrt_iterations += 1;
        let start = self.scenario.task.start.position();
        let goal = self.scenario.task.goal.position();
        let Some(path) = self.source.next_path(&self.world, start, goal) else { return };
        let Ok(ins) = self.bank.insert(path) else { return };
        let Some(id) = ins.id() else { return };
        // The start -> goal seed only stands in until a real prior path exists
        // (paper section IV: "like naive APF until ... a prior path is found"). If it
        // stayed, as the shortest path it would take the largest roulette share. The
        // bank re-seeds it when invalidation empties the bank.
        let seeds: Vec<PathId> = self.bank.paths().iter().filter(|p| p.is_seed && p.id != id).map(|p| p.id).collect();
        for s in seeds {
            self.bank.remove(s);
        }
        let genes = match &self.best {
            Some(b) => b.genes.clone(),
            None => self.default_genes(),
        };
        let points = match self.bank.get(id) {
            Some(p) => p.points.clone(),
            None => return,
        };
        let e = evaluate_weights(&self.world, &self.scenario, &self.config, &self.weights(&genes), &points, id);
        self.checks += e.payload.checks;
        self.offer(&e, &genes, points, started);
    }

    fn absorb_population(&mut self, started: Instant) {
        let best = self.ga.best().filter(|b| b.eval.valid).map(|b| (b.eval.clone(), b.genes.clone()));
        self.checks += self.population_checks();
        self.offer_with_prior(best, started);
    }

    /// Collision checks spent on the current population's evaluations.
    fn population_checks(&self) -> u64 {
        self.ga.population().iter().map(|i| i.eval.payload.checks).sum()
    }

    /// Offers an evaluated individual, with the bank path it was rolled out on.
    fn offer_with_prior(&mut self, chosen: Option<(Evaluation<Candidate>, Vec<f64>)>, started: Instant) {
        if let Some((e, genes)) = chosen {
            let prior = self.bank.get(e.payload.prior).map(|p| p.points.clone()).unwrap_or_default();
            self.offer(&e, &genes, prior, started);
        }
    }

    /// One GA step (or the initial population), abandoned when the deadline passes, a
    /// stop flag is set or world updates arrive while it runs, so a budget is kept
    /// without a partial generation.
    fn evolve(&mut self, started: Instant, deadline: Option<Instant>, flags: &[super::StopFlag]) -> Evolved {
        let abort = AtomicBool::new(false);
        let backup = self.ga.clone();
        let (world, scenario, config, bank, inbox) =
            (&self.world, &self.scenario, &self.config, &self.bank, &self.inbox);
        let gene_of_index = &self.gene_of_index;
        let k = self.gene_ids.len();
        let eval = |genes: &[f64], rng: &mut ChaCha8Rng| -> Evaluation<Candidate> {
            if abort.load(Ordering::Relaxed)
                || inbox.pending()
                || deadline.is_some_and(|d| Instant::now() >= d)
                || flags.iter().any(|f| f.is_set())
            {
                abort.store(true, Ordering::Relaxed);
                return unevaluated(Status::Timeout);
            }
            let w = weights_for(genes, gene_of_index);
            let chosen = bank.select(rng);
            match chosen {
                Some(p) => evaluate_weights(world, scenario, config, &w, &p.points, p.id),
                None => unevaluated(Status::NoPriorPath),
            }
        };
        let stale = self.population_stale;
        if self.ga.generation() == 0 {
            let default = genes_from_weights(&Weights::apa_default(k), k);
            let seeds = match &self.best {
                Some(b) => vec![b.genes.clone(), default],
                None => vec![default],
            };
            self.ga.initialize(k + 1, &seeds, self.pool.as_ref(), &eval);
        } else if stale {
            // The population was scored in an older world: score it again first.
            self.ga.reevaluate(self.pool.as_ref(), &eval);
        } else {
            self.ga.step(self.pool.as_ref(), &eval);
        }
        if abort.load(Ordering::Relaxed) {
            let interrupted = self.inbox.pending();
            // The individuals the abandoned generation did evaluate are real, fully
            // scored plans: keep the cheapest valid one (anytime within a generation,
            // which matters when one generation takes longer than the budget, e.g. a
            // small robot's long rollouts). Not after world updates: they were scored
            // in the world before them, and the GA state goes back either way.
            let cost = |i: &crate::optimize::ga::Individual<Candidate>| {
                i.eval.payload.metrics.as_ref().map_or(f64::INFINITY, |m| m.cost)
            };
            let partial = if interrupted {
                None
            } else {
                self.ga
                    .population()
                    .iter()
                    .filter(|i| i.eval.valid)
                    .min_by(|a, b| cost(a).total_cmp(&cost(b)))
                    .map(|i| (i.eval.clone(), i.genes.clone()))
            };
            self.checks += self.population_checks();
            self.ga = backup;
            self.offer_with_prior(partial, started);
            return if interrupted { Evolved::Interrupted } else { Evolved::Deadline };
        }
        self.population_stale = false;
        self.absorb_population(started);
        Evolved::Done
    }
}

impl Planner for ApaApf {
    fn name(&self) -> &str {
        "apa-apf"
    }

    fn solve(&mut self, termination: &Termination) -> Status {
        let started = Instant::now();
        let mut ts = termination.start();
        let fp = self.scenario.vehicle.footprint();
        if self.world.collides(&fp, &self.scenario.task.start) {
            return Status::InvalidStart;
        }
        if self.world.point_clearance(self.scenario.task.goal.position(), 1.0) <= 0.0 {
            return Status::InvalidGoal;
        }
        self.drain_updates();
        // A stop request ends even a generation in progress (it is then discarded).
        let flags = ts.flags();
        if self.best.is_some() {
            ts.solved();
        }
        // Fig. 4: the path generator feeds the bank before the first generation.
        if self.ga.generation() == 0 && self.rrt_iterations == 0 {
            self.generate_prior_path(started);
            if self.best.is_some() {
                ts.solved();
            }
        }
        while !ts.done() {
            self.drain_updates();
            for _ in 0..self.config.rrt_iterations_per_generation {
                self.generate_prior_path(started);
            }
            if self.best.is_some() {
                ts.solved();
                if ts.done() {
                    break;
                }
            }
            let deadline = ts.time_left().and_then(|left| Instant::now().checked_add(left));
            match self.evolve(started, deadline, &flags) {
                Evolved::Done => {}
                Evolved::Interrupted => continue,
                Evolved::Deadline => break,
            }
            let cost = self.best.as_ref().map(|b| b.metrics.cost).unwrap_or(f64::INFINITY);
            ts.iteration(cost);
            if self.history.last().is_none_or(|r| r.generation != self.ga.generation()) {
                let rec = self.record(started);
                self.history.push(rec);
            }
        }
        self.drain_updates();
        self.solve_time += started.elapsed().as_secs_f64();
        match &self.best {
            Some(_) => Status::Reached,
            None if self.bank.paths().iter().all(|p| p.is_seed) && self.rrt_iterations > 0 => Status::NoPriorPath,
            None => Status::Timeout,
        }
    }

    fn best(&self) -> Option<Plan> {
        self.best.as_ref().map(|b| b.plan.clone())
    }

    fn clear(&mut self) {
        let fresh = ApaApf::new(&self.scenario, self.seed, self.config.clone());
        if let Ok(mut f) = fresh {
            f.on_improvement = self.on_improvement.take();
            f.plan_listener = self.plan_listener.take();
            // Senders handed out before keep reaching this planner.
            f.inbox = self.inbox.clone();
            *self = f;
        }
    }

    fn progress(&self) -> Progress {
        let mut p = Progress::new();
        let (cost, obj) = match &self.best {
            Some(b) => (b.metrics.cost, b.metrics.objectives),
            None => (f64::INFINITY, [f64::INFINITY; 3]),
        };
        p.insert("best cost".into(), cost);
        p.insert("best length".into(), obj[0]);
        p.insert("best safety".into(), obj[1]);
        p.insert("best smoothness".into(), obj[2]);
        p.insert("generations".into(), self.ga.generation() as f64);
        p.insert("evaluations".into(), self.ga.evaluations() as f64);
        p.insert("bank size".into(), self.bank.len() as f64);
        p.insert("collision checks".into(), self.checks as f64);
        p.insert("rrt iterations".into(), self.rrt_iterations as f64);
        p.insert("time to first solution".into(), self.first_solution_s.unwrap_or(f64::INFINITY));
        p.insert("world updates".into(), self.replans.len() as f64);
        p
    }

    fn update_sender(&self) -> Option<WorldUpdateSender> {
        Some(self.inbox.clone())
    }

    fn set_plan_listener(&mut self, listener: Option<super::PlanListener>) {
        self.plan_listener = listener;
    }
}

/// Re-rooting for closed-loop driving (`crate::sim`): the vehicle moves along the
/// plan while the optimiser runs, so the planner's start must follow it.
impl ApaApf {
    /// Moves the start of the task to `pose` (the vehicle's current pose) without
    /// rebuilding the planner, so the GA population, the genes and the bank survive.
    ///
    /// - The best plan keeps its suffix from the plan pose nearest `pose` (the
    ///   driven prefix is dropped; that pose is replaced by `pose`) if the suffix is
    ///   still valid and drivable in the current world; else the best weights are
    ///   rolled out at once from `pose` on the re-anchored prior path, then on the
    ///   bank's shortest paths (as in [`ApaApf::apply_update`]).
    /// - Every bank path is re-anchored: its vertices up to the point nearest the
    ///   vehicle are replaced by `pose` and a point `lookahead` metres further along
    ///   the path (2 vehicle lengths), so the directive force (eq. 3-5) pulls ahead,
    ///   never back to where the vehicle was. Re-anchored paths that now collide are
    ///   dropped; the bank's start -> goal seed moves to the new start.
    /// - The prior-path generator starts over from the new start (its elliptic limit
    ///   is only justified by a path from the old one), and the population is marked
    ///   stale, so the next generation re-scores it from `pose`.
    ///
    /// Returns what happened, as a [`ReplanRecord`] with cause `re-root` (not added
    /// to [`ApaApf::replans`], which lists world changes).
    ///
    /// # Errors
    /// When `pose` is not finite; nothing changes then.
    pub fn set_start(&mut self, pose: Pose) -> Result<ReplanRecord> {
        if !pose.is_finite() {
            return Err(crate::Error::argument(
                "start",
                format!(
                    "must be finite, got ({}, {}, {})",
                    crate::error::Num(pose.x),
                    crate::error::Num(pose.y),
                    crate::error::Num(pose.theta)
                ),
            ));
        }
        let t0 = Instant::now();
        self.scenario.task.start = pose;
        let here = pose.position();
        let goal = self.scenario.task.goal.position();
        let lookahead = 2.0 * self.scenario.vehicle.length;
        let radius = prior_path_radius(&self.scenario, self.config.rrt.margin);

        let mut bank = PriorPathBank::with_capacity(here, goal, self.config.bank_capacity)?;
        let mut any = false;
        for p in self.bank.paths().iter().filter(|p| !p.is_seed) {
            if let Some(points) = reanchored(&p.points, here, lookahead) {
                any |= matches!(bank.insert(points), Ok(crate::optimize::bank::Insertion::Added { .. }));
            }
        }
        if any {
            let seeds: Vec<PathId> = bank.paths().iter().filter(|p| p.is_seed).map(|p| p.id).collect();
            for s in seeds {
                bank.remove(s);
            }
        }
        let invalidated = bank.invalidate_in(&self.world, radius).len();
        self.bank = bank;
        self.population_stale = true;

        let old = self.best.take();
        let mut method = "none";
        if let Some(b) = &old {
            let nearest = b
                .plan
                .poses
                .iter()
                .enumerate()
                .map(|(i, p)| (i, (p.position() - here).length()))
                .min_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
                .map(|(i, _)| i);
            if let Some(k) = nearest.filter(|&k| k + 1 < b.plan.poses.len()) {
                let mut poses = b.plan.poses[k..].to_vec();
                poses[0] = pose;
                let m = evaluate_in(&self.world, &self.scenario, &poses, &self.config.evaluator);
                if m.is_valid() && m.drivable {
                    let prior = reanchored(&b.prior, here, lookahead).unwrap_or_else(|| vec![here, goal]);
                    let plan = Plan::from_poses("apa-apf", Status::Reached, poses, self.scenario.vehicle.dt);
                    self.best =
                        Some(BestPlan { plan, metrics: m, weights: b.weights.clone(), genes: b.genes.clone(), prior });
                    method = "still valid";
                }
            }
        }
        if self.best.is_none() {
            let mut genes = old.as_ref().map(|b| b.genes.clone()).unwrap_or_else(|| self.default_genes());
            genes.resize(self.gene_ids.len() + 1, genes.last().copied().unwrap_or(1.3));
            let w = self.weights(&genes);
            let mut priors: Vec<(PathId, Vec<Vec2>, &'static str)> = Vec::new();
            if let Some(p) = old.as_ref().and_then(|b| reanchored(&b.prior, here, lookahead)) {
                priors.push((PathId(u64::MAX), p, "best weights"));
            }
            priors.extend(self.bank.paths().iter().take(8).map(|p| (p.id, p.points.clone(), "bank")));
            for (id, points, how) in priors {
                let e = evaluate_weights(&self.world, &self.scenario, &self.config, &w, &points, id);
                self.checks += e.payload.checks;
                if self.offer(&e, &genes, points, t0) {
                    method = how;
                    break;
                }
            }
        }
        if self.best.is_none() {
            // No plan from here yet: let the path generator search from the new start.
            self.rrt_limit = self.rrt_limit.max(self.rrt_iterations + self.config.max_rrt_iterations);
        }
        Ok(ReplanRecord {
            cause: "re-root".into(),
            latency_s: t0.elapsed().as_secs_f64(),
            valid: self.best.is_some(),
            method,
            invalidated,
            error: None,
        })
    }

    /// The scenario the planner works on (its start follows [`ApaApf::set_start`]).
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }
}

/// `points` re-anchored at `here` (see [`ApaApf::set_start`]): `here`, the point
/// `lookahead` metres past the projection of `here` on the polyline, then the
/// remaining vertices. `None` for fewer than two points.
fn reanchored(points: &[Vec2], here: Vec2, lookahead: f64) -> Option<Vec<Vec2>> {
    if points.len() < 2 {
        return None;
    }
    let mut best = (f64::INFINITY, 0usize, points[0]);
    for (i, w) in points.windows(2).enumerate() {
        let (d, q) = crate::geometry::point_segment_distance(here, w[0], w[1]);
        if d < best.0 {
            best = (d, i, q);
        }
    }
    let (_, mut i, mut q) = best;
    let mut left = lookahead;
    // Walk `lookahead` metres along the path from the projection.
    loop {
        let next = points[i + 1];
        let seg = (next - q).length();
        if seg >= left {
            q += (next - q) * (left / seg.max(1e-12));
            break;
        }
        left -= seg;
        q = next;
        i += 1;
        if i + 1 >= points.len() {
            break;
        }
    }
    let mut out = vec![here];
    if (q - here).length() > 1e-9 {
        out.push(q);
    }
    out.extend(points[(i + 1).min(points.len())..].iter().copied().filter(|p| (*p - q).length() > 1e-9));
    if out.len() < 2 {
        out.push(*points.last()?);
    }
    Some(out)
}
