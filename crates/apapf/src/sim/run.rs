//! The simulation loop (see the module docs of [`crate::sim`]).

use super::{
    AppliedEvent, HiddenObstacle, PlanningBudget, SimConfig, SimLog, SimPlan, SimReplan, SimSettings, SimSighting,
    SimStatus,
};
use crate::error::{Error, Result};
use crate::geometry::{Pose, Vec2};
use crate::io::Event;
use crate::planner::apa_apf::{ApaApf, ReplanMethod, ReplanRecord};
use crate::planner::speed_profile::ArcLength;
use crate::planner::{Planner, Termination};
use crate::scenario::Scenario;
use crate::world::{MoveTarget, MovingObstacle, Obstacle, Trajectory, World, WorldUpdate};
use std::collections::BTreeMap;

/// Tolerance when comparing event times with the simulation clock (s).
const TIME_EPS: f64 = 1e-9;

/// Drives the scenario's vehicle from its start to its goal in closed loop with
/// APA-APF (see the module docs for the cycle).
///
/// # Arguments
/// * `scenario` - the prior map (what the planner knows at the start), vehicle and task.
/// * `events` - scripted world changes, in time order (as loaded from a scenario file).
/// * `hidden` - obstacles of the true world that are not on the prior map; the
///   sensor reveals them.
/// * `seed` - the planner's seed; with [`PlanningBudget::Generations`] one seed gives
///   one log (timing aside, see [`SimConfig::record_timing`]).
///
/// # Errors
/// A bad configuration, a hidden obstacle whose id is already used (or that overlaps
/// the start pose), or events out of time order.
///
/// # Example
/// ```no_run
/// use apapf::sim::{simulate, SimConfig};
/// let s = apapf::scenario::builtin::load("street-drive")?;
/// let log = simulate(&s, &[], &[], &SimConfig::default(), 0)?;
/// println!("{}: {} after {:.1} s", log.scenario, log.status.as_str(), log.time_s);
/// # Ok::<(), apapf::Error>(())
/// ```
pub fn simulate(
    scenario: &Scenario,
    events: &[Event],
    hidden: &[Obstacle],
    config: &SimConfig,
    seed: u64,
) -> Result<SimLog> {
    config.validate()?;
    scenario.validate()?;
    // The planner knows the moving obstacles only as the sensor tracks them; the true
    // world keeps their trajectories, in the simulation's clock.
    let traffic: Vec<MovingObstacle> = scenario.world.moving().to_vec();
    let mut still = scenario.clone();
    still.world.set_moving(Vec::new())?;
    let scenario = &still;
    if events.windows(2).any(|w| w[1].time < w[0].time) || events.iter().any(|e| !(e.time.is_finite() && e.time >= 0.0))
    {
        return Err(Error::argument("events", "event times must be finite, >= 0 and in increasing order"));
    }
    let vehicle = &scenario.problem.vehicle;
    let fp = vehicle.footprint();
    let mut truth = scenario.world.clone();
    for (i, o) in hidden.iter().enumerate() {
        truth.add(o.clone()).map_err(|e| e.in_field(&format!("hidden[{i}]")))?;
    }
    if truth.collides(&fp, &scenario.problem.task.start) {
        return Err(Error::argument("hidden", "a hidden obstacle overlaps the vehicle at the start"));
    }
    truth.set_moving(traffic)?;
    let steps_per_cycle = ((config.cycle_s / vehicle.dt).round() as usize).max(1);
    let cycle = steps_per_cycle as f64 * vehicle.dt;
    let mut planner = ApaApf::new(scenario, seed, config.planner.clone())?;

    let mut log = SimLog {
        scenario: scenario.name.clone(),
        seed,
        settings: SimSettings {
            cycle_s: cycle,
            budget: config.budget,
            sensor: config.sensor,
            max_time_s: config.max_time_s,
            stuck_cycles: config.stuck_cycles,
            population: config.planner.ga.population,
        },
        vehicle: vehicle.clone(),
        status: SimStatus::Timeout,
        reason: String::new(),
        time_s: 0.0,
        cycles: 0,
        distance_m: 0.0,
        stopped_cycles: 0,
        trajectory: vec![row(0.0, &scenario.problem.task.start)],
        events: Vec::new(),
        replans: Vec::new(),
        plans: Vec::new(),
        hidden: hidden.iter().map(|o| HiddenObstacle { obstacle: o.clone(), revealed_at: None }).collect(),
        sightings: Vec::new(),
        speeds: vec![[0.0, scenario.problem.initial_speed()]],
        final_obstacles: Vec::new(),
        planner_progress: BTreeMap::new(),
    };
    let timing = config.record_timing;
    let note = |log: &mut SimLog, time: f64, cause: String, r: &ReplanRecord| {
        log.replans.push(SimReplan {
            time,
            cause,
            latency_ms: timing.then_some(r.latency_s * 1e3),
            valid: r.valid,
            method: r.method.to_string(),
            invalidated: r.invalidated,
        });
    };

    let mut t = 0.0;
    let mut pose = scenario.problem.task.start;
    let mut speed = scenario.problem.initial_speed();
    let mut tracks: BTreeMap<u64, SimSighting> = BTreeMap::new();
    let mut next_event = 0;
    let mut still = 0usize;
    // The rest of the path the vehicle is on, from its pose: where it brakes when it
    // has no plan to follow (at the start, straight ahead).
    let mut last_path = vec![pose];
    let goal = scenario.problem.task.goal.clone();
    let budget = match config.budget {
        PlanningBudget::Generations(n) => Termination::Iterations(n),
        PlanningBudget::WallClock(s) => Termination::time_secs(s),
    };
    // A stop request also ends the cycle's planning, so the run ends within one GA step.
    let budget = match &config.stop {
        Some(flag) => budget.or(Termination::Flag(flag.clone())),
        None => budget,
    };
    let stopped = || config.stop.as_ref().is_some_and(|f| f.is_set());
    let (status, reason) = 'run: loop {
        // 1. Scripted events (true world first; the planner when it may know).
        while next_event < events.len() && events[next_event].time <= t + TIME_EPS {
            let e = &events[next_event];
            next_event += 1;
            let id = e.obstacle_id();
            let known = matches!(e.action, WorldUpdate::Add(_)) || planner.world().index_of(id).is_some();
            let mut applied = AppliedEvent {
                time: t,
                scheduled: e.time,
                action: action_name(&e.action).into(),
                id: id.0,
                obstacle: None,
                known_to_planner: false,
                error: None,
            };
            // A move to a point becomes the moved shape, so the planner gets exactly
            // the true world's obstacle.
            let resolved = resolve(&truth, &e.action);
            match resolved.and_then(|u| u.apply(&mut truth).map(|_| u)) {
                Err(err) => applied.error = Some(err.to_string()),
                Ok(update) => {
                    applied.obstacle = truth.index_of(id).map(|i| truth.obstacles()[i].clone());
                    if known {
                        applied.known_to_planner = true;
                        let r = planner.apply_update(&update)?;
                        note(&mut log, t, format!("event {}", update.describe()), &r);
                    }
                }
            }
            log.events.push(applied);
        }
        // 2. Sensing: true-world obstacles the planner does not know yet.
        let unseen: Vec<Obstacle> =
            truth.obstacles().iter().filter(|o| planner.world().index_of(o.id).is_none()).cloned().collect();
        for o in unseen {
            if config.sensor.sees_in(vehicle, &pose, &o, &truth) {
                let update = WorldUpdate::Add(o.clone());
                let r = planner.apply_update(&update)?;
                note(&mut log, t, format!("sensor {}", update.describe()), &r);
                if let Some(h) = log.hidden.iter_mut().find(|h| h.obstacle.id == o.id && h.revealed_at.is_none()) {
                    h.revealed_at = Some(t);
                }
            }
        }
        if !truth.moving().is_empty() || goal.time.is_some() || goal.speed.is_some() {
            track(&truth, &config.sensor, vehicle, &pose, t, cycle, &mut tracks, &mut log.sightings);
            // The goal's window in the plan's clock, whose 0 is now (a window already
            // over leaves no valid plan: the drive is late).
            let window = goal.time.map(|[lo, hi]| [(lo - t).max(0.0), (hi - t).max(0.0)]);
            planner.set_traffic(speed, predictions(&truth, &tracks, t)?, window)?;
        }
        // 3. Ends.
        if let Some(m) = truth.moving().iter().find(|m| m.overlaps(&fp, &pose, t, 0.0)) {
            break 'run (
                SimStatus::Collision,
                format!(
                    "moving obstacle {} ran into the vehicle at ({:.2}, {:.2}) at t = {t:.2} s",
                    m.id, pose.x, pose.y
                ),
            );
        }
        if truth.collides(&fp, &pose) {
            break 'run (
                SimStatus::Collision,
                format!("an obstacle appeared on the vehicle at ({:.2}, {:.2}) at t = {t:.2} s", pose.x, pose.y),
            );
        }
        if scenario.problem.task.goal.contains(&pose) {
            break 'run (SimStatus::Reached, format!("goal reached at t = {t:.2} s"));
        }
        if stopped() {
            break 'run (SimStatus::Interrupted, format!("stopped on request at t = {t:.2} s"));
        }
        if t >= config.max_time_s - TIME_EPS {
            break 'run (
                SimStatus::Timeout,
                format!(
                    "time limit {} s reached {:.1} m from the goal",
                    config.max_time_s,
                    (pose.position() - scenario.problem.task.goal.position()).length()
                ),
            );
        }
        // 4. Plan for the cycle budget.
        let planned = planner.solve(&budget);
        if stopped() {
            break 'run (SimStatus::Interrupted, format!("stopped on request at t = {t:.2} s"));
        }
        log.cycles += 1;
        let plan = planner.best();
        if let Some(p) = &plan {
            if (log.cycles - 1).is_multiple_of(config.plan_every_cycles) {
                log.plans.push(SimPlan { time: t, points: thin(&p.positions(), config.plan_point_spacing_m) });
            }
        }
        // 5. Drive one cycle along the plan, up to a pose that would touch a known obstacle.
        let mut blocked: Option<String> = None;
        let mut course: Vec<(Pose, f64)> = Vec::new();
        match &plan {
            None => blocked = Some(format!("no valid plan (planner status: {})", planned.as_str())),
            Some(p) => {
                for (i, next) in p.poses.iter().enumerate().skip(1).take(steps_per_cycle) {
                    if planner.world().collides(&fp, next) {
                        blocked =
                            Some(format!("the next pose ({:.2}, {:.2}) would touch a known obstacle", next.x, next.y));
                        break;
                    }
                    course.push((*next, p.speeds.get(i).copied().unwrap_or(vehicle.speed)));
                }
            }
        }
        // With no step of a plan to take, a moving car cannot stand still at once: it
        // brakes as hard as it may along the path it is on (the plan it cannot follow, or
        // the rest of the last one it drove), and meets whatever is on that path.
        let mut braked_rest = None;
        if course.is_empty() && speed > 0.0 {
            let path = plan.as_ref().map_or(&last_path[..], |p| &p.poses[..]);
            let (steps, rest) = braking_course(path, speed, vehicle.max_brake, vehicle.dt, steps_per_cycle);
            course = steps;
            braked_rest = Some(rest);
        }
        let mut driven = 0usize;
        for &(next, next_speed) in &course {
            let hit = truth.moving().iter().find(|m| m.overlaps(&fp, &next, t + vehicle.dt, 0.0));
            if truth.collides(&fp, &next) || hit.is_some() {
                pose = next;
                t += vehicle.dt;
                log.trajectory.push(row(t, &pose));
                let what = match hit {
                    Some(m) => format!("moving obstacle {}", m.id),
                    None if braked_rest.is_some() => "an obstacle it could not stop before".into(),
                    None => "an obstacle the planner did not know".into(),
                };
                break 'run (
                    SimStatus::Collision,
                    format!("hit {what} at ({:.2}, {:.2}), t = {t:.2} s", next.x, next.y),
                );
            }
            log.distance_m += (next.position() - pose.position()).length();
            pose = next;
            speed = next_speed;
            t += vehicle.dt;
            driven += 1;
            log.trajectory.push(row(t, &pose));
            log.speeds.push([t, speed]);
            if scenario.problem.task.goal.contains(&pose) {
                break;
            }
        }
        match (braked_rest, &plan) {
            (Some(rest), _) => last_path = rest,
            (None, Some(p)) if driven > 0 => last_path = p.poses[driven..].to_vec(),
            _ => {}
        }
        if driven == 0 {
            // Standing still for the cycle.
            t += cycle;
            speed = 0.0;
            log.trajectory.push(row(t, &pose));
            log.speeds.push([t, speed]);
            log.stopped_cycles += 1;
            still += 1;
            let why = blocked.unwrap_or_else(|| "the plan ends here".into());
            if still >= config.stuck_cycles {
                break 'run (
                    SimStatus::Stopped,
                    format!("stopped at ({:.2}, {:.2}) for {still} cycles: {why}", pose.x, pose.y),
                );
            }
        } else {
            still = 0;
        }
        // 6. Re-root the planner at the vehicle.
        if driven > 0 && !scenario.problem.task.goal.contains(&pose) {
            let r = planner.set_start(pose)?;
            if r.method != ReplanMethod::StillValid {
                note(&mut log, t, r.cause.clone(), &r);
            }
        }
    };
    log.status = status;
    log.reason = reason;
    log.time_s = t;
    log.final_obstacles = truth.obstacles().to_vec();
    log.planner_progress =
        planner.progress().into_iter().filter(|(k, v)| !k.contains("time") && v.is_finite()).collect();
    Ok(log)
}

/// An emergency stop: up to `steps` steps of `dt` braking at `max_brake` from `speed`
/// along `path` (from its first pose; straight on past its end, as far as the stop
/// needs). Returns each step's pose and speed, and the rest of the path from the last
/// pose on.
fn braking_course(path: &[Pose], speed: f64, max_brake: f64, dt: f64, steps: usize) -> (Vec<(Pose, f64)>, Vec<Pose>) {
    let Some(&last) = path.last() else { return (Vec::new(), Vec::new()) };
    let reach = speed * speed / (2.0 * max_brake) + speed * dt;
    let mut line = path.to_vec();
    line.push(Pose::new(last.x + reach * last.theta.cos(), last.y + reach * last.theta.sin(), last.theta));
    let arc = ArcLength::new(&line);
    let (mut v, mut s) = (speed, 0.0);
    let mut course = Vec::new();
    for _ in 0..steps {
        if v <= 0.0 {
            break;
        }
        let next = (v - max_brake * dt).max(0.0);
        // Constant deceleration: a stop within the step covers v^2 / (2 b) only.
        s += if next > 0.0 { 0.5 * (v + next) * dt } else { v * v / (2.0 * max_brake) };
        v = next;
        course.push((arc.pose_at(s), v));
    }
    let here = arc.pose_at(s);
    let mut rest = vec![here];
    rest.extend_from_slice(&line[arc.segment_end(s)..]);
    (course, rest)
}

/// Sensing of the moving obstacles at time `t`: each one the sensor sees from `pose`
/// (not hidden behind the static obstacles of `truth`) is logged and its track
/// updated, with its velocity estimated from where it was one `cycle` before.
#[allow(clippy::too_many_arguments)]
fn track(
    truth: &World,
    sensor: &super::RangeSensor,
    vehicle: &crate::vehicle::Vehicle,
    pose: &Pose,
    t: f64,
    cycle: f64,
    tracks: &mut BTreeMap<u64, SimSighting>,
    sightings: &mut Vec<SimSighting>,
) {
    for m in truth.moving() {
        let (Some(now), Some(shape)) = (m.pose_at(t), m.shape_at(t)) else { continue };
        if !sensor.sees_in(vehicle, pose, &Obstacle { id: m.id, shape }, truth) {
            continue;
        }
        let velocity = match m.pose_at(t - cycle) {
            Some(before) => (now.position() - before.position()) / cycle,
            None => Vec2::ZERO,
        };
        let s =
            SimSighting { time: t, id: m.id.0, pose: [now.x, now.y, now.theta], velocity: [velocity.x, velocity.y] };
        sightings.push(s.clone());
        tracks.insert(m.id.0, s);
    }
}

/// The tracked moving obstacles predicted at constant velocity from their last
/// sighting, in a clock whose 0 is `t` (the plan's).
fn predictions(truth: &World, tracks: &BTreeMap<u64, SimSighting>, t: f64) -> Result<Vec<MovingObstacle>> {
    let mut out = Vec::with_capacity(tracks.len());
    for s in tracks.values() {
        let Some(m) = truth.moving().iter().find(|m| m.id.0 == s.id) else { continue };
        let age = t - s.time;
        let start = [s.pose[0] + s.velocity[0] * age, s.pose[1] + s.velocity[1] * age, s.pose[2]];
        out.push(MovingObstacle::new(
            s.id,
            m.shape.clone(),
            Trajectory::ConstantVelocity { start, velocity: s.velocity },
        )?);
    }
    Ok(out)
}

fn row(t: f64, p: &Pose) -> [f64; 4] {
    [t, p.x, p.y, p.theta]
}

fn action_name(u: &WorldUpdate) -> &'static str {
    match u {
        WorldUpdate::Add(_) => "add",
        WorldUpdate::Move { .. } => "move",
        WorldUpdate::Remove { .. } => "remove",
    }
}

/// `update` with a move to a point turned into the moved shape in `world`.
fn resolve(world: &World, update: &WorldUpdate) -> Result<WorldUpdate> {
    match update {
        WorldUpdate::Move { id, target: MoveTarget::To(p) } => {
            let i = world
                .index_of(*id)
                .ok_or_else(|| Error::argument("id", format!("no obstacle with id {id} to move")))?;
            let s = &world.obstacles()[i].shape;
            Ok(WorldUpdate::Move { id: *id, target: MoveTarget::Shape(s.translated(*p - s.center())) })
        }
        other => Ok(other.clone()),
    }
}

/// Points of `points` at least `spacing` apart (first and last kept).
fn thin(points: &[Vec2], spacing: f64) -> Vec<[f64; 2]> {
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut last: Option<Vec2> = None;
    for (i, p) in points.iter().enumerate() {
        let keep = i + 1 == points.len() || last.is_none_or(|l| (*p - l).length() >= spacing);
        if keep {
            out.push([p.x, p.y]);
            last = Some(*p);
        }
    }
    out
}
