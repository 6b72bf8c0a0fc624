//! Speed profiles: when the vehicle is where along a path. Within its speed,
//! acceleration and braking limits it slows, waits or speeds up so that it meets no
//! moving obstacle, and arrives in the goal's time window at a speed in its interval.
//!
//! A* in the path-time plane over states (time step, distance along the path,
//! speed), one step of the vehicle's `dt` per move, accelerations from full braking
//! to full throttle. The first goal state popped has the earliest arrival.
//!
//! Between two steps the check is kept exact by a margin: the footprint at a step is
//! kept `0.5 * dt * |v_ego - v_obstacle|` (their relative motion in half a step) plus
//! [`TURN_MARGIN`] away from each moving obstacle, so no contact can happen between
//! the checked instants either.

use crate::geometry::{angle_diff, vec2, Pose};
use crate::vehicle::Vehicle;
use crate::world::World;
use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashSet};

/// Room for the headings' change within half a step (m).
pub const TURN_MARGIN: f64 = 0.1;
/// Weight of the time-to-go bound in the search (weighted A*): it dives toward an
/// answer instead of first trying every slower profile; the arrival found is then
/// at most this factor later than the earliest.
pub const HEURISTIC_WEIGHT: f64 = 2.0;
/// Most states a profile search expands before it gives up, where the answer is
/// final (a plan's check, the best plan's re-timing).
pub const MAX_EXPANSIONS: usize = 20_000;
/// The same for one GA candidate among hundreds: a profile needing more is rarely
/// the only one, and a blocked path should not cost a generation.
pub const CANDIDATE_EXPANSIONS: usize = 4_000;
/// Expansions after which a search that has not found a profile asks the relaxed
/// reachability test ([`relaxed_blocked`]) whether any can exist, before going on:
/// a profile that exists is usually found sooner, a blocked path would otherwise
/// spend all [`MAX_EXPANSIONS`] to find out.
pub const RELAXED_CHECK_AFTER: usize = 300;

/// The goal's timing: arrival time window and speed interval, each optional.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GoalTiming {
    /// Earliest and latest arrival (s after the start).
    pub time: Option<[f64; 2]>,
    /// Slowest and fastest arrival speed (m/s).
    pub speed: Option<[f64; 2]>,
}

/// A path in time: one pose per step of `dt` (a waiting vehicle repeats its pose).
#[derive(Clone, Debug, PartialEq)]
pub struct TimedPath {
    pub poses: Vec<Pose>,
    pub times: Vec<f64>,
    pub speeds: Vec<f64>,
}

/// What a profile search found.
#[derive(Clone, Debug, PartialEq)]
pub enum ProfileOutcome {
    Timed(TimedPath),
    /// No profile within the limits: how far the best attempt got, and when.
    Blocked {
        at: Pose,
        time: f64,
    },
}

/// Distances along a polyline of poses, and the pose at any distance.
pub(crate) struct ArcLength<'a> {
    poses: &'a [Pose],
    s: Vec<f64>,
}

impl<'a> ArcLength<'a> {
    pub(crate) fn new(poses: &'a [Pose]) -> Self {
        let mut s = Vec::with_capacity(poses.len());
        let mut total = 0.0;
        for (i, p) in poses.iter().enumerate() {
            if i > 0 {
                total += (p.position() - poses[i - 1].position()).length();
            }
            s.push(total);
        }
        ArcLength { poses, s }
    }

    pub(crate) fn length(&self) -> f64 {
        self.s.last().copied().unwrap_or(0.0)
    }

    /// The index `j >= 1` of the pose that ends the segment holding distance `d`.
    pub(crate) fn segment_end(&self, d: f64) -> usize {
        self.s.partition_point(|&x| x < d).clamp(1, self.poses.len() - 1)
    }

    /// For each pose, the largest curvature `|heading change| / length` of the path's
    /// segments within `reach` metres of it: a bound on the curvature of any chord of
    /// up to `reach` metres on either side (the steering a trajectory exporter reads
    /// from the steps around a state).
    fn curvature_near(&self, reach: f64) -> Vec<f64> {
        let n = self.poses.len();
        // Segment i runs from pose i - 1 to pose i (segment 0 is empty).
        let kappa: Vec<f64> = (0..n)
            .map(|i| {
                let len = if i == 0 { 0.0 } else { self.s[i] - self.s[i - 1] };
                if len > 1e-12 {
                    angle_diff(self.poses[i].theta, self.poses[i - 1].theta).abs() / len
                } else {
                    0.0
                }
            })
            .collect();
        // A sliding window maximum: the segments overlapping [s_j - reach, s_j + reach]
        // move forward with j, so a deque of decreasing curvatures holds the answer.
        let mut near = Vec::with_capacity(n);
        let mut window = std::collections::VecDeque::new();
        let mut next = 1;
        for j in 0..n {
            while next < n && self.s[next - 1] < self.s[j] + reach {
                while window.back().is_some_and(|&b: &usize| kappa[b] <= kappa[next]) {
                    window.pop_back();
                }
                window.push_back(next);
                next += 1;
            }
            while window.front().is_some_and(|&f| self.s[f] <= self.s[j] - reach) {
                window.pop_front();
            }
            near.push(window.front().map_or(0.0, |&f| kappa[f]));
        }
        near
    }

    pub(crate) fn pose_at(&self, d: f64) -> Pose {
        if self.poses.len() < 2 {
            return self.poses[0];
        }
        let j = self.segment_end(d);
        let (a, b) = (self.poses[j - 1], self.poses[j]);
        let span = self.s[j] - self.s[j - 1];
        let u = if span > 0.0 { ((d - self.s[j - 1]) / span).clamp(0.0, 1.0) } else { 1.0 };
        // Not wrapped: the headings stay continuous with the path's (a start heading of
        // 2 pi stays 2 pi, as CommonRoad compares it).
        Pose::new(a.x + u * (b.x - a.x), a.y + u * (b.y - a.y), a.theta + u * angle_diff(b.theta, a.theta))
    }
}

#[derive(Clone, Copy)]
struct Node {
    k: u32,
    s: f64,
    v: f64,
    parent: u32,
}

#[derive(PartialEq)]
struct Open {
    f: f64,
    k: u32,
    v: f64,
    node: u32,
}

impl Eq for Open {}

impl Ord for Open {
    fn cmp(&self, other: &Self) -> Ordering {
        // Smallest f first; among equals (a goal window not open yet) the deeper, then
        // the slower state: it has spent more of the time it must spend.
        other.f.total_cmp(&self.f).then(self.k.cmp(&other.k)).then(other.v.total_cmp(&self.v))
    }
}

impl PartialOrd for Open {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

/// Shortest time to drive `d` metres from speed `v` with acceleration `a` up to
/// `v_max` (a lower bound on any profile's time to go).
fn time_to_go(d: f64, v: f64, v_max: f64, a: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    let t_up = (v_max - v).max(0.0) / a;
    let d_up = (v + v_max) * 0.5 * t_up;
    if d_up >= d {
        // Reaches d while still accelerating: d = v t + a t^2 / 2.
        return (-v + (v * v + 2.0 * a * d).sqrt()) / a;
    }
    t_up + (d - d_up) / v_max
}

/// The earliest-arriving speed profile along `poses` from `start_speed`, meeting
/// `goal`, for `vehicle` among `world`'s moving obstacles; no later than `horizon`
/// seconds; `Blocked` also after `max_expansions` search states.
pub fn speed_profile(
    world: &World,
    vehicle: &Vehicle,
    poses: &[Pose],
    start_speed: f64,
    goal: &GoalTiming,
    horizon: f64,
    max_expansions: usize,
) -> ProfileOutcome {
    let Some(&first) = poses.first() else {
        return ProfileOutcome::Blocked { at: Pose::new(0.0, 0.0, 0.0), time: 0.0 };
    };
    if poses.len() == 1 {
        return ProfileOutcome::Timed(TimedPath { poses: vec![first], times: vec![0.0], speeds: vec![start_speed] });
    }
    let arc = ArcLength::new(poses);
    let total = arc.length();
    let fp = vehicle.footprint();
    let dt = vehicle.dt;
    let v_max = vehicle.top_speed().max(start_speed);
    let (a_max, b_max) = (vehicle.max_accel, vehicle.max_brake);
    let [t_lo, t_hi] = goal.time.unwrap_or([0.0, f64::INFINITY]);
    let [v_lo, v_hi] = goal.speed.unwrap_or([0.0, f64::INFINITY]);
    let last_step = (horizon.min(t_hi) / dt).floor().clamp(0.0, u32::MAX as f64 / 2.0) as u32;
    let accels = [a_max, 0.5 * a_max, 0.0, -0.5 * b_max, -b_max];
    // Buckets of the closed set: half a step's travel at full speed, half a step's
    // speed change at full throttle.
    let ds = (0.5 * v_max * dt).max(1e-3);
    let dv = (0.5 * a_max * dt).max(1e-3);

    if let Some(at) = first_parked_on(world, &arc, &fp, ds) {
        return ProfileOutcome::Blocked { at, time: 0.0 };
    }

    let heading = |p: &Pose| vec2(p.theta.cos(), p.theta.sin());
    let free = |s: f64, v: f64, k: u32| -> bool {
        let t = k as f64 * dt;
        let pose = arc.pose_at(s);
        let ego_velocity = heading(&pose) * v;
        world.moving().iter().all(|m| {
            let margin = 0.5 * dt * (ego_velocity - m.velocity_at(t)).length() + TURN_MARGIN;
            !m.overlaps(&fp, &pose, t, margin)
        })
    };
    // The friction circle: a state may drive no faster than the lateral-acceleration
    // limit allows on the path's curvature about it (one step at top speed each way).
    let curvature = vehicle.max_lateral_accel.map(|_| arc.curvature_near(v_max * dt + 1e-9));
    let grips = |s: f64, v: f64| -> bool {
        match (vehicle.max_lateral_accel, &curvature) {
            (Some(limit), Some(near)) => {
                let j = arc.segment_end(s);
                v * v * near[j - 1].max(near[j]) <= limit * (1.0 + 1e-9)
            }
            _ => true,
        }
    };
    let is_goal =
        |n: &Node| n.s >= total - 1e-9 && n.v >= v_lo - 1e-9 && n.v <= v_hi + 1e-9 && n.k as f64 * dt >= t_lo - 1e-9;

    let mut nodes = vec![Node { k: 0, s: 0.0, v: start_speed, parent: u32::MAX }];
    let mut open = BinaryHeap::new();
    let mut closed = HashSet::new();
    let f_of = |n: &Node| (n.k as f64 * dt + HEURISTIC_WEIGHT * time_to_go(total - n.s, n.v, v_max, a_max)).max(t_lo);
    open.push(Open { f: f_of(&nodes[0]), k: 0, v: start_speed, node: 0 });
    let mut farthest = 0u32;
    let mut expansions = 0;
    while let Some(Open { node, .. }) = open.pop() {
        let n = nodes[node as usize];
        if is_goal(&n) {
            return ProfileOutcome::Timed(timed_path(&arc, &nodes, node, dt));
        }
        if !closed.insert((n.k, (n.s / ds) as i64, (n.v / dv) as i64)) {
            continue;
        }
        expansions += 1;
        if expansions == RELAXED_CHECK_AFTER {
            if let Some(at) = relaxed_blocked(world, &arc, &fp, dt, v_max, last_step) {
                return ProfileOutcome::Blocked { at, time: 0.0 };
            }
        }
        if expansions > max_expansions || n.k >= last_step {
            continue;
        }
        if n.s > nodes[farthest as usize].s {
            farthest = node;
        }
        for a in accels {
            let mut v = (n.v + a * dt).clamp(0.0, v_max);
            // Constant acceleration over the step (a stop brakes just enough to reach 0
            // at its end, within the braking limit): the distance is the trapezoid.
            let mut s = n.s + 0.5 * (n.v + v) * dt;
            if s > total {
                // Past the end: the acceleration that ends the step at the end exactly,
                // if the limits allow it.
                let landing = 2.0 * (total - n.s - n.v * dt) / (dt * dt);
                v = n.v + landing * dt;
                if !(landing >= -b_max - 1e-9 && landing <= a_max + 1e-9 && (0.0..=v_max + 1e-9).contains(&v)) {
                    continue;
                }
                s = total;
            }
            // The path ends at the goal: a state there must meet the goal's timing (a
            // car that would arrive too early has to slow down before, not stand at the
            // end with speed).
            let arrives = s >= total - 1e-9;
            let on_time = (n.k + 1) as f64 * dt >= t_lo - 1e-9;
            if arrives && !(on_time && v >= v_lo - 1e-9 && v <= v_hi + 1e-9) {
                continue;
            }
            // Too fast to brake to the goal's top speed by the end: no answer beyond.
            if v > v_hi && (v * v - v_hi * v_hi) / (2.0 * b_max) > total - s + 1e-9 {
                continue;
            }
            if !grips(s, v) || !free(s, v, n.k + 1) {
                continue;
            }
            let child = Node { k: n.k + 1, s, v, parent: node };
            nodes.push(child);
            open.push(Open { f: f_of(&child), k: child.k, v, node: (nodes.len() - 1) as u32 });
        }
    }
    let best = nodes[farthest as usize];
    ProfileOutcome::Blocked { at: arc.pose_at(best.s), time: best.k as f64 * dt }
}

/// The pose just short of the first place along `arc` (sampled every `ds`) where a
/// car parked for ever stands in the way: no profile passes it, so the search need
/// not try them all to find out. `None` when no parked car is on the path.
fn first_parked_on(world: &World, arc: &ArcLength<'_>, fp: &crate::geometry::Footprint, ds: f64) -> Option<Pose> {
    let parked: Vec<_> = world.moving().iter().filter(|m| m.trajectory.parked_for_ever()).collect();
    if parked.is_empty() {
        return None;
    }
    let n = (arc.length() / ds).ceil() as usize;
    (0..=n).map(|i| (i as f64 * ds).min(arc.length())).find_map(|s| {
        let pose = arc.pose_at(s);
        parked.iter().any(|m| m.overlaps(fp, &pose, 0.0, TURN_MARGIN)).then(|| arc.pose_at((s - ds).max(0.0)))
    })
}

/// Reachability in the path-time plane with the limits relaxed: any speed from 0 to
/// `v_max` at any moment (no acceleration limit), distances in buckets of half a step's
/// travel at top speed, a bucket blocked at a step only if a moving obstacle overlaps
/// the footprint at its start by more than twice its length (so anywhere in it, also
/// where the path turns the footprint's far corners by up to twice as much).
/// Every state the search can reach lies in a reachable bucket, so when no bucket is
/// reachable at some step before the path's end is, no profile exists: the pose
/// where the relaxed car got farthest is returned. `None` says nothing (a profile may
/// or may not exist).
fn relaxed_blocked(
    world: &World,
    arc: &ArcLength<'_>,
    fp: &crate::geometry::Footprint,
    dt: f64,
    v_max: f64,
    last_step: u32,
) -> Option<Pose> {
    let total = arc.length();
    let ds = (0.5 * v_max * dt).max(1e-3);
    let n = (total / ds).ceil() as usize + 1;
    // Buckets one step can advance, rounded up: the relaxation must over-reach.
    let advance = (v_max * dt / ds).ceil() as usize + 1;
    let blocked = |b: usize, k: u32| {
        let pose = arc.pose_at((b as f64 * ds).min(total));
        let t = k as f64 * dt;
        world.moving().iter().any(|m| m.separation(fp, &pose, t, 0.0).is_some_and(|(d, _)| d < -2.0 * ds))
    };
    let mut reach = vec![false; n];
    reach[0] = true;
    let mut farthest = 0usize;
    for k in 1..=last_step {
        let mut next = vec![false; n];
        let mut last_reached: Option<usize> = None;
        let top = (farthest + advance).min(n - 1);
        let mut any = false;
        for b in 0..=top {
            if reach[b] {
                last_reached = Some(b);
            }
            if last_reached.is_some_and(|r| b - r <= advance) && !blocked(b, k) {
                next[b] = true;
                any = true;
                farthest = farthest.max(b);
            }
        }
        if !any {
            return Some(arc.pose_at((farthest as f64 * ds).min(total)));
        }
        if next[n - 1] {
            return None;
        }
        reach = next;
    }
    None
}

fn timed_path(arc: &ArcLength<'_>, nodes: &[Node], goal: u32, dt: f64) -> TimedPath {
    let mut chain = Vec::new();
    let mut i = goal;
    while i != u32::MAX {
        chain.push(nodes[i as usize]);
        i = nodes[i as usize].parent;
    }
    chain.reverse();
    TimedPath {
        poses: chain.iter().map(|n| arc.pose_at(n.s)).collect(),
        times: chain.iter().map(|n| n.k as f64 * dt).collect(),
        speeds: chain.iter().map(|n| n.v).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use crate::world::{Bounds, MovingObstacle, Trajectory};

    fn straight(len: f64) -> Vec<Pose> {
        (0..=(len * 2.0) as usize).map(|i| Pose::new(10.0 + 0.5 * i as f64, 50.0, 0.0)).collect()
    }

    fn world(moving: Vec<MovingObstacle>) -> World {
        let mut w = World::new(Bounds::new(0.0, 0.0, 200.0, 100.0), vec![]).unwrap();
        w.set_moving(moving).unwrap();
        w
    }

    fn car(id: u64, trajectory: Trajectory) -> MovingObstacle {
        MovingObstacle::new(id, Shape::Rectangle { center: [0.0, 0.0], size: [4.5, 2.0], angle: 0.0 }, trajectory)
            .unwrap()
    }

    fn timed(o: ProfileOutcome) -> TimedPath {
        match o {
            ProfileOutcome::Timed(t) => t,
            other => panic!("{other:?}"),
        }
    }

    /// Every step of `path` keeps the footprint off every moving obstacle.
    fn clear_of(w: &World, v: &Vehicle, path: &TimedPath) -> bool {
        path.poses.iter().zip(&path.times).all(|(p, &t)| !w.moving_collides(&v.footprint(), p, t, 0.0))
    }

    #[test]
    fn without_traffic_the_car_cruises_at_its_speed() {
        let v = Vehicle::paper_car();
        let p = timed(speed_profile(
            &world(vec![]),
            &v,
            &straight(50.0),
            v.speed,
            &GoalTiming::default(),
            60.0,
            MAX_EXPANSIONS,
        ));
        let arrival = *p.times.last().unwrap();
        assert!((arrival - 10.0).abs() <= v.dt + 1e-9, "50 m at 5 m/s: {arrival}");
        assert!(p.speeds.iter().all(|&s| (s - v.speed).abs() < 1e-9));
    }

    #[test]
    fn a_car_crossing_the_path_is_waited_for_or_passed_behind() {
        let v = Vehicle::paper_car();
        // Crosses x = 40 from below at 5 m/s, there at t = 6 s: the car would be at x = 40 then.
        let crossing = car(
            7,
            Trajectory::ConstantVelocity { start: [40.0, 20.0, std::f64::consts::FRAC_PI_2], velocity: [0.0, 5.0] },
        );
        let w = world(vec![crossing]);
        let path = timed(speed_profile(&w, &v, &straight(60.0), v.speed, &GoalTiming::default(), 60.0, MAX_EXPANSIONS));
        assert!(clear_of(&w, &v, &path));
        assert!(*path.times.last().unwrap() > 12.0 + 1e-9, "it yields: later than the free 12 s");
        // Where the crossing car is at x = 40 (t = 6 s) our car is not yet there.
        let at_6 = path.times.iter().position(|&t| t >= 6.0).unwrap();
        assert!(path.poses[at_6].x + 4.0 < 40.0 - 1.0, "x = {} at 6 s", path.poses[at_6].x);
    }

    /// 60 m straight, a left arc of radius 50 m through 90 degrees, 60 m straight;
    /// poses every 0.5 m. Returns the poses and the arc's distance interval.
    fn straight_arc_straight() -> (Vec<Pose>, [f64; 2]) {
        let (r, ds) = (50.0, 0.5);
        let mut poses: Vec<Pose> = (0..=120).map(|i| Pose::new(10.0 + ds * i as f64, 10.0, 0.0)).collect();
        let arc_len = r * std::f64::consts::FRAC_PI_2;
        let steps = (arc_len / ds).round() as usize;
        for i in 1..=steps {
            let phi = std::f64::consts::FRAC_PI_2 * i as f64 / steps as f64;
            poses.push(Pose::new(70.0 + r * phi.sin(), 10.0 + r * (1.0 - phi.cos()), phi));
        }
        for i in 1..=120 {
            poses.push(Pose::new(120.0, 60.0 + ds * i as f64, std::f64::consts::FRAC_PI_2));
        }
        (poses, [60.0, 60.0 + arc_len])
    }

    #[test]
    fn a_profile_faster_than_the_cruise_slows_for_a_curve_within_the_lateral_limit() {
        let (path, [arc_from, arc_to]) = straight_arc_straight();
        let w = World::new(Bounds::new(0.0, 0.0, 200.0, 200.0), vec![]).unwrap();
        let limit = 2.0;
        let quick = Vehicle { speed: 8.0, max_speed: Some(16.0), ..Vehicle::paper_car() };
        // Arrive well before the 8 m/s cruise would (24.6 s): the straights must be driven fast.
        let goal = GoalTiming { time: Some([0.0, 20.0]), speed: None };
        let curvature = 1.0 / 50.0;
        let peak_on_arc = |v: &Vehicle| -> f64 {
            let p = timed(speed_profile(&w, v, &path, v.speed, &goal, 60.0, MAX_EXPANSIONS));
            let arc = ArcLength::new(&path);
            // Distance along the path of each timed pose: the poses are on the path, so
            // the nearest path pose gives it to within half a pose spacing.
            p.poses
                .iter()
                .zip(&p.speeds)
                .filter_map(|(q, &v)| {
                    let (j, _) = path
                        .iter()
                        .enumerate()
                        .map(|(j, r)| (j, (r.x - q.x).hypot(r.y - q.y)))
                        .min_by(|a, b| a.1.total_cmp(&b.1))
                        .unwrap();
                    (arc.s[j] > arc_from + 1.0 && arc.s[j] < arc_to - 1.0).then_some(v)
                })
                .fold(0.0, f64::max)
        };
        // Without the limit the profile takes the curve at speed (the test can fail).
        let unlimited = peak_on_arc(&quick);
        assert!(unlimited * unlimited * curvature > 1.2 * limit, "{unlimited} m/s on the arc");
        let gripping = Vehicle { max_lateral_accel: Some(limit), ..quick.clone() };
        let p = timed(speed_profile(&w, &gripping, &path, gripping.speed, &goal, 60.0, MAX_EXPANSIONS));
        assert!(*p.times.last().unwrap() <= 20.0 + 1e-9);
        assert!(p.speeds.iter().any(|&v| v > 12.0), "it still speeds up on the straights");
        let on_arc = peak_on_arc(&gripping);
        assert!(on_arc * on_arc * curvature <= limit * (1.0 + 1e-6), "{on_arc} m/s on the arc");
    }

    #[test]
    fn the_curvature_near_a_pose_is_the_largest_of_the_segments_within_reach() {
        let (path, _) = straight_arc_straight();
        let arc = ArcLength::new(&path);
        for reach in [0.3, 1.0, 7.7] {
            let near = arc.curvature_near(reach);
            for (j, got) in near.iter().enumerate() {
                // Brute force over every segment overlapping [s_j - reach, s_j + reach].
                let want = (1..path.len())
                    .filter(|&i| arc.s[i] > arc.s[j] - reach && arc.s[i - 1] < arc.s[j] + reach)
                    .map(|i| angle_diff(path[i].theta, path[i - 1].theta).abs() / (arc.s[i] - arc.s[i - 1]))
                    .fold(0.0, f64::max);
                assert_eq!(got.to_bits(), want.to_bits(), "pose {j}, reach {reach}");
            }
        }
    }

    #[test]
    fn a_slower_lead_car_is_followed_not_rear_ended() {
        let v = Vehicle::paper_car();
        // 8 m ahead at 3 m/s, for 60 s.
        let lead = car(3, Trajectory::ConstantVelocity { start: [22.0, 50.0, 0.0], velocity: [3.0, 0.0] });
        let w = world(vec![lead]);
        let path = timed(speed_profile(&w, &v, &straight(40.0), v.speed, &GoalTiming::default(), 60.0, MAX_EXPANSIONS));
        assert!(clear_of(&w, &v, &path));
        let arrival = *path.times.last().unwrap();
        assert!(arrival > 40.0 / 5.0 + 2.0, "it cannot pass the lead car on one lane: {arrival}");
        assert!(path.speeds.iter().all(|&s| s <= v.speed + 1e-9));
    }

    #[test]
    fn the_goal_window_and_speed_are_met() {
        let v = Vehicle::paper_car();
        let goal = GoalTiming { time: Some([15.0, 16.0]), speed: Some([0.0, 1.0]) };
        let path = timed(speed_profile(&world(vec![]), &v, &straight(50.0), v.speed, &goal, 60.0, MAX_EXPANSIONS));
        let (t, s) = (*path.times.last().unwrap(), *path.speeds.last().unwrap());
        assert!((15.0 - 1e-9..=16.0 + 1e-9).contains(&t), "arrives at {t}");
        assert!(s <= 1.0 + 1e-9, "arrives at {s} m/s");
        for w in path.speeds.windows(2) {
            let a = (w[1] - w[0]) / v.dt;
            assert!(a <= v.max_accel + 1e-9 && a >= -v.max_brake - 1e-9, "{a} m/s^2");
        }
    }

    #[test]
    fn regression_an_early_car_slows_down_before_the_goal_instead_of_standing_there_at_speed() {
        let v = Vehicle::paper_car();
        // Cruising would arrive at 10 s; the window opens at 14 s and any speed will do.
        let goal = GoalTiming { time: Some([14.0, 15.0]), speed: None };
        let path = timed(speed_profile(&world(vec![]), &v, &straight(50.0), v.speed, &goal, 60.0, MAX_EXPANSIONS));
        // Each step's travel is its trapezoid: never a speed with no motion.
        for k in 1..path.poses.len() {
            let moved = (path.poses[k].position() - path.poses[k - 1].position()).length();
            let trapezoid = 0.5 * (path.speeds[k] + path.speeds[k - 1]) * v.dt;
            assert!((moved - trapezoid).abs() < 1e-6, "step {k}: moved {moved}, speeds say {trapezoid}");
        }
        assert!(*path.times.last().unwrap() >= 14.0 - 1e-9);
    }

    #[test]
    fn an_oncoming_car_on_a_one_lane_path_blocks_it_without_the_whole_search() {
        let v = Vehicle::paper_car();
        // Comes at us along our line at 6 m/s; there is nowhere to wait.
        let oncoming =
            car(2, Trajectory::ConstantVelocity { start: [80.0, 50.0, std::f64::consts::PI], velocity: [-6.0, 0.0] });
        let w = world(vec![oncoming]);
        let path = straight(60.0);
        let arc = ArcLength::new(&path);
        let at = relaxed_blocked(&w, &arc, &v.footprint(), v.dt, v.speed, 300).expect("blocked");
        assert!(at.x < 60.0, "caught at x = {}", at.x);
        let o = speed_profile(&w, &v, &path, v.speed, &GoalTiming::default(), 30.0, MAX_EXPANSIONS);
        assert!(matches!(o, ProfileOutcome::Blocked { .. }), "{o:?}");
        // Where a profile exists the relaxation never says blocked.
        let crossing = car(
            7,
            Trajectory::ConstantVelocity { start: [40.0, 20.0, std::f64::consts::FRAC_PI_2], velocity: [0.0, 5.0] },
        );
        let w = world(vec![crossing]);
        assert_eq!(relaxed_blocked(&w, &arc, &v.footprint(), v.dt, v.speed, 300), None);
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(48))]
        /// The relaxation only rules out what the search cannot do: wherever the search
        /// finds a profile, it never says blocked.
        #[test]
        fn the_relaxed_test_never_blocks_a_path_the_search_can_time(
            x in 15.0..65.0f64, y in 0.0..100.0f64, heading in -3.2..3.2f64, speed in 0.0..8.0f64,
        ) {
            let v = Vehicle::paper_car();
            let m = car(5, Trajectory::ConstantVelocity {
                start: [x, y, heading],
                velocity: [speed * heading.cos(), speed * heading.sin()],
            });
            let w = world(vec![m]);
            let path = straight(60.0);
            let found = speed_profile(&w, &v, &path, v.speed, &GoalTiming::default(), 40.0, MAX_EXPANSIONS);
            if matches!(found, ProfileOutcome::Timed(_)) {
                let arc = ArcLength::new(&path);
                proptest::prop_assert_eq!(relaxed_blocked(&w, &arc, &v.footprint(), v.dt, v.speed, 400), None);
            }
        }
    }

    #[test]
    fn a_car_parked_on_the_path_for_ever_blocks_it_where_it_stands() {
        let v = Vehicle::paper_car();
        let parked = car(1, Trajectory::ConstantVelocity { start: [40.0, 50.0, 0.0], velocity: [0.0, 0.0] });
        let o = speed_profile(
            &world(vec![parked]),
            &v,
            &straight(60.0),
            v.speed,
            &GoalTiming::default(),
            30.0,
            MAX_EXPANSIONS,
        );
        let ProfileOutcome::Blocked { at, .. } = o else { panic!("{o:?}") };
        assert!(at.x < 40.0 && at.x > 25.0, "stopped before it at x = {}", at.x);
    }
}
