//! Runs any [`Planner`] on its own thread for a budget, so the caller (a robot's
//! control loop, the Python binding, a GUI) can read the best plan so far at any
//! moment and stop the work whenever it likes (the anytime use of paper Fig. 4).
//!
//! Why slices: the [`Planner`] trait has no hook for publishing intermediate
//! results (only APA-APF has an improvement callback, and it carries no plan), so
//! the worker calls `solve` repeatedly in short slices — `solve` is resumable — and
//! after each slice copies `best()` and `progress()` into a shared [`Snapshot`].
//! Readers take the snapshot pointer under a mutex held only for an `Arc` clone;
//! they never wait for the solver.
//!
//! Why slices are counted in iterations, not cut by time: APA-APF abandons a
//! generation cut short by a time limit (it keeps no partial generation), and a
//! paper-city generation of 200 takes longer than a 20 ms slice, so time-cut slices
//! would never finish one. Resuming after a cut also draws an extra prior path, so
//! the result would depend on timing. Each slice therefore runs `Iterations(k)`
//! (or until the stop flag or the budget holds), with `k` adapted so a slice lasts
//! about [`BackgroundConfig::slice`]. Splitting an iteration budget into slices
//! gives the same plan as one foreground `solve` with that budget. Until a first
//! valid plan exists, slices of budgets that count no iterations also end at the
//! first solution, so APA-APF's fast first plan is readable long before its first
//! generation ends.

use super::{Plan, Planner, Progress, Status, StopFlag, Termination, TerminationState};
use crate::error::{Error, Result};
use crate::geometry::Vec2;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Largest number of iterations one slice may run (RRT iterations are microseconds).
const MAX_ITERATIONS_PER_SLICE: u64 = 1 << 20;

/// Settings of a [`BackgroundPlanner`].
#[derive(Clone, Debug)]
pub struct BackgroundConfig {
    /// Target duration of one slice, i.e. how often the snapshot is refreshed. A slice
    /// is never shorter than one planner iteration (one GA generation for APA-APF).
    pub slice: Duration,
}

impl Default for BackgroundConfig {
    fn default() -> Self {
        BackgroundConfig { slice: Duration::from_millis(20) }
    }
}

/// What readers see: a copy of the worker's state after its latest slice.
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// The planner's best plan after the latest slice.
    pub best: Option<Plan>,
    pub progress: Progress,
    /// Status returned by the latest slice (`Timeout` before the first one ends).
    pub status: Status,
    /// False once the worker has finished (budget, stop, error or nothing left to do).
    pub running: bool,
    /// Seconds since `spawn`.
    pub elapsed_s: f64,
    /// Slices (calls of `solve`) so far.
    pub slices: u64,
    /// Set when the planner panicked: the message of the panic. The planner stopped there.
    pub error: Option<String>,
    /// The planner's prior paths after the latest slice ([`Planner::prior_paths`]), to show.
    pub priors: Arc<Vec<Vec<Vec2>>>,
}

struct Shared {
    snapshot: Mutex<Arc<Snapshot>>,
    finished: Condvar,
}

impl Shared {
    /// The lock, recovered if a thread panicked while holding it: the value inside is a
    /// whole `Arc` (it is only ever replaced), so it is never half-written.
    fn lock(&self) -> MutexGuard<'_, Arc<Snapshot>> {
        self.snapshot.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// A new best plan in the middle of a slice: the latest snapshot with that plan.
    fn publish_best(&self, plan: &Plan) {
        let mut guard = self.lock();
        // Everything but the plan as it was (the old best is not copied just to be replaced).
        let s = &**guard;
        let next = Snapshot {
            best: Some(plan.clone()),
            progress: s.progress.clone(),
            status: s.status,
            running: s.running,
            elapsed_s: s.elapsed_s,
            slices: s.slices,
            error: s.error.clone(),
            priors: Arc::clone(&s.priors),
        };
        *guard = Arc::new(next);
    }

    fn publish(&self, snapshot: Snapshot) {
        let done = !snapshot.running;
        *self.lock() = Arc::new(snapshot);
        if done {
            self.finished.notify_all();
        }
    }
}

/// A planner solving on its own thread; see the module documentation.
pub struct BackgroundPlanner {
    handle: BackgroundHandle,
    worker: Option<JoinHandle<Box<dyn Planner>>>,
    name: String,
}

/// A cheap, cloneable view of a [`BackgroundPlanner`] for other threads: read the
/// snapshot, stop, wait. It stays valid after the planner is joined or dropped.
#[derive(Clone)]
pub struct BackgroundHandle {
    shared: Arc<Shared>,
    stop: StopFlag,
}

impl BackgroundHandle {
    /// The latest snapshot (a pointer copy; never waits for the solver).
    pub fn snapshot(&self) -> Arc<Snapshot> {
        Arc::clone(&self.shared.lock())
    }

    /// The best plan after the latest slice.
    pub fn best(&self) -> Option<Plan> {
        self.snapshot().best.clone()
    }

    pub fn progress(&self) -> Progress {
        self.snapshot().progress.clone()
    }

    pub fn status(&self) -> Status {
        self.snapshot().status
    }

    pub fn is_running(&self) -> bool {
        self.snapshot().running
    }

    /// The panic message if the planner panicked.
    pub fn error(&self) -> Option<String> {
        self.snapshot().error.clone()
    }

    /// Asks the worker to finish; returns at once. The worker ends after the iteration
    /// it is in (for APA-APF at most one generation).
    pub fn stop(&self) {
        self.stop.stop();
    }

    /// Waits up to `timeout` for the worker to finish; true if it has.
    pub fn wait(&self, timeout: Duration) -> bool {
        let guard = self.shared.lock();
        let result = self.shared.finished.wait_timeout_while(guard, timeout, |s| s.running);
        let guard = match result {
            Ok((g, _)) => g,
            Err(poisoned) => poisoned.into_inner().0,
        };
        !guard.running
    }
}

impl BackgroundPlanner {
    /// Starts `planner` on a new thread, solving until `budget` holds (measured over the
    /// whole background run: time since spawn, iterations summed over slices) or
    /// [`stop`](Self::stop) is called.
    pub fn spawn(planner: Box<dyn Planner>, budget: Termination) -> Result<Self> {
        Self::spawn_with(planner, budget, BackgroundConfig::default())
    }

    /// As [`spawn`](Self::spawn) with explicit settings.
    pub fn spawn_with(planner: Box<dyn Planner>, budget: Termination, config: BackgroundConfig) -> Result<Self> {
        if config.slice.is_zero() {
            return Err(Error::argument("slice", "must be a positive duration"));
        }
        validate_budget(&budget)?;
        let name = planner.name().to_string();
        let initial = Snapshot {
            best: planner.best(),
            progress: planner.progress(),
            status: Status::Timeout,
            running: true,
            elapsed_s: 0.0,
            slices: 0,
            error: None,
            priors: Arc::new(planner.prior_paths()),
        };
        let shared = Arc::new(Shared { snapshot: Mutex::new(Arc::new(initial)), finished: Condvar::new() });
        let stop = StopFlag::new();
        let worker = {
            let (shared, stop) = (Arc::clone(&shared), stop.clone());
            std::thread::Builder::new()
                .name(format!("apapf-{name}"))
                .spawn(move || run(planner, budget, config, stop, shared))
                .map_err(|e| Error::Internal(format!("cannot start the planner thread: {e}")))?
        };
        Ok(BackgroundPlanner { handle: BackgroundHandle { shared, stop }, worker: Some(worker), name })
    }

    /// Name of the planner running.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// A view for other threads (snapshot, stop, wait).
    pub fn handle(&self) -> BackgroundHandle {
        self.handle.clone()
    }

    /// The latest snapshot (a pointer copy; never waits for the solver).
    pub fn snapshot(&self) -> Arc<Snapshot> {
        self.handle.snapshot()
    }

    /// The best plan after the latest slice.
    pub fn best(&self) -> Option<Plan> {
        self.handle.best()
    }

    pub fn progress(&self) -> Progress {
        self.handle.progress()
    }

    pub fn status(&self) -> Status {
        self.handle.status()
    }

    pub fn is_running(&self) -> bool {
        self.handle.is_running()
    }

    /// The panic message if the planner panicked.
    pub fn error(&self) -> Option<String> {
        self.handle.error()
    }

    /// See [`BackgroundHandle::stop`].
    pub fn stop(&self) {
        self.handle.stop();
    }

    /// Waits up to `timeout` for the worker to finish; true if it has.
    pub fn wait(&self, timeout: Duration) -> bool {
        self.handle.wait(timeout)
    }

    /// Waits for the worker to finish (it runs on until its budget unless stopped) and
    /// gives the planner back, e.g. to resume it in the foreground or read its details.
    pub fn join(mut self) -> Result<Box<dyn Planner>> {
        self.join_worker()
    }

    fn join_worker(&mut self) -> Result<Box<dyn Planner>> {
        let worker =
            self.worker.take().ok_or_else(|| Error::Internal("the planner thread was already joined".into()))?;
        // The worker catches panics of the planner; a panic escaping it would be ours.
        worker.join().map_err(|p| Error::Internal(format!("the planner thread died: {}", panic_message(p.as_ref()))))
    }
}

impl Drop for BackgroundPlanner {
    /// Stops the worker and waits for it, so no thread is left solving unseen.
    fn drop(&mut self) {
        if self.worker.is_some() {
            self.stop();
            let _ = self.join_worker();
        }
    }
}

/// Rejects budgets that are wrong rather than merely long.
fn validate_budget(budget: &Termination) -> Result<()> {
    match budget {
        Termination::CostConvergence { epsilon, .. } if !(epsilon.is_finite() && *epsilon >= 0.0) => {
            Err(Error::argument(
                "budget",
                format!("cost convergence epsilon must be finite and >= 0, got {}", crate::error::Num(*epsilon)),
            ))
        }
        Termination::AnyOf(v) => v.iter().try_for_each(validate_budget),
        _ => Ok(()),
    }
}

fn contains_cost_convergence(t: &Termination) -> bool {
    match t {
        Termination::CostConvergence { .. } => true,
        Termination::AnyOf(v) => v.iter().any(contains_cost_convergence),
        _ => false,
    }
}

/// Iterations the budget still allows (None: no iteration bound).
fn iterations_left(t: &Termination, done: u64) -> Option<u64> {
    match t {
        Termination::Iterations(n) => Some(n.saturating_sub(done)),
        Termination::AnyOf(v) => v.iter().filter_map(|c| iterations_left(c, done)).min(),
        _ => None,
    }
}

/// Conditions of the budget a planner can check itself within a slice (first
/// solution, the user's own flags). Termination has only any-of composition, so each
/// leaf alone ends the budget.
fn slice_conditions(t: &Termination, out: &mut Vec<Termination>) {
    match t {
        Termination::FirstSolution | Termination::Flag(_) => out.push(t.clone()),
        Termination::AnyOf(v) => v.iter().for_each(|c| slice_conditions(c, out)),
        _ => {}
    }
}

/// The termination of the next slice; `until_first_solution` also ends it as soon as a
/// first valid plan exists, so that plan is published at once.
fn slice_termination(
    budget: &Termination,
    state: &TerminationState<'_>,
    stop: &StopFlag,
    iterations: u64,
    until_first_solution: bool,
) -> Termination {
    let mut conditions = vec![Termination::Flag(stop.clone())];
    if until_first_solution {
        conditions.push(Termination::FirstSolution);
    }
    let iterations = iterations_left(budget, state.iterations()).map_or(iterations, |left| left.min(iterations));
    conditions.push(Termination::Iterations(iterations));
    if let Some(left) = state.time_left() {
        conditions.push(Termination::Time(left));
    }
    slice_conditions(budget, &mut conditions);
    Termination::AnyOf(conditions)
}

fn best_cost(progress: &Progress) -> f64 {
    progress.get("best cost").copied().unwrap_or(f64::INFINITY)
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "panic".into())
}

/// The worker thread: solve in slices, publish after each, return the planner.
fn run(
    mut planner: Box<dyn Planner>,
    budget: Termination,
    config: BackgroundConfig,
    stop: StopFlag,
    shared: Arc<Shared>,
) -> Box<dyn Planner> {
    let started = Instant::now();
    // New best plans are readable the moment the planner has them, not only at the
    // end of the slice (a reactive replan after a world update takes milliseconds;
    // a slice may hold a whole generation).
    let publisher = Arc::clone(&shared);
    planner.set_plan_listener(Some(Box::new(move |plan: &Plan| publisher.publish_best(plan))));
    let mut state = budget.start();
    // Cost convergence is judged on the best cost after every iteration, which the
    // worker only sees between slices: one iteration per slice keeps it exact.
    let adapt = !contains_cost_convergence(&budget);
    // APA-APF finds its first plan within milliseconds, long before its first
    // generation ends: a slice that ends at the first solution publishes it at once.
    // Only where iterations are not counted: such a slice may end before its
    // iterations, and the count would be off.
    let early_first_plan = adapt && iterations_left(&budget, 0).is_none();
    let mut solved = planner.best().is_some_and(|p| p.status.is_success());
    let mut per_slice: u64 = 1;
    let mut last = shared.lock().as_ref().clone();
    let outcome = catch_unwind(AssertUnwindSafe(|| {
        while !stop.is_set() && !state.done() {
            let term = slice_termination(&budget, &state, &stop, per_slice, early_first_plan && !solved);
            let requested = iterations_left(&term, 0).unwrap_or(per_slice);
            let slice_started = Instant::now();
            let status = planner.solve(&term);
            let took = slice_started.elapsed();
            let (best, progress) = (planner.best(), planner.progress());
            // A slice that changed nothing means the planner has nothing left to do
            // (naive APF after its one rollout): finish instead of spinning.
            let idle = last.slices > 0 && best == last.best && progress == last.progress;
            solved = best.as_ref().is_some_and(|p| p.status.is_success());
            let cost = best_cost(&progress);
            for _ in 0..requested {
                state.iteration(cost);
            }
            if solved {
                state.solved();
            }
            let hopeless = matches!(
                status,
                Status::InvalidStart | Status::InvalidGoal | Status::Unreachable | Status::BlockedStart
            );
            let running = !(idle || hopeless || stop.is_set() || state.done());
            last = Snapshot {
                best,
                progress,
                status,
                running,
                elapsed_s: started.elapsed().as_secs_f64(),
                slices: last.slices + 1,
                error: None,
                priors: Arc::new(planner.prior_paths()),
            };
            shared.publish(last.clone());
            if !running {
                return;
            }
            if adapt {
                if took < config.slice / 2 {
                    per_slice = (per_slice * 2).min(MAX_ITERATIONS_PER_SLICE);
                } else if took > config.slice * 2 {
                    per_slice = (per_slice / 2).max(1);
                }
            }
        }
    }));
    let error = outcome.err().map(|p| panic_message(p.as_ref()));
    if error.is_some() || last.running {
        // The loop ended without a final publish: stopped before a slice, the budget
        // already held, or the planner panicked.
        last.running = false;
        last.elapsed_s = started.elapsed().as_secs_f64();
        last.error = error;
        shared.publish(last);
    }
    planner.set_plan_listener(None);
    planner
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slice_keeps_the_budget_leaves_and_the_stop_flag() {
        let user = StopFlag::new();
        let budget = Termination::Iterations(5).or(Termination::FirstSolution).or(Termination::Flag(user.clone()));
        let mut state = budget.start();
        state.iteration(f64::INFINITY);
        state.iteration(f64::INFINITY);
        let stop = StopFlag::new();
        let t = slice_termination(&budget, &state, &stop, 8, false);
        assert_eq!(iterations_left(&t, 0), Some(3), "never past the budget's iterations");
        let Termination::AnyOf(v) = &t else { panic!("any-of expected") };
        assert!(v.iter().any(|c| matches!(c, Termination::FirstSolution)));
        assert_eq!(v.iter().filter(|c| matches!(c, Termination::Flag(_))).count(), 2);
        assert!(!v.iter().any(|c| matches!(c, Termination::Time(_))), "no time bound in the budget, none in the slice");
    }

    #[test]
    fn slice_carries_the_time_left() {
        let budget = Termination::Time(Duration::from_secs(100));
        let state = budget.start();
        let t = slice_termination(&budget, &state, &StopFlag::new(), 4, true);
        let Termination::AnyOf(v) = &t else { panic!("any-of expected") };
        let left = v.iter().find_map(|c| if let Termination::Time(d) = c { Some(*d) } else { None });
        assert!(left.is_some_and(|d| d <= Duration::from_secs(100) && d > Duration::from_secs(99)));
        assert_eq!(iterations_left(&t, 0), Some(4));
        assert!(v.iter().any(|c| matches!(c, Termination::FirstSolution)), "asked to end at the first plan");
    }

    #[test]
    fn bad_budgets_and_slices_are_rejected() {
        let bad =
            Termination::Time(Duration::from_secs(1)).or(Termination::CostConvergence { window: 3, epsilon: f64::NAN });
        assert!(validate_budget(&bad).is_err());
        assert!(validate_budget(&Termination::CostConvergence { window: 3, epsilon: 0.01 }).is_ok());
    }
}
