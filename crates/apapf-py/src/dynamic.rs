//! Binding of dynamic-world features: the Fig. 10 reaction experiment (an obstacle
//! dropped on the current plan; APA-APF reactive replanning vs RRT from scratch).

use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::ApaApfConfig;
use apapf::planner::replanning::{obstacle_on_plan_trials, ReplanTrialConfig};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{invalid, PyScenario};

/// Runs the Fig. 10 protocol for trials `first_trial .. first_trial + trials`; one
/// dict per (trial, method): `trial`, `method` (`apa-apf` / `rrt`), `latency_ms`,
/// `valid`, `how`, `obstacle` (x, y, theta).
#[pyfunction]
#[pyo3(signature = (scenario, trials=20, seed=0, warm_generations=1, threads=1, population=200, first_trial=0))]
#[allow(clippy::too_many_arguments)]
fn replanning_trials<'py>(
    py: Python<'py>,
    scenario: PyRef<'py, PyScenario>,
    trials: usize,
    seed: u64,
    warm_generations: u64,
    threads: usize,
    population: usize,
    first_trial: usize,
) -> PyResult<Bound<'py, PyList>> {
    if trials == 0 {
        return Err(invalid("trials", "must be at least 1"));
    }
    if threads == 0 {
        return Err(invalid("threads", "must be at least 1"));
    }
    let s = scenario.inner.clone();
    let last = first_trial.checked_add(trials).ok_or_else(|| invalid("first_trial", "too large"))?;
    let config = ReplanTrialConfig {
        trials: first_trial..last,
        seed,
        warm_generations,
        planner: ApaApfConfig {
            threads,
            ga: GaConfig {
                population,
                elites: GaConfig::default().elites.min(population.saturating_sub(1)),
                ..GaConfig::default()
            },
            ..ApaApfConfig::for_vehicle(&s.problem.vehicle)
        },
        ..ReplanTrialConfig::default()
    };
    let rows = crate::stop::interruptible(py, None, move || obstacle_on_plan_trials(&s, &config))?;
    let out = PyList::empty(py);
    for r in rows {
        let d = PyDict::new(py);
        d.set_item("trial", r.trial)?;
        d.set_item("method", r.method)?;
        d.set_item("latency_ms", r.latency_ms)?;
        d.set_item("valid", r.valid)?;
        d.set_item("how", r.how.map(|m| m.as_str()).unwrap_or(""))?;
        d.set_item("obstacle", (r.obstacle.x, r.obstacle.y, r.obstacle.theta))?;
        out.append(d)?;
    }
    Ok(out)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(replanning_trials, m)?)?;
    Ok(())
}
