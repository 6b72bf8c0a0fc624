use super::candidate::BestPlan;
use super::chromosome::default_repulsive_gene;
use super::replanning::{Attempt, ReplanMethod, ReplanRecord};
use super::ApaApf;
use crate::error::Result;
use crate::geometry::{Pose, Vec2};
use crate::optimize::bank::{PathId, PriorPathBank};
use crate::optimize::evaluate_in;
use crate::planner::rrt::prior_path_radius;
use crate::planner::{Plan, Status};
use crate::problem::Problem;
use std::time::Instant;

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
        self.problem.task.start = pose;
        self.forget_diagnosis();
        let here = pose.position();
        let goal = self.problem.task.goal.position();
        let lookahead = 2.0 * self.problem.vehicle.length;
        let radius = prior_path_radius(&self.world, &self.problem, self.config.rrt.margin);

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
        let mut method = ReplanMethod::NotFound;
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
                let m = evaluate_in(&self.world, &self.problem, &poses, &self.config.evaluator);
                if m.valid {
                    let prior = reanchored(&b.prior, here, lookahead).unwrap_or_else(|| vec![here, goal]);
                    let plan = Plan::from_poses("apa-apf", Status::Reached, poses, self.problem.vehicle.dt);
                    self.best = Some(BestPlan {
                        plan,
                        metrics: m,
                        weights: b.weights.clone(),
                        genes: b.genes.clone(),
                        prior,
                        clearances: Vec::new(),
                    });
                    method = ReplanMethod::StillValid;
                }
            }
        }
        if self.best.is_none() {
            let mut genes = old.as_ref().map(|b| b.genes.clone()).unwrap_or_else(|| self.default_genes());
            genes.resize(self.gene_ids.len() + 1, genes.last().copied().unwrap_or_else(default_repulsive_gene));
            let mut attempts = Vec::new();
            if let Some(p) = old.as_ref().and_then(|b| reanchored(&b.prior, here, lookahead)) {
                attempts.push(Attempt { genes: genes.clone(), prior: p, id: None });
            }
            let from_best = attempts.len();
            attempts.extend(self.bank_attempts(&genes));
            let tried: Vec<Vec<Vec2>> = attempts.iter().map(|a| a.prior.clone()).collect();
            if let Some(a) = self.offer_first(attempts, &[pose], &[], 0.0, t0) {
                let k = tried.iter().position(|p| *p == a.prior).unwrap_or(from_best);
                method = if k < from_best { ReplanMethod::BestWeights } else { ReplanMethod::Bank };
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

    /// The problem the planner works on (its start follows [`ApaApf::set_start`]).
    pub fn problem(&self) -> &Problem {
        &self.problem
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
