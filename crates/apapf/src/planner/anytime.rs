//! Sampling any planner's best plan at given wall-clock times (paper Fig. 11b:
//! APA-APF, naive APF and "RRT kept running" compared over the same time).
//!
//! `solve` is resumable, so the planner runs in slices `Termination::Time(t_k -
//! elapsed)` up to each sample time `t_k` and its best plan is read in between.
//! A planner that throws away work cut off by a slice end (APA-APF discards an
//! interrupted generation) loses up to one unit of work per slice; for APA-APF's own
//! curve its progress records (`ApaApf::history`) come from one uninterrupted solve.

use super::{Plan, Planner, Progress, Status, Termination};
use crate::error::{Error, Result};
use std::time::{Duration, Instant};

/// The planner's state at one sample time.
#[derive(Clone, Debug, PartialEq)]
pub struct AnytimeSample {
    /// The requested sample time (s since sampling began).
    pub time_s: f64,
    /// Wall-clock seconds actually elapsed when the plan was read (>= `time_s`
    /// unless the planner had finished before).
    pub elapsed_s: f64,
    /// The planner's best plan at that moment.
    pub plan: Option<Plan>,
    /// Status returned by the last `solve` call.
    pub status: Status,
    pub progress: Progress,
}

/// Statuses after which another `solve` cannot change the answer.
fn is_final(status: Status) -> bool {
    matches!(status, Status::InvalidStart | Status::InvalidGoal | Status::NoPriorPath)
}

/// Runs `planner` until each of `sample_times` (seconds of wall clock since this call,
/// non-decreasing, finite, >= 0) and records its best plan and progress there.
///
/// A planner whose `solve` returns with more than half of its slice left (a
/// deterministic planner such as naive APF, or one that failed for good) is done:
/// it is not called again and later samples repeat its final state.
pub fn sample_anytime(planner: &mut dyn Planner, sample_times: &[f64]) -> Result<Vec<AnytimeSample>> {
    for (i, t) in sample_times.iter().enumerate() {
        if !(t.is_finite() && *t >= 0.0) {
            return Err(Error::argument("sample_times", format!("entry {i} is {t}; must be a finite number >= 0")));
        }
        if i > 0 && *t < sample_times[i - 1] {
            return Err(Error::argument(
                "sample_times",
                format!("must not decrease (entry {i}: {t} < {})", sample_times[i - 1]),
            ));
        }
    }
    let started = Instant::now();
    let mut out = Vec::with_capacity(sample_times.len());
    let mut status = Status::Timeout;
    let mut finished = false;
    for &t in sample_times {
        while !finished {
            let elapsed = started.elapsed().as_secs_f64();
            let slice = t - elapsed;
            if slice <= 0.0 {
                break;
            }
            let call = Instant::now();
            status = planner.solve(&Termination::Time(Duration::from_secs_f64(slice)));
            let used = call.elapsed().as_secs_f64();
            finished = is_final(status) || used < 0.5 * slice;
        }
        out.push(AnytimeSample {
            time_s: t,
            elapsed_s: started.elapsed().as_secs_f64(),
            plan: planner.best(),
            status,
            progress: planner.progress(),
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::planner::naive::NaiveApf;
    use crate::planner::rrt::{RrtConfig, RrtPlanner};
    use crate::scenario::builtin;

    #[test]
    fn rrt_samples_are_timed_and_never_get_longer() {
        let scn = builtin::load("trap").unwrap();
        let mut rrt = RrtPlanner::new(&scn, 3, RrtConfig::default()).unwrap();
        let times = [0.0, 0.02, 0.05, 0.1, 0.15];
        let samples = sample_anytime(&mut rrt, &times).unwrap();
        assert_eq!(samples.len(), times.len());
        let mut last = f64::INFINITY;
        for (s, t) in samples.iter().zip(times) {
            assert_eq!(s.time_s, t);
            assert!(s.elapsed_s >= t, "read at {} before its time {t}", s.elapsed_s);
            let best = s.progress["best cost"];
            assert!(best <= last, "best length rose from {last} to {best}");
            last = best;
        }
        let final_plan = samples.last().unwrap().plan.as_ref().expect("RRT finds a path on trap in 0.15 s");
        // A geometric path (for a disc of the car's width): its status is the validity
        // checker's verdict for the car.
        let valid = final_plan.metrics.as_ref().expect("checked").valid;
        assert_eq!(final_plan.status == Status::Reached, valid, "{:?}", final_plan.status);
        assert!(samples[0].plan.is_none(), "nothing is solved at t = 0");
    }

    #[test]
    fn a_deterministic_planner_is_solved_once() {
        let scn = builtin::load("trap").unwrap();
        let mut naive = NaiveApf::new(&scn);
        let samples = sample_anytime(&mut naive, &[0.05, 0.1, 0.2]).unwrap();
        // The rollout takes far less than the first slice: the planner is done after
        // one call and the later samples repeat it without waiting for their times.
        assert_eq!(samples[0].progress["rollouts"], 1.0);
        assert!(samples.iter().all(|s| s.plan == samples[0].plan && s.status == samples[0].status));
        assert!(samples[2].elapsed_s < 0.2, "a finished planner is not waited for");
    }

    #[test]
    fn bad_sample_times_are_rejected() {
        let scn = builtin::load("trap").unwrap();
        let mut naive = NaiveApf::new(&scn);
        for bad in [vec![0.1, 0.05], vec![-1.0], vec![f64::NAN]] {
            let e = sample_anytime(&mut naive, &bad).unwrap_err();
            assert!(e.to_string().contains("sample_times"), "{e}");
        }
        assert!(sample_anytime(&mut naive, &[]).unwrap().is_empty());
    }
}
