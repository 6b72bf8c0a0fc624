use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A flag another thread sets to ask a running `solve` to return.
#[derive(Clone, Debug, Default)]
pub struct StopFlag(Arc<AtomicBool>);

impl StopFlag {
    pub fn new() -> Self {
        Self::default()
    }
    pub fn stop(&self) {
        self.0.store(true, Ordering::SeqCst);
    }
    pub fn reset(&self) {
        self.0.store(false, Ordering::SeqCst);
    }
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::SeqCst)
    }
}

/// When `solve` returns: composable like OMPL's planner termination conditions.
#[derive(Clone, Debug)]
pub enum Termination {
    /// Wall-clock budget for this call.
    Time(Duration),
    /// Number of iterations of this call (generations for APA-APF, samples for RRT).
    Iterations(u64),
    /// The best cost improved by less than `epsilon` (relative) over `window` iterations.
    CostConvergence { window: u64, epsilon: f64 },
    /// As soon as a first valid plan exists.
    FirstSolution,
    /// As soon as a valid plan costs at most this (the problem's objective).
    TargetCost(f64),
    /// When another thread sets the flag.
    Flag(StopFlag),
    /// When any of the conditions holds.
    AnyOf(Vec<Termination>),
}

impl Termination {
    /// A time budget in seconds: NaN or negative is no time, infinite or too large for
    /// a `Duration` is no limit (instead of `Duration::from_secs_f64`'s panic).
    pub fn time_secs(s: f64) -> Self {
        Termination::Time(Duration::try_from_secs_f64(s.max(0.0)).unwrap_or(Duration::MAX))
    }

    /// `self` or `other`.
    pub fn or(self, other: Termination) -> Self {
        match self {
            Termination::AnyOf(mut v) => {
                v.push(other);
                Termination::AnyOf(v)
            }
            t => Termination::AnyOf(vec![t, other]),
        }
    }

    /// Starts tracking this condition for one `solve` call.
    pub fn start(&self) -> TerminationState<'_> {
        TerminationState {
            cond: self,
            started: Instant::now(),
            iterations: 0,
            history: Vec::new(),
            solved: false,
            best_cost: f64::INFINITY,
        }
    }
}

/// The running state of a [`Termination`] during one `solve` call. The planner
/// reports iterations, best costs and solutions; `done()` says when to return.
#[derive(Debug)]
pub struct TerminationState<'a> {
    cond: &'a Termination,
    started: Instant,
    iterations: u64,
    history: Vec<f64>,
    solved: bool,
    /// Lowest cost of a valid plan reported so far.
    best_cost: f64,
}

impl TerminationState<'_> {
    /// Records one finished iteration with the best cost after it (infinite if none).
    /// (`best_cost` is the planner's own progress measure, which cost convergence
    /// watches; a target cost is judged on [`TerminationState::improved`] alone.)
    pub fn iteration(&mut self, best_cost: f64) {
        self.iterations += 1;
        self.history.push(best_cost);
        if best_cost.is_finite() {
            self.solved = true;
        }
    }

    /// Records that a valid solution exists.
    pub fn solved(&mut self) {
        self.solved = true;
    }

    /// Records a valid plan of cost `cost` (between iterations too, so a target cost
    /// or a first solution ends the call without waiting for the iteration's end).
    pub fn improved(&mut self, cost: f64) {
        if cost.is_finite() {
            self.solved = true;
            self.best_cost = self.best_cost.min(cost);
        }
    }

    /// Whether the condition looks at costs (a planner whose iterations do not
    /// produce costs for free computes them only then).
    pub fn wants_cost(&self) -> bool {
        fn any(c: &Termination) -> bool {
            match c {
                Termination::TargetCost(_) | Termination::CostConvergence { .. } => true,
                Termination::AnyOf(v) => v.iter().any(any),
                _ => false,
            }
        }
        any(self.cond)
    }

    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }

    pub fn iterations(&self) -> u64 {
        self.iterations
    }

    /// Time left for a time-bounded condition (None if there is no time bound).
    pub fn time_left(&self) -> Option<Duration> {
        fn left(c: &Termination, el: Duration) -> Option<Duration> {
            match c {
                Termination::Time(d) => Some(d.saturating_sub(el)),
                Termination::AnyOf(v) => v.iter().filter_map(|c| left(c, el)).min(),
                _ => None,
            }
        }
        left(self.cond, self.elapsed())
    }

    /// The stop flags inside the condition, so long work can poll them in between.
    pub fn flags(&self) -> Vec<StopFlag> {
        fn collect(c: &Termination, out: &mut Vec<StopFlag>) {
            match c {
                Termination::Flag(f) => out.push(f.clone()),
                Termination::AnyOf(v) => v.iter().for_each(|c| collect(c, out)),
                _ => {}
            }
        }
        let mut out = Vec::new();
        collect(self.cond, &mut out);
        out
    }

    /// True when the condition holds.
    pub fn done(&self) -> bool {
        self.holds(self.cond)
    }

    fn holds(&self, c: &Termination) -> bool {
        match c {
            Termination::Time(d) => self.started.elapsed() >= *d,
            Termination::Iterations(n) => self.iterations >= *n,
            Termination::CostConvergence { window, epsilon } => {
                let w = *window as usize;
                if w == 0 || self.history.len() <= w {
                    return false;
                }
                let now = self.history[self.history.len() - 1];
                let then = self.history[self.history.len() - 1 - w];
                now.is_finite() && then.is_finite() && (then - now) <= epsilon * then.abs().max(1e-12)
            }
            Termination::FirstSolution => self.solved,
            Termination::TargetCost(c) => self.best_cost <= *c,
            Termination::Flag(f) => f.is_set(),
            Termination::AnyOf(v) => v.iter().any(|c| self.holds(c)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iterations_and_any_of() {
        let t = Termination::Iterations(3).or(Termination::FirstSolution);
        let mut s = t.start();
        assert!(!s.done());
        s.iteration(f64::INFINITY);
        assert!(!s.done());
        s.iteration(5.0);
        assert!(s.done(), "first solution");
    }

    #[test]
    fn cost_convergence_needs_a_flat_window() {
        let t = Termination::CostConvergence { window: 2, epsilon: 0.01 };
        let mut s = t.start();
        for c in [10.0, 8.0, 6.0] {
            s.iteration(c);
        }
        assert!(!s.done());
        s.iteration(6.0);
        s.iteration(6.0);
        assert!(s.done());
    }

    #[test]
    fn target_cost_holds_once_a_plan_is_that_cheap() {
        let t = Termination::TargetCost(2.0);
        let mut s = t.start();
        assert!(s.wants_cost());
        s.improved(3.0);
        assert!(!s.done());
        s.improved(f64::INFINITY);
        assert!(!s.done());
        s.improved(2.0);
        assert!(s.done());
        assert!(!Termination::FirstSolution.start().wants_cost());
    }

    #[test]
    fn flag_stops() {
        let f = StopFlag::new();
        let t = Termination::Flag(f.clone());
        let s = t.start();
        assert!(!s.done());
        f.stop();
        assert!(s.done());
    }
}
