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
    /// vehicle drives backwards (its heading is `start.theta + pi`). `heading` is the
    /// unit vector of `start.theta` (within a few ulp), kept so that sampling the arc
    /// needs no trigonometry of the start heading.
    Arc { start: Pose, kappa: f64, len: f64, reverse: bool, heading: Vec2 },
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

    /// The vehicle's pose at parameter `u`: on an arc, the start plus [`arc_offset`]
    /// (the exact arc of `vehicle::drive_arc` in closed form from the start's heading
    /// vector, within a few ulp of `u`, without `drive_arc`'s two `sin`/`cos` pairs),
    /// with the heading of [`Motion::heading_at`].
    pub fn pose_at(&self, u: f64) -> Pose {
        match *self {
            Motion::Arc { start, kappa, heading, .. } => {
                let d = arc_offset(heading, kappa, u);
                Pose::new(start.x + d.x, start.y + d.y, self.heading_at(u))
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

/// Below this turning angle (rad) the arc functions use their Taylor series; above,
/// the library's `sin`/`cos`. At 0.25 rad the first dropped terms are below 1e-17
/// relative (`phi^12 / 13!` and `phi^13 / 14!`).
pub(crate) const ARC_SERIES_MAX_TURN: f64 = 0.25;

/// Displacement after `u` metres along an arc of curvature `kappa` that leaves along
/// the unit vector `heading`: `u (S h + C h_perp)` with `S = sin(phi) / phi` and
/// `C = (1 - cos(phi)) / phi`, `phi = kappa u` (the same arc as `vehicle::drive_arc`,
/// whose `(sin(th + phi) - sin(th)) / kappa` form loses digits to cancellation when
/// `phi` is small). Straight (`u h`) below `|kappa| = 1e-9`, as `drive_arc`.
/// Error: a few ulp of `u` plus `u` times the error of `heading`
/// (test `tests::arc_offset_is_the_exact_arc`).
#[inline]
pub fn arc_offset(heading: Vec2, kappa: f64, u: f64) -> Vec2 {
    if kappa.abs() < 1e-9 {
        return u * heading;
    }
    let (s, c) = turn_factors(kappa * u);
    u * (s * heading + c * heading.perp())
}

/// `(sin(phi) / phi, (1 - cos(phi)) / phi)` (`(1, 0)` at 0): by their Taylor series
/// up to [`ARC_SERIES_MAX_TURN`], else by `sin_cos`.
#[inline]
pub(crate) fn turn_factors(phi: f64) -> (f64, f64) {
    // Coefficients of sin(phi) / phi and (1 - cos(phi)) / phi in phi^2: 1 / (2n + 1)!
    // and 1 / (2n + 2)! with alternating signs (multiplications, not divisions).
    const S: [f64; 5] = [-1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0, -1.0 / 39916800.0];
    const C: [f64; 6] = [0.5, -1.0 / 24.0, 1.0 / 720.0, -1.0 / 40320.0, 1.0 / 3628800.0, -1.0 / 479001600.0];
    if phi.abs() <= 1e-4 {
        // The next terms are below 1e-18 relative here: a sample a rounding error
        // past an arc's start (the evaluator's on a rollout) costs little.
        let p2 = phi * phi;
        (1.0 + p2 * S[0], phi * (C[0] + p2 * C[1]))
    } else if phi.abs() <= ARC_SERIES_MAX_TURN {
        let p2 = phi * phi;
        let s = 1.0 + p2 * (S[0] + p2 * (S[1] + p2 * (S[2] + p2 * (S[3] + p2 * S[4]))));
        let c = phi * (C[0] + p2 * (C[1] + p2 * (C[2] + p2 * (C[3] + p2 * (C[4] + p2 * C[5])))));
        (s, c)
    } else {
        let (sin, cos) = phi.sin_cos();
        (sin / phi, (1.0 - cos) / phi)
    }
}

/// Poses in a row whose heading vectors [`motions`] takes by rotating the previous
/// pose's vector by the heading change (when it is at most [`ARC_SERIES_MAX_TURN`])
/// before it takes `sin`/`cos` of a heading again. Each rotation adds a few ulp of
/// error, so the vectors stay within [`HEADING_DRIFT`] of the exact ones.
pub const HEADING_RESYNC: usize = 16;

/// Largest distance between a heading vector [`motions`] gives an arc and the exact
/// `(cos, sin)` of its start heading (test `tests::motions_are_the_angle_form_within_rounding`).
pub const HEADING_DRIFT: f64 = 5e-14;

/// `asin(s) / s`, the arc length over the chord's sine for a chord at angle
/// `asin(s)` to the heading: by its series `sum (2n)! / (4^n n!^2 (2n + 1)) s^2n` for
/// `|s| <= 0.125` (first dropped term below 5e-17), else by `asin`.
#[inline]
pub(crate) fn asin_over(s: f64) -> f64 {
    if s.abs() > 0.125 {
        return s.asin() / s;
    }
    // a_n = (2n)! / (4^n n!^2 (2n + 1)) for n = 1..=7.
    const A: [f64; 7] =
        [1.0 / 6.0, 3.0 / 40.0, 5.0 / 112.0, 35.0 / 1152.0, 63.0 / 2816.0, 231.0 / 13312.0, 143.0 / 10240.0];
    let s2 = s * s;
    1.0 + s2 * (A[0] + s2 * (A[1] + s2 * (A[2] + s2 * (A[3] + s2 * (A[4] + s2 * (A[5] + s2 * A[6]))))))
}

/// The motion through `poses`: each pair joined as the evaluator resamples it (arc
/// leaving the first pose along its heading through the second; a reversing arc when
/// the chord points backwards; a turn on the spot and the straight chord for a kink),
/// with a turn on the spot wherever a pose's heading differs from the motion's.
pub fn motions(poses: &[Pose]) -> Vec<Motion> {
    use std::f64::consts::{FRAC_1_SQRT_2, PI};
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
    // The last pose's heading and its unit vector, and how many rotations made it.
    let mut last_h: (f64, Vec2, usize) = (f64::NAN, Vec2::ZERO, HEADING_RESYNC);
    for w in poses.windows(2) {
        let (a, b) = (w[0], w[1]);
        turn_to(&mut out, &mut heading, a.position(), a.theta);
        let chord = b.position() - a.position();
        let c = chord.length();
        if c < 1e-12 {
            continue;
        }
        let motion = if a.theta.is_finite() && c.is_finite() {
            // The heading vector: the last one rotated by the (small) heading change,
            // `(cos d, sin d) = (1 - d C(d), d S(d))`, or `sin`/`cos` of it.
            let d = a.theta - last_h.0;
            let h = if d.abs() <= ARC_SERIES_MAX_TURN && last_h.2 < HEADING_RESYNC {
                let (s, c) = turn_factors(d);
                let (cos, sin) = (1.0 - d * c, d * s);
                let p = last_h.1;
                last_h = (a.theta, Vec2::new(p.x * cos - p.y * sin, p.x * sin + p.y * cos), last_h.2 + 1);
                last_h.1
            } else {
                last_h = (a.theta, a.heading(), 0);
                last_h.1
            };
            // The chord's angle to the heading from its cosine and sine (dot and cross
            // products with the heading vector) instead of `atan2`, an angle difference
            // and `sin`.
            let (dot, cross) = (h.dot(chord), h.perp_dot(chord));
            // |angle| > 3 pi / 4, > pi / 4 and < 1e-9 as cosines and sines.
            let reversing = dot < -FRAC_1_SQRT_2 * c;
            let (frame, h, dot, cross) = if reversing {
                (Pose::new(a.x, a.y, wrap_angle(a.theta + PI)), -h, -dot, -cross)
            } else {
                (a, h, dot, cross)
            };
            if cross.abs() < 1e-9 * c && dot > 0.0 {
                Motion::Arc { start: frame, kappa: 0.0, len: c, reverse: reversing, heading: h }
            } else if dot < FRAC_1_SQRT_2 * c {
                let chord_heading = chord.y.atan2(chord.x);
                turn_to(&mut out, &mut heading, a.position(), chord_heading);
                let start = Pose::new(a.x, a.y, chord_heading);
                Motion::Arc { start, kappa: 0.0, len: c, reverse: false, heading: chord / c }
            } else {
                // sin(alpha), alpha the chord's angle to the heading (|alpha| <= pi / 4):
                // the arc through b has curvature 2 sin(alpha) / c and length
                // c alpha / sin(alpha).
                let inv_c = 1.0 / c;
                let s = cross * inv_c;
                Motion::Arc {
                    start: frame,
                    kappa: 2.0 * s * inv_c,
                    len: c * asin_over(s),
                    reverse: reversing,
                    heading: h,
                }
            }
        } else {
            by_angles(&mut out, &mut heading, a, chord, c, &turn_to)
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

/// The arc of [`motions`] from `a` along `chord` (of length `c`) by the angles
/// themselves, for a non-finite heading or chord (whose arc comes out non-finite and
/// is not sampled).
fn by_angles(
    out: &mut Vec<Motion>,
    heading: &mut f64,
    a: Pose,
    chord: Vec2,
    c: f64,
    turn_to: &impl Fn(&mut Vec<Motion>, &mut f64, Vec2, f64),
) -> Motion {
    use std::f64::consts::{FRAC_PI_4, PI};
    let chord_heading = chord.y.atan2(chord.x);
    let reversing = angle_diff(chord_heading, a.theta).abs() > 3.0 * FRAC_PI_4;
    let frame = if reversing { Pose::new(a.x, a.y, wrap_angle(a.theta + PI)) } else { a };
    let alpha = angle_diff(chord_heading, frame.theta);
    let h = frame.heading();
    if alpha.abs() < 1e-9 {
        Motion::Arc { start: frame, kappa: 0.0, len: c, reverse: reversing, heading: h }
    } else if alpha.abs() > FRAC_PI_4 {
        turn_to(out, heading, a.position(), chord_heading);
        let start = Pose::new(a.x, a.y, chord_heading);
        Motion::Arc { start, kappa: 0.0, len: c, reverse: false, heading: start.heading() }
    } else {
        let (kappa, len) = (2.0 * alpha.sin() / c, c * alpha / alpha.sin());
        Motion::Arc { start: frame, kappa, len, reverse: reversing, heading: h }
    }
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
    use crate::vehicle::{drive_arc, Vehicle};
    use rand::{RngExt, SeedableRng};

    /// The arcs of [`motions`] as they were computed from the angles (`atan2` of the
    /// chord, its difference to the heading, `sin`): the reference for the vector form.
    fn motions_by_angles(poses: &[Pose]) -> Vec<Motion> {
        let mut out = Vec::new();
        let Some(first) = poses.first() else { return out };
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
            let m = by_angles(&mut out, &mut heading, a, chord, c, &turn_to);
            out.push(m);
            heading = m.heading_at(m.extent());
        }
        let last = poses[poses.len() - 1];
        turn_to(&mut out, &mut heading, last.position(), last.theta);
        out
    }

    /// The pose `drive_arc` gives at `u` on an arc (what `pose_at` computed before its
    /// closed form).
    fn drive_arc_pose(m: &Motion, u: f64) -> Pose {
        let Motion::Arc { start, kappa, reverse, .. } = *m else { return m.pose_at(u) };
        let mut p = drive_arc(&start, kappa, u);
        if reverse {
            p.theta = wrap_angle(p.theta + std::f64::consts::PI);
        }
        p
    }

    /// Plans as the evaluator meets them: rollouts (steps of 0.5 m, curvature within a
    /// car's), polylines with kinks, reversals and heading jumps.
    fn random_plan(rng: &mut rand_chacha::ChaCha8Rng) -> Vec<Pose> {
        let mut p =
            Pose::new(rng.random_range(-50.0..50.0), rng.random_range(-50.0..50.0), rng.random_range(-3.1..3.1));
        let mut out = vec![p];
        let step = [0.5, 0.5, 0.05, 3.0][rng.random_range(0..4)];
        for _ in 0..rng.random_range(1..60) {
            let kappa = if rng.random_bool(0.2) { 0.0 } else { rng.random_range(-0.4..0.4) };
            let back = rng.random_bool(0.05);
            let mut q = drive_arc(&p, kappa, if back { -step } else { step });
            if rng.random_bool(0.05) {
                q.theta = wrap_angle(q.theta + rng.random_range(-2.0..2.0));
            }
            out.push(q);
            p = q;
        }
        out
    }

    #[test]
    fn arc_offset_is_the_exact_arc() {
        // Reference: the chord of the arc, 2 sin(phi / 2) / kappa along th + phi / 2,
        // whose every factor is computed without cancellation.
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        for _ in 0..20000 {
            let th = rng.random_range(-3.2..3.2);
            let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
            let kappa = sign * 10f64.powf(rng.random_range(-9.0..1.0));
            let u = [rng.random_range(0.0..0.6), rng.random_range(0.0..10.0), 1e-13][rng.random_range(0..3)];
            let start = Pose::new(rng.random_range(-100.0..100.0), rng.random_range(-100.0..100.0), th);
            let got = start.position() + arc_offset(start.heading(), kappa, u);
            let half = 0.5 * kappa * u;
            let sinc = if half == 0.0 { 1.0 } else { half.sin() / half };
            let reference = start.position() + u * sinc * Vec2::new((th + half).cos(), (th + half).sin());
            let scale = 1.0 + start.position().abs().max_element();
            assert!((got - reference).length() <= 4e-16 * scale + 2e-15 * u, "{start:?} k={kappa} u={u}");
            // drive_arc's form loses ~1e-16 / kappa to cancellation; within that it agrees.
            let old = drive_arc(&start, kappa, u).position();
            assert!(
                (got - old).length() <= 1e-15 * scale + 2e-15 * u + 5e-16 / kappa.abs(),
                "{start:?} k={kappa} u={u}"
            );
        }
    }

    #[test]
    fn asin_over_is_asin_over_s() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(12);
        for _ in 0..20000 {
            let s: f64 = rng.random_range(-0.3..0.3);
            let expected = if s == 0.0 { 1.0 } else { s.asin() / s };
            assert!((asin_over(s) - expected).abs() <= 4e-16, "{s}: {} vs {expected}", asin_over(s));
        }
        assert_eq!(asin_over(0.0), 1.0);
    }

    #[test]
    fn motions_are_the_angle_form_within_rounding() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let mut arcs = 0;
        for plan in 0..3000 {
            let poses = random_plan(&mut rng);
            let (new, old) = (motions(&poses), motions_by_angles(&poses));
            assert_eq!(new.len(), old.len(), "plan {plan}: {new:?} vs {old:?}");
            for (a, b) in new.iter().zip(&old) {
                match (*a, *b) {
                    (
                        Motion::Arc { start, kappa, len, reverse, heading },
                        Motion::Arc { start: s0, kappa: k0, len: l0, reverse: r0, .. },
                    ) => {
                        assert_eq!(reverse, r0, "plan {plan}");
                        assert!((start.position() - s0.position()).length() == 0.0);
                        assert!(angle_diff(start.theta, s0.theta).abs() <= 1e-15, "plan {plan}");
                        assert!((heading - start.heading()).length() <= HEADING_DRIFT, "plan {plan}");
                        // The angle form's alpha carries ~ulp(pi) from atan2 and the difference.
                        assert!((kappa - k0).abs() * len <= 1e-14, "plan {plan}: {kappa} vs {k0}");
                        assert!((len - l0).abs() <= 1e-14 * len, "plan {plan}: {len} vs {l0}");
                        // Every sample on it is drive_arc's pose within its cancellation error.
                        for i in 0..=8 {
                            let u = len * i as f64 / 8.0;
                            let (p, q) = (a.pose_at(u), drive_arc_pose(b, u));
                            // drive_arc's cancellation: ~2 ulp of its sines over kappa.
                            let tol = 1e-12 + if kappa == 0.0 { 0.0 } else { 1e-15 / kappa.abs() };
                            assert!((p.position() - q.position()).length() <= tol, "plan {plan}: {p:?} vs {q:?}");
                            assert!(angle_diff(p.theta, q.theta).abs() <= 1e-13, "plan {plan}: {p:?} vs {q:?}");
                        }
                        arcs += 1;
                    }
                    (Motion::Turn { at, from, by }, Motion::Turn { at: a0, from: f0, by: b0 }) => {
                        assert_eq!(at, a0);
                        assert!(angle_diff(from, f0).abs() <= 1e-13 && (by - b0).abs() <= 1e-13, "plan {plan}");
                    }
                    _ => panic!("plan {plan}: {a:?} vs {b:?}"),
                }
            }
        }
        assert!(arcs > 50_000, "{arcs}");
    }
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
            Motion::Arc {
                start: Pose::new(1.0, 2.0, 0.4),
                kappa: 0.25,
                len: 3.0,
                reverse: false,
                heading: Pose::new(0.0, 0.0, 0.4).heading(),
            },
            Motion::Arc {
                start: Pose::new(1.0, 2.0, 0.4),
                kappa: -0.2,
                len: 3.0,
                reverse: true,
                heading: Pose::new(0.0, 0.0, 0.4).heading(),
            },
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
