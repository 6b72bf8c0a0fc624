//! Reactive replanning (paper section V, Fig. 10): a world change is answered at
//! once by rolling the best weights out again in the new field.

use super::candidate::{evaluate_weights_after, unchanged_prefix};
use super::chromosome::{default_repulsive_gene, gene_of_index, mean_repulsive_gene};
use super::ApaApf;
use crate::error::Result;
use crate::geometry::{Pose, Vec2};
use crate::optimize::bank::PathId;
use crate::optimize::evaluate_in;
use crate::planner::repair::detours_around;
use crate::planner::rrt::prior_path_radius;
use crate::world::{World, WorldUpdate};
use std::time::Instant;

/// How a valid plan was found again after a world change (or a re-root).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReplanMethod {
    /// The old plan is still valid in the new world.
    StillValid,
    /// The best weights rolled out again on the same prior path (paper section V).
    BestWeights,
    /// The same prior path bent around the changed obstacle (`planner::repair`).
    RepairedPath,
    /// Another banked prior path.
    Bank,
    /// A new prior path from the path generator.
    Rrt,
    /// No valid plan yet.
    NotFound,
}

impl ReplanMethod {
    /// The name in logs, sim.json and the Fig. 10 tables.
    pub fn as_str(self) -> &'static str {
        match self {
            ReplanMethod::StillValid => "still valid",
            ReplanMethod::BestWeights => "best weights",
            ReplanMethod::RepairedPath => "repaired path",
            ReplanMethod::Bank => "bank",
            ReplanMethod::Rrt => "rrt",
            ReplanMethod::NotFound => "none",
        }
    }
}

impl std::fmt::Display for ReplanMethod {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// One try of a reactive replan: a chromosome on a prior path (`id` when the path
/// is in the bank).
pub(super) struct Attempt {
    pub genes: Vec<f64>,
    pub prior: Vec<Vec2>,
    pub id: Option<PathId>,
}

/// How many of the bank's shortest paths a reactive replan tries before asking the
/// path generator for new ones.
const BANK_PATHS_TRIED: usize = 8;

impl ApaApf {
    /// Rolls the attempts out in order, each continuing after the driven `prefix` (whose
    /// known clearances in the current world are `prefix_clearances`, see
    /// [`evaluate_weights_after`]), and offers each; returns the first that became the
    /// best plan.
    pub(super) fn offer_first(
        &mut self,
        attempts: Vec<Attempt>,
        prefix: &[Pose],
        prefix_clearances: &[f64],
        steer: f64,
        t0: Instant,
    ) -> Option<Attempt> {
        for a in attempts {
            let w = self.weights(&a.genes);
            let e = evaluate_weights_after(
                &self.world,
                &self.problem,
                &self.config,
                &w,
                &a.prior,
                a.id,
                prefix,
                prefix_clearances,
                steer,
                f64::INFINITY,
            );
            self.checks += e.payload.checks;
            if self.offer(&e, &a.genes, a.prior.clone(), t0) {
                return Some(a);
            }
        }
        None
    }

    /// `genes` on each of the bank's shortest paths.
    pub(super) fn bank_attempts(&self, genes: &[f64]) -> Vec<Attempt> {
        let paths = self.bank.paths().iter().take(BANK_PATHS_TRIED);
        paths.map(|p| Attempt { genes: genes.to_vec(), prior: p.points.clone(), id: Some(p.id) }).collect()
    }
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
    /// How it was found.
    pub method: ReplanMethod,
    /// Bank paths removed because they now collide.
    pub invalidated: usize,
    /// Set when the update itself was rejected (unknown id, invalid shape); the world
    /// is then unchanged.
    pub error: Option<String>,
}

impl ApaApf {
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
        self.forget_diagnosis();
        if let WorldUpdate::Add(o) = update {
            // The new obstacle gets its own repulsive gene, starting at the mean.
            let mean = match &self.best {
                Some(b) => mean_repulsive_gene(&b.genes),
                None => mean_repulsive_gene(&self.default_genes()),
            };
            self.gene_ids.push(o.id);
            self.pending_genes.push(mean);
            if let Some(b) = self.best.as_mut() {
                b.genes.push(mean);
            }
        }
        if let WorldUpdate::Remove { id } = update {
            // A removed obstacle's gene goes with it: a session that adds and removes
            // obstacles for hours keeps chromosomes as long as its world, not its past.
            if let Some(g) = self.gene_ids.iter().position(|g| g == id) {
                // The last genes may still wait to join the population.
                let in_population = self.gene_ids.len() - self.pending_genes.len();
                self.gene_ids.remove(g);
                if g < in_population {
                    self.ga.remove_gene(g + 1);
                } else {
                    self.pending_genes.remove(g - in_population);
                }
                if let Some(b) = self.best.as_mut().filter(|b| b.genes.len() > g + 1) {
                    b.genes.remove(g + 1);
                }
            }
        }
        self.gene_of_index = gene_of_index(&self.world, &self.gene_ids);
        self.population_stale = true;
        self.rrt_limit = self.rrt_iterations + self.config.max_rrt_iterations;
        let old = self.best.take();
        let mut method = ReplanMethod::NotFound;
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
        let fp = self.problem.vehicle.footprint();
        // A footprint whose bounding circle misses the changed obstacle's bounding box
        // cannot touch it: only the poses near it need the exact test.
        let changed_box = changed_shape.as_ref().and_then(|s| s.to_parry().ok()).map(|(p, s)| s.compute_aabb(&p));
        let may_touch = |p: &Pose| {
            changed_box.is_none_or(|b| {
                let c = fp.center(p);
                let dx = (b.mins.x - c.x).max(c.x - b.maxs.x).max(0.0);
                let dy = (b.mins.y - c.y).max(c.y - b.maxs.y).max(0.0);
                dx * dx + dy * dy <= fp.bounding_radius() * fp.bounding_radius()
            })
        };
        if let Some(b) = &old {
            let hit = alone.as_ref().is_some_and(|w| b.plan.poses.iter().any(|p| may_touch(p) && w.collides(&fp, p)));
            let m = if hit {
                None
            } else {
                Some(evaluate_in(&self.world, &self.problem, &b.plan.poses, &self.config.evaluator))
            };
            if let Some(m) = m.filter(|m| m.valid) {
                let mut kept = b.clone();
                kept.metrics = m;
                // Measured in the world before the change, which may have moved them.
                kept.clearances = Vec::new();
                self.best = Some(kept);
                method = ReplanMethod::StillValid;
                latency = Some(t0.elapsed());
            }
        }
        let mut genes = old.as_ref().map(|b| b.genes.clone()).unwrap_or_else(|| self.default_genes());
        genes.resize(self.gene_ids.len() + 1, genes.last().copied().unwrap_or_else(default_repulsive_gene));
        // The changed obstacle's gene: its repulsion is what has to bend the plan, so
        // the reactive roll-out tries it at its value and then stronger (log10 steps).
        let changed_gene = self.gene_ids.iter().position(|g| *g == update.obstacle_id()).map(|g| g + 1);
        let radius = prior_path_radius(&self.world, &self.problem, self.config.rrt.margin);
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
                        unchanged_prefix(&b.plan.poses, shape, &self.problem, self.config.rollout.field.cutoff + 15.0)
                    }
                    None => (vec![self.problem.task.start], 0.0),
                };
                // Added obstacle: the prefix stays beyond the field's cutoff from it, so
                // its clearances (capped at the cutoff) are the old plan's. A moved or
                // removed one may have been near the prefix before: measure again.
                let known = matches!(update, WorldUpdate::Add(_)) && b.clearances.len() >= prefix.len();
                let prefix_clearances = if known { &b.clearances[..prefix.len()] } else { &[][..] };
                let attempts: Vec<Attempt> = priors
                    .iter()
                    .flat_map(|prior| {
                        steps.iter().map(|step| {
                            let mut g = genes.clone();
                            if let Some(k) = changed_gene {
                                g[k] = base + step;
                            }
                            Attempt { genes: g, prior: prior.clone(), id: None }
                        })
                    })
                    .collect();
                if let Some(a) = self.offer_first(attempts, &prefix, prefix_clearances, steer, t0) {
                    latency = Some(t0.elapsed());
                    method = if a.prior == b.prior {
                        ReplanMethod::BestWeights
                    } else {
                        // Keep the repaired path for the GA too.
                        let _ = self.bank.insert(a.prior.clone());
                        ReplanMethod::RepairedPath
                    };
                    genes = a.genes;
                }
            }
        }
        let invalidated = self.bank.invalidate_in(&self.world, radius).len();
        if self.best.is_none() {
            let attempts = self.bank_attempts(&genes);
            let start = [self.problem.task.start];
            if self.offer_first(attempts, &start, &[], 0.0, t0).is_some() {
                method = ReplanMethod::Bank;
                latency = Some(t0.elapsed());
            }
        }
        let mut tries = 0;
        while self.best.is_none() && tries < 5 {
            tries += 1;
            self.generate_prior_path(t0);
            if self.best.is_some() {
                method = ReplanMethod::Rrt;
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
    pub(super) fn drain_updates(&mut self) {
        for u in self.inbox.take() {
            if let Err(e) = self.apply_update(&u) {
                self.replans.push(ReplanRecord {
                    cause: u.describe(),
                    latency_s: 0.0,
                    valid: self.best.is_some(),
                    method: ReplanMethod::NotFound,
                    invalidated: 0,
                    error: Some(e.to_string()),
                });
            }
        }
    }
}
