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

mod candidate;
mod chromosome;
mod config;
mod replanning;
mod reroot;
mod traffic;

/// Default beta of a moving obstacle: 0.5 % of the directive weight, so a car ahead
/// that the speed profile can simply follow does not push the path into the walls of a
/// narrow street; in the open the GA raises it where moving aside pays.
const DEFAULT_MOVING_REPULSIVE: f64 = 1.0;

/// Most detours around traffic ([`traffic`]) banked per task and world: each answers
/// one meeting, and a road with no room beside the traffic gives none anyway.
const MAX_TRAFFIC_DETOURS: usize = 16;

pub use candidate::{BestPlan, Candidate};
use chromosome::{gene_of_index, gene_owners};
pub use chromosome::{genes_from_weights, weights_for, weights_from_genes};
pub use config::{default_threads, ApaApfConfig, PRIOR_MARGIN_PER_HALF_WIDTH};
pub use replanning::{ReplanMethod, ReplanRecord};

use super::{ImprovementListener, Plan, Planner, Progress, ProgressRecord, Status, Termination};
use crate::error::Result;
use crate::field::{PlanField, Weights};
use crate::geometry::Vec2;
use crate::optimize::bank::{PathId, PriorPathBank, PriorPathSource};
use crate::optimize::evaluate_in;
use crate::optimize::ga::{Evaluation, GeneticAlgorithm};
use crate::planner::diagnosis::{blocked_start, diagnose, estimated_proof_s, Diagnosis};
use crate::planner::prior::{prior_source, PriorKind};
use crate::planner::rrt::prior_path_radius;
use crate::problem::validity::needs_timing;
use crate::problem::{precheck, Precheck, Problem};
use crate::scenario::Scenario;
use crate::world::{ObstacleId, World, WorldUpdateSender};
use candidate::{evaluate_weights, unevaluated};
use rand_chacha::ChaCha8Rng;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use traffic::detours_for_traffic;

/// How one `evolve` call ended.
enum Evolved {
    Done,
    /// The time budget ran out mid-generation (generation discarded).
    Deadline,
    /// World updates arrived mid-generation (generation discarded, updates first).
    Interrupted,
}

/// The APA-APF planner.
pub struct ApaApf {
    /// The scenario's name: a fresh planner after `clear` gets it again.
    name: String,
    problem: Problem,
    world: World,
    config: ApaApfConfig,
    seed: u64,
    bank: PriorPathBank,
    source: Box<dyn PriorPathSource>,
    /// The generator behind `source` (`auto` resolved), named when it finds nothing.
    prior_kind: PriorKind,
    ga: GeneticAlgorithm<Candidate>,
    pool: Option<rayon::ThreadPool>,
    best: Option<BestPlan>,
    history: Vec<ProgressRecord>,
    solve_time: f64,
    checks: u64,
    rrt_iterations: usize,
    /// Where the latest rollout that reached the goal but found no speed profile among
    /// the moving obstacles got stuck (before any valid plan).
    blocked_in_time: Option<[f64; 2]>,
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
    /// Genes of obstacles added since the last generation, not yet in the GA's
    /// population: appended (which copies a shared population) at the start of the
    /// next generation, which scores the population again anyway, rather than while a
    /// reactive replan is timed.
    pending_genes: Vec<f64>,
    /// Path-generator iterations allowed so far (raised after each world change).
    rrt_limit: usize,
    /// What diagnosis said about the current world and start (`None`: not run yet).
    diagnosis: Option<Option<Diagnosis>>,
    /// The blocked-start check ran for the current world and start.
    start_checked: bool,
    /// Detours around traffic banked for the current task and world.
    traffic_detours: usize,
}

impl ApaApf {
    pub fn new(scenario: &Scenario, seed: u64, config: ApaApfConfig) -> Result<Self> {
        config.ga.validate()?;
        let start = scenario.problem.task.start.position();
        let goal = scenario.problem.task.goal.position();
        let bank = PriorPathBank::with_capacity(start, goal, config.bank_capacity)?;
        let source = prior_source(config.prior, scenario, seed ^ 0x5E_ED0F_7EE5, &config.rrt)?;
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
        let prior_kind = config.prior.resolve(scenario);
        Ok(ApaApf {
            name: scenario.name.clone(),
            problem: scenario.problem.clone(),
            world: scenario.world.clone(),
            ga: GeneticAlgorithm::new(config.ga.clone(), seed)?,
            config,
            seed,
            bank,
            source,
            prior_kind,
            pool,
            best: None,
            history: Vec::new(),
            solve_time: 0.0,
            checks: 0,
            rrt_iterations: 0,
            blocked_in_time: None,
            first_solution_s: None,
            on_improvement: None,
            plan_listener: None,
            gene_ids: gene_owners(&scenario.world),
            gene_of_index: gene_of_index(&scenario.world, &gene_owners(&scenario.world)),
            inbox: WorldUpdateSender::default(),
            replans: Vec::new(),
            population_stale: false,
            pending_genes: Vec::new(),
            rrt_limit,
            diagnosis: None,
            start_checked: false,
            traffic_detours: 0,
        })
    }

    /// The generator was asked and the bank holds only the straight seeds.
    fn found_no_prior_path(&self) -> bool {
        self.bank.paths().iter().all(|p| p.is_seed) && self.rrt_iterations > 0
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

    /// The defaults: eq. 2's beta for the static obstacles, a weak one for the moving
    /// ones ([`DEFAULT_MOVING_REPULSIVE`]), which the GA strengthens where it pays.
    fn default_genes(&self) -> Vec<f64> {
        let k = self.gene_ids.len();
        let mut genes = genes_from_weights(&Weights::apa_default(k), k);
        let moving = self.world.moving().len().min(k);
        let n = genes.len();
        genes[n - moving..].fill(DEFAULT_MOVING_REPULSIVE.log10());
        genes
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

    /// The genetic algorithm: its population of chromosomes (weights) and counters.
    pub fn ga(&self) -> &GeneticAlgorithm<Candidate> {
        &self.ga
    }

    pub fn best_plan(&self) -> Option<&BestPlan> {
        self.best.as_ref()
    }

    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// `BlockedStart` / `Unreachable` when diagnosis proves the problem unsolvable: the
    /// cheap blocked-start check once, the clearance-map proof only `with_map` (once).
    /// Both are forgotten when the world or the start changes.
    fn diagnosed_status(&mut self, with_map: bool) -> Option<Status> {
        let needed = if with_map { self.diagnosis.is_none() } else { !self.start_checked };
        if needed && !matches!(self.diagnosis, Some(Some(_))) {
            let now = Scenario { name: self.name.clone(), world: self.world.clone(), problem: self.problem.clone() };
            self.start_checked = true;
            let found = if with_map { diagnose(&now).ok().flatten() } else { blocked_start(&now) };
            if with_map || found.is_some() {
                self.diagnosis = Some(found);
            }
        }
        self.diagnosis.clone().flatten().map(|d| d.status())
    }

    /// Forgets the diagnosis (the world or the start changed).
    pub(super) fn forget_diagnosis(&mut self) {
        self.diagnosis = None;
        self.start_checked = false;
        self.traffic_detours = 0;
    }

    /// When `e` reached the goal in space but no speed profile clears the moving
    /// obstacles, and there is no valid plan yet: its prior path is replaced in the bank
    /// by the detours around where the vehicle first meets one ([`traffic`]), at most
    /// [`MAX_TRAFFIC_DETOURS`] times per task and world.
    fn detour_traffic(&mut self, e: &Evaluation<Candidate>) {
        if self.best.is_some() || self.traffic_detours >= MAX_TRAFFIC_DETOURS || blocked_in_time_at(e).is_none() {
            return;
        }
        let Some(id) = e.payload.prior else { return };
        let Some(prior) = self.bank.get(id).map(|p| p.points.clone()) else { return };
        let radius = prior_path_radius(&self.world, &self.problem, self.config.rrt.margin);
        let detours = detours_for_traffic(&self.world, &self.problem, &e.payload.poses, &prior, radius);
        if detours.is_empty() {
            return;
        }
        self.traffic_detours += 1;
        self.bank.remove(id);
        for d in detours {
            // A detour the bank refuses (full of shorter paths) is simply not banked.
            let _ = self.bank.insert(d);
        }
    }

    /// Cost of the best plan (infinite before the first).
    fn best_cost(&self) -> f64 {
        self.best.as_ref().map_or(f64::INFINITY, |b| b.metrics.cost)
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

    /// Remembers where `e` got stuck if it reached the goal in space but found no speed
    /// profile among the moving obstacles (scored, yet a collision), while there is no
    /// valid plan: the status then says so.
    fn note_blocked_in_time(&mut self, e: &Evaluation<Candidate>) {
        if self.best.is_none() {
            self.blocked_in_time = blocked_in_time_at(e).or(self.blocked_in_time);
        }
    }

    /// Takes `e` (made with `genes` on `prior`) as the best plan if it is valid and
    /// cheaper than the current one.
    fn offer(&mut self, e: &Evaluation<Candidate>, genes: &[f64], prior: Vec<Vec2>, started: Instant) -> bool {
        let Some(m) = e.payload.metrics.as_ref() else { return false };
        self.note_blocked_in_time(e);
        if !e.valid || self.best.as_ref().is_some_and(|b| b.metrics.cost <= m.cost) {
            return false;
        }
        if e.payload.timed.is_none() && needs_timing(&self.world, &self.problem) {
            return false; // not timed: it was dearer than the best when it was evaluated
        }
        // A timed plan's poses need not be the rollout's one for one: no clearances then.
        let (plan, clearances) = match &e.payload.timed {
            Some(timed) => (Plan::from_timed("apa-apf", Status::Reached, timed.clone()), Vec::new()),
            None => (
                Plan::from_poses("apa-apf", Status::Reached, e.payload.poses.clone(), self.problem.vehicle.dt),
                e.payload.clearances.clone(),
            ),
        };
        let clearances = if clearances.len() == plan.poses.len() { clearances } else { Vec::new() };
        let weights = self.weights(genes);
        self.best = Some(BestPlan { plan, metrics: m.clone(), weights, genes: genes.to_vec(), prior, clearances });
        let rec = self.record(started);
        if self.first_solution_s.is_none() {
            self.first_solution_s = Some(rec.time_s);
        }
        self.history.push(rec.clone());
        if let Some(cb) = self.on_improvement.as_mut() {
            cb(&rec);
        }
        if self.plan_listener.is_some() {
            let plan = self.best().expect("just set");
            if let Some(listener) = self.plan_listener.as_mut() {
                listener(&plan);
            }
        }
        true
    }

    /// Runs the path generator once; rolls the best-known weights out on a new path.
    fn generate_prior_path(&mut self, started: Instant) {
        if self.rrt_iterations >= self.rrt_limit {
            return;
        }
        self.rrt_iterations += 1;
        let start = self.problem.task.start.position();
        let goal = self.problem.task.goal.position();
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
        let weights = self.weights(&genes);
        let e = evaluate_weights(&self.world, &self.problem, &self.config, &weights, &points, Some(id), f64::INFINITY);
        self.checks += e.payload.checks;
        self.offer(&e, &genes, points, started);
        self.detour_traffic(&e);
    }

    fn absorb_population(&mut self, started: Instant) {
        let best = self.ga.best().filter(|b| b.eval.valid).map(|b| (b.eval.clone(), b.genes.clone()));
        if best.is_none() && self.best.is_none() {
            let blocked =
                self.ga.population().iter().find(|i| blocked_in_time_at(&i.eval).is_some()).map(|i| i.eval.clone());
            if let Some(e) = blocked {
                self.blocked_in_time = blocked_in_time_at(&e);
                self.detour_traffic(&e);
            }
        }
        self.checks += self.population_checks();
        self.offer_with_prior(best, started);
        // With a best plan (which holds its own poses), no individual's poses can be
        // taken any more: only a cheaper plan is, and that would be a new child.
        if self.best.is_some() {
            self.ga.for_each_payload(|c| {
                c.poses = Vec::new();
                c.clearances = Vec::new();
            });
        }
    }

    /// Collision checks spent on the current population's evaluations.
    fn population_checks(&self) -> u64 {
        self.ga.population().iter().map(|i| i.eval.payload.checks).sum()
    }

    /// Offers an evaluated individual, with the bank path it was rolled out on.
    fn offer_with_prior(&mut self, chosen: Option<(Evaluation<Candidate>, Vec<f64>)>, started: Instant) {
        if let Some((e, genes)) = chosen {
            let prior = e.payload.prior.and_then(|id| self.bank.get(id)).map(|p| p.points.clone()).unwrap_or_default();
            self.offer(&e, &genes, prior, started);
        }
    }

    /// One GA step (or the initial population), abandoned when the deadline passes, a
    /// stop flag is set or world updates arrive while it runs, so a budget is kept
    /// without a partial generation.
    fn evolve(&mut self, started: Instant, deadline: Option<Instant>, flags: &[super::StopFlag]) -> Evolved {
        let abort = AtomicBool::new(false);
        for g in std::mem::take(&mut self.pending_genes) {
            self.ga.append_gene(g);
        }
        let backup = self.ga.clone();
        let (world, problem, config, bank, inbox) = (&self.world, &self.problem, &self.config, &self.bank, &self.inbox);
        let gene_of_index = &self.gene_of_index;
        let k = self.gene_ids.len();
        let default = self.default_genes();
        let time_below = self.best.as_ref().map_or(f64::INFINITY, |b| b.metrics.cost);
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
                Some(p) => evaluate_weights(world, problem, config, &w, &p.points, Some(p.id), time_below),
                None => unevaluated(Status::NoPriorPath),
            }
        };
        let stale = self.population_stale;
        if self.ga.generation() == 0 {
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
        // The snapshot shares the population: let it go before the population is changed.
        drop(backup);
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
        if let Precheck::Done { status, plan } = precheck(&self.world, &self.problem, "apa-apf") {
            // A start in the goal region is its own plan.
            if let Some(plan) = plan.filter(|p| p.status == Status::Reached && self.best.is_none()) {
                let genes = self.default_genes();
                let metrics = plan
                    .metrics
                    .clone()
                    .unwrap_or_else(|| evaluate_in(&self.world, &self.problem, &plan.poses, &self.config.evaluator));
                let start = plan.poses[0].position();
                self.best = Some(BestPlan {
                    weights: self.weights(&genes),
                    genes,
                    prior: vec![start, start],
                    metrics,
                    plan: *plan,
                    clearances: Vec::new(),
                });
            }
            return status;
        }
        self.drain_updates();
        // A stop request ends even a generation in progress (it is then discarded).
        let flags = ts.flags();
        ts.improved(self.best_cost());
        if let Some(status) = self.diagnosed_status(false) {
            return status;
        }
        // Fig. 4: the path generator feeds the bank before the first generation.
        if self.ga.generation() == 0 && self.rrt_iterations == 0 {
            self.generate_prior_path(started);
            ts.improved(self.best_cost());
        }
        // No prior path at the first try: before spending the budget, ask whether one
        // can exist at all (the clearance map proves an unreachable goal in milliseconds).
        // At most a quarter of the time left goes to the proof.
        let affordable = ts
            .time_left()
            .is_none_or(|left| estimated_proof_s(&self.world, &self.problem.vehicle) <= 0.25 * left.as_secs_f64());
        if self.best.is_none() && self.bank.paths().iter().all(|p| p.is_seed) && affordable {
            if let Some(status) = self.diagnosed_status(true) {
                return status;
            }
        }
        while !ts.done() {
            self.drain_updates();
            for _ in 0..self.config.rrt_iterations_per_generation {
                self.generate_prior_path(started);
            }
            if self.best.is_some() {
                ts.improved(self.best_cost());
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
            ts.iteration(self.best_cost());
            ts.improved(self.best_cost());
            if self.history.last().is_none_or(|r| r.generation != self.ga.generation()) {
                let rec = self.record(started);
                self.history.push(rec);
            }
        }
        self.drain_updates();
        self.solve_time += started.elapsed().as_secs_f64();
        if flags.iter().any(|f| f.is_set()) {
            return Status::Interrupted;
        }
        match &self.best {
            Some(_) => Status::Reached,
            None if self.blocked_in_time.is_some() => {
                let [x, y] = self.blocked_in_time.expect("checked");
                Status::Collision { x, y }
            }
            None if self.found_no_prior_path() => Status::NoPriorPath,
            None => Status::Timeout,
        }
    }

    /// The best plan with its metrics and the field it was made in: its genes' weights
    /// for the world as it is now (what a rollout of them would use) and its prior path.
    fn best(&self) -> Option<Plan> {
        self.best.as_ref().map(|b| {
            let field = PlanField::new(&self.weights(&b.genes), &self.world, b.prior.clone());
            Plan { field: Some(Arc::new(field)), ..b.scored_plan() }
        })
    }

    fn clear(&mut self) {
        // The world as it is now: updates are facts about it, not findings to forget.
        let now = Scenario { name: self.name.clone(), world: self.world.clone(), problem: self.problem.clone() };
        let fresh = ApaApf::new(&now, self.seed, self.config.clone());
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

    fn history(&self) -> &[ProgressRecord] {
        &self.history
    }

    fn status_detail(&self) -> Option<String> {
        if self.best.is_none() {
            if let Some([x, y]) = self.blocked_in_time {
                return Some(format!(
                    "paths reach the goal, but no speed profile within the vehicle's limits keeps clear of the moving obstacles (stuck at ({x:.2}, {y:.2}))"
                ));
            }
        }
        if let Some(d) = self.diagnosis.clone().flatten() {
            return Some(d.message());
        }
        (self.best.is_none() && self.found_no_prior_path()).then(|| {
            let tries = self.rrt_iterations;
            match self.prior_kind {
                PriorKind::Grid | PriorKind::Auto => format!(
                    "the grid route search found no corridor as wide as the car from the start to the goal ({tries} tries)"
                ),
                PriorKind::Rrt => format!("the RRT found no prior path for the directive force in {tries} iterations"),
                PriorKind::RrtConnect => {
                    format!("RRT-Connect found no prior path for the directive force in {tries} iterations")
                }
            }
        })
    }

    fn prior_paths(&self) -> Vec<Vec<Vec2>> {
        self.bank.paths().iter().map(|p| p.points.clone()).collect()
    }

    fn set_plan_listener(&mut self, listener: Option<super::PlanListener>) {
        self.plan_listener = listener;
    }
}

/// Where `e` got stuck if it reached the goal in space (it was scored) but is a
/// collision: its speed profile found no way past the moving obstacles.
fn blocked_in_time_at(e: &Evaluation<Candidate>) -> Option<[f64; 2]> {
    match (&e.payload.metrics, e.payload.status) {
        (Some(_), Status::Collision { x, y }) => Some([x, y]),
        _ => None,
    }
}
