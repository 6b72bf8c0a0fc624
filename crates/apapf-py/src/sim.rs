//! Binding of the closed-loop driving simulation (`apapf::sim`).

use std::path::Path;
use std::sync::Arc;

use apapf::io::{load_scenario_file_with_events, Event};
use apapf::optimize::ga::GaConfig;
use apapf::planner::apa_apf::ApaApfConfig;
use apapf::planner::prior::PriorKind;
use apapf::scenario::{builtin, Scenario};
use apapf::sim::{
    default_planner, default_planner_for, simulate as core_simulate, PlanningBudget, RangeSensor, SimConfig,
};
use apapf::world::Obstacle;
use pyo3::prelude::*;

use crate::stop::{flag_of, interruptible, PyStopToken};
use crate::{budget_secs, finite, invalid, PyScenario};

/// Scenario, events and hidden obstacles named by `spec`: a scripted built-in
/// (`street-drive`, `city-drive[:seed=N]`), a `.toml` / `.json` scenario file (its
/// `[[events]]`; no hidden obstacles), or any other built-in (no script).
fn resolve(spec: &str) -> apapf::Result<(Scenario, Vec<Event>, Vec<Obstacle>)> {
    if let Some(s) = builtin::load_script(spec)? {
        return Ok((s.scenario, s.events, s.hidden));
    }
    let path = Path::new(spec);
    let is_file = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("toml") || e.eq_ignore_ascii_case("json"));
    if is_file || (!builtin::is_builtin(spec) && path.exists()) {
        let f = load_scenario_file_with_events(path)?;
        return Ok((f.scenario, f.events, f.hidden));
    }
    Ok((builtin::load(spec)?, Vec::new(), Vec::new()))
}

/// Runs the closed-loop simulation; returns the SimLog as JSON text (sim.json).
///
/// `scenario` is a spec (scripted built-in, scenario file with `[[events]]`, other
/// built-in) or a `Scenario`; a `Scenario` runs with the events and hidden obstacles
/// of the spec `script` when given (none otherwise). Budget: `generations` per cycle
/// (deterministic), or `wall_clock` seconds per cycle when given. Setting `stop` (a
/// `StopToken`) ends the run with status `interrupted`.
#[pyfunction]
#[pyo3(signature = (scenario, seed=0, cycle_s=0.2, generations=2, wall_clock=None, sensor_range=25.0, sensor_fov=2.1, sensor_occlusion=true,
                    max_time=300.0, stuck_cycles=25, population=40, record_timing=true, plan_spacing=2.0, script=None, stop=None, prior="auto"))]
#[allow(clippy::too_many_arguments)]
fn simulate(
    py: Python<'_>,
    scenario: &Bound<'_, PyAny>,
    seed: u64,
    cycle_s: f64,
    generations: u64,
    wall_clock: Option<f64>,
    sensor_range: f64,
    sensor_fov: f64,
    sensor_occlusion: bool,
    max_time: f64,
    stuck_cycles: usize,
    population: usize,
    record_timing: bool,
    plan_spacing: f64,
    script: Option<String>,
    stop: Option<PyRef<'_, PyStopToken>>,
    prior: &str,
) -> PyResult<String> {
    let prior: PriorKind = prior.parse().map_err(crate::to_py_err)?;
    enum Source {
        Spec(String),
        Given(Arc<Scenario>),
    }
    let source = if let Ok(s) = scenario.extract::<String>() {
        Source::Spec(s)
    } else if let Ok(s) = scenario.cast::<PyScenario>() {
        Source::Given(Arc::clone(&s.get().inner))
    } else {
        return Err(invalid(
            "scenario",
            format!("expected a name, a path or a Scenario, got {}", crate::type_name(scenario)),
        ));
    };
    let budget = match wall_clock {
        Some(s) => PlanningBudget::WallClock(budget_secs("wall_clock", s)?),
        None => PlanningBudget::Generations(generations),
    };
    if population < 3 {
        return Err(invalid("population", format!("must be at least 3, got {population}")));
    }
    let mut planner = default_planner();
    planner.ga = GaConfig { population, elites: planner.ga.elites.min(population - 1), ..planner.ga };
    let config = SimConfig {
        cycle_s: finite("cycle_s", cycle_s)?,
        budget,
        sensor: RangeSensor {
            range_m: finite("sensor_range", sensor_range)?,
            fov_rad: finite("sensor_fov", sensor_fov)?,
            occlusion: sensor_occlusion,
        },
        max_time_s: finite("max_time", max_time)?,
        stuck_cycles,
        planner,
        plan_every_cycles: 1,
        plan_point_spacing_m: finite("plan_spacing", plan_spacing)?,
        record_timing,
        stop: Some(flag_of(stop).unwrap_or_default()),
    };
    let flag = config.stop.clone();
    interruptible(py, flag.as_ref(), move || {
        let (scn, events, hidden) = match (source, script) {
            (Source::Spec(s), _) => resolve(&s)?,
            (Source::Given(s), Some(spec)) => {
                let (_, events, hidden) = resolve(&spec)?;
                ((*s).clone(), events, hidden)
            }
            (Source::Given(s), None) => ((*s).clone(), Vec::new(), Vec::new()),
        };
        // Lengths of the planner (prior-path margin, field, roll-out) follow the
        // scenario's vehicle; the population is the caller's.
        let mut config = config;
        config.planner =
            ApaApfConfig { ga: config.planner.ga.clone(), prior, ..default_planner_for(&scn.problem.vehicle) };
        Ok(core_simulate(&scn, &events, &hidden, &config, seed)?.to_json())
    })
}

/// Scripted driving scenarios as `(name, description)` pairs.
#[pyfunction]
fn list_sim_scenarios() -> Vec<(String, String)> {
    builtin::list_scripted().into_iter().map(|(n, d)| (n.to_string(), d.to_string())).collect()
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(list_sim_scenarios, m)?)?;
    Ok(())
}
