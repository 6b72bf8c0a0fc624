//! The evaluated plan as one continuous motion, and the swept collision check on it.
//!
//! The evaluator joins consecutive poses by arcs (module docs of `evaluator`) and
//! measures clearance at poses `spacing` apart. Clearance at two poses alone does not
//! prove the footprint stays clear *between* them: a plan can graze a corner between
//! two samples (found by a property test at 0.108 m sampled clearance). This module
//! closes that gap with conservative advancement: moving the footprint along a
//! motion moves none of its points farther than `D = arc length + reach * |turn|`
//! (`reach` = farthest footprint point from the reference point), and clearance is
//! 1-Lipschitz in that displacement, so a stretch between two poses with clearances
//! `c_a`, `c_b` is clear when `c_a + c_b > D`; otherwise it is bisected. A stretch
//! that cannot be certified before its motion is shorter than [`CONTACT_RESOLUTION`]
//! is a contact.

use crate::geometry::{angle_diff, wrap_angle, Footprint, Pose, Vec2};
use crate::vehicle::drive_arc;
use crate::world::World;

/// A stretch of motion shorter than this (m of point displacement) that still cannot
/// be certified clear counts as touching: the plan passes within about half of it.
pub const CONTACT_RESOLUTION: f64 = 1e-3;

/// Clearance queries the sweep may add per resampled pose (plus a fixed 4096) before
/// it gives up and reports the plan as touching; reached only by plans that run
/// within a few millimetres of obstacles for most of their length.
pub const SWEEP_QUERIES_PER_SAMPLE: usize = 64;

/// One primitive of the continuous motion through a plan's poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Motion {
    /// `len` metres of constant curvature `kappa` from `start`; with `reverse` the
    /// vehicle drives backwards (its heading is `start.theta + pi`).
    Arc { start: Pose, kappa: f64, len: f64, reverse: bool },
    /// A turn on the spot at `at` from heading `from` by `by` radians (shortest way):
    /// a kink, or a pose whose heading disagrees with the arc arriving at it.
    Turn { at: Vec2, from: f64, by: f64 },
}

impl Motion {
    /// The parameter range is `0..=extent()`: metres for arcs, 0..1 for turns.
    pub fn extent(&self) -> f64 {
        match self {
            Motion::Arc { len, .. } => *len,
            Motion::Turn { .. } => 1.0,
        }
    }

    /// The vehicle's pose at parameter `u`.
    pub fn pose_at(&self, u: f64) -> Pose {
        match *self {
            // What `drive_arc` returns for no distance, without its trigonometry: the
            // evaluator samples the start of every arc of a plan whose steps are as
            // long as its spacing.
            Motion::Arc { start, kappa, .. } if u == 0.0 && start.theta.is_finite() && kappa.is_finite() => {
                Pose::new(start.x, start.y, self.heading_at(0.0))
            }
            Motion::Arc { start, kappa, reverse, .. } => {
                let mut p = drive_arc(&start, kappa, u);
                if reverse {
                    p.theta = wrap_angle(p.theta + std::f64::consts::PI);
                }
                p
            }
            Motion::Turn { at, from, by } => Pose::new(at.x, at.y, wrap_angle(from + by * u)),
        }
    }

    /// The vehicle's heading at parameter `u`: `pose_at(u).theta`, bit for bit.
    pub fn heading_at(&self, u: f64) -> f64 {
        match *self {
            Motion::Arc { start, kappa, reverse, .. } => {
                // As `drive_arc`: a straight arc keeps the heading as it is.
                let th = if kappa.abs() < 1e-9 { start.theta } else { wrap_angle(start.theta + kappa * u) };
                if reverse {
                    wrap_angle(th + std::f64::consts::PI)
                } else {
                    th
                }
            }
            Motion::Turn { from, by, .. } => wrap_angle(from + by * u),
        }
    }

    /// An upper bound on how far any point within `reach` of the reference point
    /// moves between parameters `u0` and `u1`.
    pub fn displacement(&self, u0: f64, u1: f64, reach: f64) -> f64 {
        let du = (u1 - u0).abs();
        match self {
            Motion::Arc { kappa, .. } => du * (1.0 + reach * kappa.abs()),
            Motion::Turn { by, .. } => du * reach * by.abs(),
        }
    }
}

/// The motion through `poses`: each pair joined as the evaluator resamples it (arc
/// leaving the first pose along its heading through the second; a reversing arc when
/// the chord points backwards; a turn on the spot and the straight chord for a kink),
/// with a turn on the spot wherever a pose's heading differs from the motion's.
pub fn motions(poses: &[Pose]) -> Vec<Motion> {
    use std::f64::consts::{FRAC_PI_4, PI};
    let mut out = Vec::with_capacity(poses.len() + 1);
    let Some(first) = poses.first() else {
        return out;
    };
    let mut heading = first.theta;
    let turn_to = |out: &mut Vec<Motion>, heading: &mut f64, at: Vec2, to: f64| {
        let by = angle_diff(to, *heading);
        if by.abs() > 1e-12 {
            out.push(Motion::Turn { at, from: *heading, by });
        }
        *heading = to;
    };
    for w in poses.windows(2) {
        let (a, b) = (w[0], w[1]);
        turn_to(&mut out, &mut heading, a.position(), a.theta);
        let chord = b.position() - a.position();
        let c = chord.length();
        if c < 1e-12 {
            continue;
        }
        let chord_heading = chord.y.atan2(chord.x);
        let reversing = angle_diff(chord_heading, a.theta).abs() > 3.0 * FRAC_PI_4;
        let frame = if reversing { Pose::new(a.x, a.y, wrap_angle(a.theta + PI)) } else { a };
        let alpha = angle_diff(chord_heading, frame.theta);
        let motion = if alpha.abs() < 1e-9 {
            Motion::Arc { start: frame, kappa: 0.0, len: c, reverse: reversing }
        } else if alpha.abs() > FRAC_PI_4 {
            turn_to(&mut out, &mut heading, a.position(), chord_heading);
            Motion::Arc { start: Pose::new(a.x, a.y, chord_heading), kappa: 0.0, len: c, reverse: false }
        } else {
            Motion::Arc { start: frame, kappa: 2.0 * alpha.sin() / c, len: c * alpha / alpha.sin(), reverse: reversing }
        };
        out.push(motion);
        if motion.extent().is_finite() {
            heading = motion.heading_at(motion.extent());
        }
    }
    let last = poses[poses.len() - 1];
    turn_to(&mut out, &mut heading, last.position(), last.theta);
    out
}

/// Where a pose lies on the motion: primitive index and parameter.
pub type MotionPoint = (usize, f64);

/// The lowest clearance the sweep finds between the resampled poses `samples`
/// (at `points` on `motions`, with clearances `clearances`), or `None` when every
/// stretch between consecutive samples is certified clear. A returned value is
/// <= 0: a measured collision, or (for an uncertifiable stretch) an upper bound on
/// the true minimum there, which is within [`CONTACT_RESOLUTION`] of touching; with
/// it the index of the sample that ends the stretch.
pub fn sweep_contact(
    world: &World,
    fp: &Footprint,
    cap: f64,
    motions: &[Motion],
    points: &[MotionPoint],
    clearances: &[f64],
) -> Option<(f64, usize)> {
    let reach = (fp.offset.abs() + 0.5 * fp.length).hypot(0.5 * fp.width);
    let mut queries_left = SWEEP_QUERIES_PER_SAMPLE * points.len() + 4096;
    let clearance = |k: usize, u: f64| world.clearance(fp, &motions[k].pose_at(u), cap);
    for i in 1..points.len().min(clearances.len()) {
        let ((k0, u0), (k1, u1)) = (points[i - 1], points[i]);
        let (c0, c1) = (clearances[i - 1], clearances[i]);
        if k1 < k0 || k1 >= motions.len() {
            continue; // not consecutive on the motion (cannot happen for resampled poses)
        }
        // The stretch from sample i-1 to sample i, as (primitive, from, to) pieces;
        // computed on the fly: this runs for every sample pair of every evaluation.
        let piece = |k: usize| (k, if k == k0 { u0 } else { 0.0 }, if k == k1 { u1 } else { motions[k].extent() });
        let total: f64 = (k0..=k1).map(piece).map(|(k, a, b)| motions[k].displacement(a, b, reach)).sum();
        if certified(c0, c1, total) {
            continue;
        }
        // Clearance at every primitive boundary inside the stretch, then each piece alone.
        let mut start_c = c0;
        for (k, a, b) in (k0..=k1).map(piece) {
            let end_c = if k == k1 {
                c1
            } else {
                if queries_left == 0 {
                    return Some((0.0, i));
                }
                queries_left -= 1;
                clearance(k, b)
            };
            if let Some(c) =
                bisect(&motions[k], (a, start_c), (b, end_c), reach, &mut queries_left, |u| clearance(k, u))
            {
                return Some((c, i));
            }
            start_c = end_c;
        }
    }
    None
}

/// Whether the clearances at both ends of a motion of displacement bound `d` prove
/// it clear; the tolerance covers the distance queries' rounding (as the evaluator's
/// lower bound on skipped input poses).
fn certified(ca: f64, cb: f64, d: f64) -> bool {
    ca > 0.0 && cb > 0.0 && ca + cb - d > 1e-4 + 1e-5 * (ca + cb)
}

/// Bisects one primitive between `(ua, ca)` and `(ub, cb)` until every part is
/// certified; `Some(c <= 0)` at the first contact.
fn bisect(
    motion: &Motion,
    a: (f64, f64),
    b: (f64, f64),
    reach: f64,
    queries_left: &mut usize,
    clearance: impl Fn(f64) -> f64,
) -> Option<f64> {
    let mut stack = vec![(a, b)];
    while let Some(((ua, ca), (ub, cb))) = stack.pop() {
        if ca <= 0.0 || cb <= 0.0 {
            return Some(ca.min(cb));
        }
        let d = motion.displacement(ua, ub, reach);
        if certified(ca, cb, d) {
            continue;
        }
        if d < CONTACT_RESOLUTION || *queries_left == 0 {
            return Some((0.5 * (ca + cb - d)).min(0.0));
        }
        *queries_left -= 1;
        let um = 0.5 * (ua + ub);
        let cm = clearance(um);
        // Later half first on the stack, so the earlier half is examined first.
        stack.push(((um, cm), (ub, cb)));
        stack.push(((ua, ca), (um, cm)));
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::vehicle::Vehicle;
    use crate::world::{Bounds, Obstacle};

    fn poses_on_arc(kappa: f64, step: f64, n: usize) -> Vec<Pose> {
        let mut p = Pose::new(10.0, 50.0, 0.3);
        let mut out = vec![p];
        for _ in 0..n {
            p = drive_arc(&p, kappa, step);
            out.push(p);
        }
        out
    }

    #[test]
    fn a_rollout_is_one_arc_per_pair_and_passes_through_every_pose() {
        let poses = poses_on_arc(0.1, 0.5, 20);
        let ms = motions(&poses);
        assert_eq!(ms.len(), 20, "no turns on the spot for a consistent rollout");
        for (m, w) in ms.iter().zip(poses.windows(2)) {
            let (s, e) = (m.pose_at(0.0), m.pose_at(m.extent()));
            assert!((s.position() - w[0].position()).length() < 1e-9 && angle_diff(s.theta, w[0].theta).abs() < 1e-9);
            assert!((e.position() - w[1].position()).length() < 1e-9 && angle_diff(e.theta, w[1].theta).abs() < 1e-9);
        }
    }

    #[test]
    fn kinks_and_heading_jumps_become_turns_on_the_spot() {
        // A right angle whose corner pose keeps the first leg's heading.
        let poses = [Pose::new(0.0, 0.0, 0.0), Pose::new(5.0, 0.0, 0.0), Pose::new(5.0, 5.0, 0.0)];
        let ms = motions(&poses);
        assert!(matches!(ms[0], Motion::Arc { kappa, .. } if kappa == 0.0));
        assert!(matches!(ms[1], Motion::Turn { by, .. } if (by - std::f64::consts::FRAC_PI_2).abs() < 1e-12));
        assert!(matches!(ms[2], Motion::Arc { .. }));
        // ... and a final turn back to the last pose's own heading.
        assert!(matches!(ms[3], Motion::Turn { by, .. } if (by + std::f64::consts::FRAC_PI_2).abs() < 1e-12));
        // Reversing keeps the vehicle's heading on the arc.
        let back = motions(&[Pose::new(5.0, 0.0, 0.0), Pose::new(0.0, 0.0, 0.0)]);
        assert!(matches!(back[..], [Motion::Arc { reverse: true, .. }]));
        assert!(angle_diff(back[0].pose_at(2.0).theta, 0.0).abs() < 1e-12);
    }

    #[test]
    fn displacement_bounds_every_footprint_point_motion() {
        let fp = Vehicle::paper_car().footprint();
        let reach = (fp.offset.abs() + 0.5 * fp.length).hypot(0.5 * fp.width);
        let corners = |p: &Pose| fp.corners(p);
        for m in [
            Motion::Arc { start: Pose::new(1.0, 2.0, 0.4), kappa: 0.25, len: 3.0, reverse: false },
            Motion::Arc { start: Pose::new(1.0, 2.0, 0.4), kappa: -0.2, len: 3.0, reverse: true },
            Motion::Turn { at: vec2(3.0, 1.0), from: 2.0, by: -2.5 },
        ] {
            for i in 0..20 {
                let (u0, u1) = (m.extent() * i as f64 / 20.0, m.extent() * (i as f64 + 0.7) / 20.0);
                let bound = m.displacement(u0, u1, reach);
                for (a, b) in corners(&m.pose_at(u0)).iter().zip(corners(&m.pose_at(u1)).iter()) {
                    assert!((*a - *b).length() <= bound + 1e-12);
                }
            }
        }
    }

    #[test]
    fn regression_grazing_a_corner_between_two_samples_is_a_contact() {
        // A thin post whose corner pokes 3 cm into the car's side between two poses
        // 2 m apart, while both poses have clearance: sampling alone misses it.
        let v = Vehicle::paper_car();
        let fp = v.footprint();
        let side = 50.0 + 0.5 * fp.width; // the car's left side at y = 51.25
        let post = Obstacle::new(
            0,
            Shape::Rectangle { center: [13.0 + fp.offset, side + 0.47], size: [0.1, 1.0], angle: 0.0 },
        );
        let world = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![post]).unwrap();
        let poses = [Pose::new(10.0, 50.0, 0.0), Pose::new(16.0, 50.0, 0.0)];
        let ms = motions(&poses);
        let points = [(0, 0.0), (0, 6.0)];
        let cs: Vec<f64> = points.iter().map(|&(k, u)| world.clearance(&fp, &ms[k].pose_at(u), 20.0)).collect();
        assert!(cs.iter().all(|&c| c > 0.0), "both ends are clear: {cs:?}");
        let (c, i) = sweep_contact(&world, &fp, 20.0, &ms, &points, &cs).expect("the sweep finds the contact");
        assert!(c <= 0.0);
        assert_eq!(i, 1, "the stretch ending at the second sample");
        // Moved 10 cm away from the side, the same motion is certified clear.
        let post =
            Obstacle::new(0, Shape::Rectangle { center: [13.0 + fp.offset, side + 0.6], size: [0.1, 1.0], angle: 0.0 });
        let world = World::new(Bounds::new(0.0, 0.0, 100.0, 100.0), vec![post]).unwrap();
        let cs: Vec<f64> = points.iter().map(|&(k, u)| world.clearance(&fp, &ms[k].pose_at(u), 20.0)).collect();
        assert_eq!(sweep_contact(&world, &fp, 20.0, &ms, &points, &cs), None);
    }
}
