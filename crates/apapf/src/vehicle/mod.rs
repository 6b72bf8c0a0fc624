//! The vehicle: footprint and kinematic single-track (bicycle) model, and the
//! paper's *transfer function* (section II) that turns a force direction into a
//! steering command within the steering-angle and steering-rate limits, so every
//! rolled-out plan is drivable by construction:
//! curvature = tan(steer) / wheelbase <= tan(max_steer) / wheelbase.

use crate::error::{require_finite, require_positive, Error, Result};
use crate::geometry::{wrap_angle, Footprint, Pose, Vec2};
use crate::optimize::sweep::{turn_factors, ARC_SERIES_MAX_TURN};
pub use crate::optimize::sweep::{HEADING_DRIFT, HEADING_RESYNC};
use serde::{Deserialize, Serialize};

/// Vehicle parameters (SI units: metres, radians, seconds).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vehicle {
    /// Preset name or a user label.
    #[serde(default = "default_name")]
    pub name: String,
    /// Footprint length (m).
    pub length: f64,
    /// Footprint width (m).
    pub width: f64,
    /// Distance between the axles (m).
    pub wheelbase: f64,
    /// Distance from the rear bumper to the rear axle (m); the pose is the rear axle.
    pub rear_overhang: f64,
    /// Largest steering angle magnitude (rad).
    pub max_steer: f64,
    /// Largest steering rate (rad/s).
    pub max_steer_rate: f64,
    /// Planned speed (m/s): the cruise speed, and the most a speed profile uses.
    pub speed: f64,
    /// Planning time step (s); one step travels `speed * dt` metres.
    pub dt: f64,
    /// The most a speed profile drives (m/s; default `speed`): room to arrive in a
    /// goal window earlier than the cruise would.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_speed: Option<f64>,
    /// Largest acceleration of a speed profile (m/s^2).
    #[serde(default = "default_max_accel")]
    pub max_accel: f64,
    /// Largest braking deceleration of a speed profile (m/s^2, positive).
    #[serde(default = "default_max_brake")]
    pub max_brake: f64,
    /// Largest lateral acceleration `v^2 * curvature` a speed profile drives (m/s^2;
    /// default none): a car's tyres hold only so much (the friction circle), so a
    /// profile faster than the planning speed slows for the curves.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_lateral_accel: Option<f64>,
}

fn default_name() -> String {
    "custom".to_string()
}

/// A comfortable car's acceleration (m/s^2), for vehicles that give none.
pub const DEFAULT_MAX_ACCEL: f64 = 2.0;
/// A comfortable car's firm braking (m/s^2), for vehicles that give none.
pub const DEFAULT_MAX_BRAKE: f64 = 4.0;

fn default_max_accel() -> f64 {
    DEFAULT_MAX_ACCEL
}

fn default_max_brake() -> f64 {
    DEFAULT_MAX_BRAKE
}

/// Names of the vehicle presets, for listings and error messages.
pub const PRESETS: &[(&str, &str)] = &[
    (
        "paper-car",
        "5.0 x 2.5 m car as in the paper (wheelbase 2.9 m, 40 deg steering at 1.5 rad/s, 5 m/s, 0.5 m steps)",
    ),
    ("small-robot", "0.5 x 0.4 m indoor robot (wheelbase 0.35 m, 40 deg steering, 0.5 m/s, 5 cm steps)"),
];

impl Vehicle {
    /// The paper's 2.5 x 5 m car.
    pub fn paper_car() -> Self {
        Vehicle {
            name: "paper-car".into(),
            length: 5.0,
            width: 2.5,
            wheelbase: 2.9,
            rear_overhang: 1.0,
            max_steer: 40f64.to_radians(),
            max_steer_rate: 1.5,
            speed: 5.0,
            dt: 0.1,
            max_speed: None,
            max_accel: DEFAULT_MAX_ACCEL,
            max_brake: DEFAULT_MAX_BRAKE,
            max_lateral_accel: None,
        }
    }

    /// A small car-like indoor robot for ROS maps.
    pub fn small_robot() -> Self {
        Vehicle {
            name: "small-robot".into(),
            length: 0.5,
            width: 0.4,
            wheelbase: 0.35,
            rear_overhang: 0.075,
            max_steer: 40f64.to_radians(),
            max_steer_rate: 2.0,
            speed: 0.5,
            dt: 0.1,
            max_speed: None,
            max_accel: 0.5,
            max_brake: 1.0,
            max_lateral_accel: None,
        }
    }

    /// Preset by name (`paper-car`, `small-robot`).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "paper-car" => Ok(Self::paper_car()),
            "small-robot" => Ok(Self::small_robot()),
            _ => Err(Error::argument(
                "vehicle",
                format!(
                    "unknown vehicle preset '{name}' (known: {})",
                    PRESETS.iter().map(|p| p.0).collect::<Vec<_>>().join(", ")
                ),
            )),
        }
    }

    /// Checks that every parameter is finite and in range.
    pub fn validate(&self) -> Result<()> {
        require_positive("length", self.length)?;
        require_positive("width", self.width)?;
        require_positive("wheelbase", self.wheelbase)?;
        require_finite("rear_overhang", self.rear_overhang)?;
        if self.rear_overhang < 0.0 || self.rear_overhang >= self.length {
            return Err(Error::argument("rear_overhang", "must be in [0, length)"));
        }
        require_positive("max_steer", self.max_steer)?;
        if self.max_steer >= std::f64::consts::FRAC_PI_2 {
            return Err(Error::argument("max_steer", "must be below pi/2"));
        }
        require_positive("max_steer_rate", self.max_steer_rate)?;
        require_positive("speed", self.speed)?;
        require_positive("dt", self.dt)?;
        if let Some(top) = self.max_speed {
            require_finite("max_speed", top)?;
            if top < self.speed {
                return Err(Error::argument(
                    "max_speed",
                    format!("must be at least speed ({}), got {top}", self.speed),
                ));
            }
        }
        require_positive("max_accel", self.max_accel)?;
        require_positive("max_brake", self.max_brake)?;
        if let Some(a) = self.max_lateral_accel {
            require_positive("max_lateral_accel", a)?;
        }
        Ok(())
    }

    /// The footprint rectangle relative to the rear axle.
    pub fn footprint(&self) -> Footprint {
        Footprint::new(self.length, self.width, 0.5 * self.length - self.rear_overhang)
    }

    /// The most a speed profile drives (m/s).
    pub fn top_speed(&self) -> f64 {
        self.max_speed.unwrap_or(self.speed)
    }

    /// Distance travelled per step (m).
    pub fn step_length(&self) -> f64 {
        self.speed * self.dt
    }

    /// Largest curvature the vehicle can drive (1/m).
    pub fn max_curvature(&self) -> f64 {
        self.max_steer.tan() / self.wheelbase
    }

    /// Smallest turning radius (m).
    pub fn min_turning_radius(&self) -> f64 {
        1.0 / self.max_curvature()
    }
}

/// Vehicle state during a rollout: pose and current steering angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VehicleState {
    pub pose: Pose,
    pub steer: f64,
}

impl VehicleState {
    pub fn new(pose: Pose) -> Self {
        VehicleState { pose, steer: 0.0 }
    }
}

/// The paper's transfer function: turns toward the force direction like a pure
/// pursuit controller with a lookahead of `lookahead` metres, then applies the
/// steering-rate and steering-angle limits and integrates the single-track model
/// exactly along a circular arc of length `speed * dt`.
#[derive(Clone, Debug)]
pub struct TransferFunction {
    wheelbase: f64,
    max_steer: f64,
    max_steer_step: f64,
    step: f64,
    lookahead: f64,
}

impl TransferFunction {
    pub fn new(v: &Vehicle) -> Self {
        TransferFunction {
            wheelbase: v.wheelbase,
            max_steer: v.max_steer,
            max_steer_step: v.max_steer_rate * v.dt,
            step: v.step_length(),
            lookahead: (2.0 * v.wheelbase).max(3.0 * v.step_length()),
        }
    }

    /// The desired steering angle's tangent `wheelbase * 2 sin(err) / lookahead` with
    /// `sin(err) = cross / |force|`, in one division.
    #[inline]
    fn steer_tangent(&self, cross: f64, force_length: f64) -> f64 {
        (2.0 * self.wheelbase * cross) / (force_length * self.lookahead)
    }

    /// Next state given the force `force` at the current state. A zero or non-finite
    /// force keeps the current heading.
    pub fn step(&self, s: &VehicleState, force: Vec2) -> VehicleState {
        self.step_heading(s, s.pose.heading(), force).0
    }

    /// As [`TransferFunction::step`], given the current heading's unit vector
    /// `heading` (`s.pose.heading()`, or one carried within [`HEADING_DRIFT`] of it),
    /// and returning the new one with the state: a rollout carries it from step to step
    /// instead of taking the sine and cosine of a heading every step. The arc is
    /// [`drive_arc_turning`]'s, whose new heading vector is the old one rotated (a few
    /// ulp off the exact one per step): a caller that carries it over many steps takes
    /// `pose.heading()` again every [`HEADING_RESYNC`] steps, which keeps it within
    /// [`HEADING_DRIFT`] (`carried_headings_stay_within_the_drift`).
    ///
    /// The heading error enters the pure-pursuit curvature `2 sin(err) / lookahead`
    /// through its sine only, which is the cross product of the heading with the
    /// unit force (`sin(atan2(f) - theta)`, without the angles); the error is at
    /// least 90 degrees exactly when their dot product is at most 0.
    pub fn step_heading(&self, s: &VehicleState, heading: Vec2, force: Vec2) -> (VehicleState, Vec2) {
        let f2 = force.length_squared();
        // The desired steering angle's tangent: wheelbase times the desired curvature.
        let tangent = if force.is_finite() && f2 > 1e-300 {
            let cross = heading.x * force.y - heading.y * force.x;
            if heading.dot(force) <= 0.0 {
                // Behind or beside: full turn toward the force's side.
                self.wheelbase * if cross < 0.0 { -1e9 } else { 1e9 }
            } else {
                self.steer_tangent(cross, f2.sqrt())
            }
        } else {
            0.0
        };
        let unlimited = tangent.atan();
        let steer = unlimited
            .clamp(-self.max_steer, self.max_steer)
            .clamp(s.steer - self.max_steer_step, s.steer + self.max_steer_step)
            .clamp(-self.max_steer, self.max_steer);
        // Where no limit applied, the curvature is the one asked for: tan(atan(x)) is x
        // up to rounding, so the round trip through the angle is skipped.
        let kappa = if steer == unlimited { tangent } else { steer.tan() } / self.wheelbase;
        let (pose, heading) = drive_arc_turning(&s.pose, heading, kappa, self.step);
        (VehicleState { pose, steer }, heading)
    }
}

/// As [`drive_arc_heading`], with the arc placed from the heading vector by
/// [`crate::optimize::sweep::arc_offset`]'s factors and the new heading vector the old
/// one rotated by the turn `phi = kappa distance`, `(cos, sin)(phi) = (1 - phi C, phi S)`,
/// for turns up to [`ARC_SERIES_MAX_TURN`] (every step of a car whose step is shorter
/// than its smallest turning radius / 4): no `sin`/`cos` and no division by `kappa`.
/// The pose's angle is the same as [`drive_arc_heading`]'s; the position is the exact
/// arc's within rounding (more exact than `drive_arc_heading`'s, which loses digits to
/// cancellation at small curvatures) and the returned heading vector the rotation of
/// the given one (`the_turning_arc_is_the_exact_arc`).
#[inline]
pub fn drive_arc_turning(pose: &Pose, heading: Vec2, kappa: f64, distance: f64) -> (Pose, Vec2) {
    let phi = kappa * distance;
    if kappa.abs() < 1e-9 || phi.is_nan() || phi.abs() > ARC_SERIES_MAX_TURN {
        return drive_arc_heading(pose, heading, kappa, distance);
    }
    let (s, c) = turn_factors(phi);
    let across = heading.perp();
    let offset = distance * (s * heading + c * across);
    let turned = heading + phi * (s * across - c * heading);
    (Pose::new(pose.x + offset.x, pose.y + offset.y, wrap_angle(pose.theta + phi)), turned)
}

/// Drives `distance` metres from `pose` along a constant curvature `kappa` (exact).
pub fn drive_arc(pose: &Pose, kappa: f64, distance: f64) -> Pose {
    drive_arc_heading(pose, pose.heading(), kappa, distance).0
}

/// As [`drive_arc`], given `heading = pose.heading()`, also returning the new pose's
/// heading vector (the same values as `Pose::heading` of it).
#[inline]
pub fn drive_arc_heading(pose: &Pose, heading: Vec2, kappa: f64, distance: f64) -> (Pose, Vec2) {
    let th = pose.theta;
    if kappa.abs() < 1e-9 {
        return (Pose::new(pose.x + distance * heading.x, pose.y + distance * heading.y, th), heading);
    }
    let th2 = th + kappa * distance;
    let (s2, c2) = (th2.sin(), th2.cos());
    let wrapped = wrap_angle(th2);
    let pose = Pose::new(pose.x + (s2 - heading.y) / kappa, pose.y - (c2 - heading.x) / kappa, wrapped);
    // Wrapping changes the angle's last bits: take its own sine and cosine then.
    let heading = if wrapped == th2 { Vec2::new(c2, s2) } else { pose.heading() };
    (pose, heading)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_validate() {
        for (name, _) in PRESETS {
            Vehicle::preset(name).unwrap().validate().unwrap();
        }
        assert!(Vehicle::preset("tank").unwrap_err().to_string().contains("paper-car"));
    }

    #[test]
    fn transfer_respects_steering_limits() {
        let v = Vehicle::paper_car();
        let tf = TransferFunction::new(&v);
        let mut s = VehicleState::new(Pose::new(0.0, 0.0, 0.0));
        let mut prev = s;
        for _ in 0..200 {
            s = tf.step(&s, Vec2::new(-1.0, 0.1)); // force behind: full turn
            assert!(s.steer.abs() <= v.max_steer + 1e-12);
            assert!((s.steer - prev.steer).abs() <= v.max_steer_rate * v.dt + 1e-12);
            let d = (s.pose.position() - prev.pose.position()).length();
            assert!((d - v.step_length()).abs() < 1e-3, "{d}");
            prev = s;
        }
        // It turned around toward -x.
        assert!(s.pose.heading().x < 0.0);
    }

    /// The transfer function as the angles state it: the desired heading, the heading
    /// error and its sine.
    fn step_by_angles(tf: &TransferFunction, s: &VehicleState, force: Vec2) -> f64 {
        let desired =
            if force.is_finite() && force.length_squared() > 1e-300 { force.y.atan2(force.x) } else { s.pose.theta };
        let err = crate::geometry::angle_diff(desired, s.pose.theta);
        let kappa_des =
            if err.abs() >= std::f64::consts::FRAC_PI_2 { err.signum() * 1e9 } else { 2.0 * err.sin() / tf.lookahead };
        let steer_des = (tf.wheelbase * kappa_des).atan().clamp(-tf.max_steer, tf.max_steer);
        steer_des.clamp(s.steer - tf.max_steer_step, s.steer + tf.max_steer_step).clamp(-tf.max_steer, tf.max_steer)
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig { cases: 5000, ..Default::default() })]

        /// The steering from the cross product is the angles' within rounding: the
        /// same decision behind/ahead except within 1e-9 rad of 90 degrees, and the
        /// steering angle within 1e-12 rad.
        #[test]
        fn steering_from_vectors_is_the_angles(
            th in -7.0f64..7.0, steer in -0.6f64..0.6, fa in -3.2f64..3.2, fm in 1e-6f64..1e6,
        ) {
            let v = Vehicle::paper_car();
            let tf = TransferFunction::new(&v);
            let s = VehicleState { pose: Pose::new(1.0, 2.0, th), steer: steer.clamp(-v.max_steer, v.max_steer) };
            let force = Vec2::new(fa.cos(), fa.sin()) * fm;
            let err = crate::geometry::angle_diff(fa, th).abs();
            proptest::prop_assume!((err - std::f64::consts::FRAC_PI_2).abs() > 1e-9);
            let (next, heading) = tf.step_heading(&s, s.pose.heading(), force);
            let reference = step_by_angles(&tf, &s, force);
            proptest::prop_assert!((next.steer - reference).abs() <= 1e-12, "{} vs {}", next.steer, reference);
            proptest::prop_assert!((heading - next.pose.heading()).length() <= 1e-15, "one step off the pose's heading");
            proptest::prop_assert_eq!(next, tf.step(&s, force));
        }

        /// One arc from anywhere, of any curvature the transfer function can ask for
        /// (and some it cannot, past the series), or below the straight-on 1e-9 and
        /// around it: the position is the exact arc's
        /// `p + 2 sin(phi / 2) / kappa (cos, sin)(theta + phi / 2)` within rounding of the
        /// coordinates, the angle `drive_arc_heading`'s bit for bit, and the heading
        /// vector the exact one within a few ulp.
        #[test]
        fn the_turning_arc_is_the_exact_arc(
            x in -2000.0f64..2000.0, y in -2000.0f64..2000.0, th in -7.0f64..7.0,
            kappa in proptest::prop_oneof![-0.6f64..0.6, -1e-6f64..1e-6, proptest::strategy::Just(0.0), -2e-9f64..2e-9],
            distance in proptest::prop_oneof![proptest::strategy::Just(0.5), 0.01f64..2.0],
        ) {
            let pose = Pose::new(x, y, th);
            let (p, h) = drive_arc_turning(&pose, pose.heading(), kappa, distance);
            let (q, _) = drive_arc_heading(&pose, pose.heading(), kappa, distance);
            proptest::prop_assert_eq!(p.theta, q.theta);
            // Below a curvature of 1e-9 both drive straight on, as `drive_arc` does.
            let phi = if kappa.abs() < 1e-9 { 0.0 } else { kappa * distance };
            let chord = if phi == 0.0 { distance } else { 2.0 * (0.5 * phi).sin() / kappa };
            let mid = th + 0.5 * phi;
            let exact = pose.position() + chord * Vec2::new(mid.cos(), mid.sin());
            let tolerance = 4e-16 * (1.0 + x.abs().max(y.abs())) + 2e-15 * distance;
            proptest::prop_assert!((p.position() - exact).length() <= tolerance, "{:?} vs {:?}", p.position(), exact);
            proptest::prop_assert!((h - p.heading()).length() <= 1e-15, "{:?} vs {:?}", h, p.heading());
        }

        /// A rollout's heading carried through [`HEADING_RESYNC`] steps of random forces
        /// (full turns included) stays within [`HEADING_DRIFT`] of the pose's.
        #[test]
        fn carried_headings_stay_within_the_drift(
            th in -7.0f64..7.0,
            forces in proptest::collection::vec((-3.2f64..3.2, 0.1f64..100.0), HEADING_RESYNC..=HEADING_RESYNC),
        ) {
            let tf = TransferFunction::new(&Vehicle::paper_car());
            let mut s = VehicleState::new(Pose::new(10.0, -20.0, th));
            let mut heading = s.pose.heading();
            for (a, m) in forces {
                (s, heading) = tf.step_heading(&s, heading, Vec2::new(a.cos(), a.sin()) * m);
                proptest::prop_assert!((heading - s.pose.heading()).length() <= HEADING_DRIFT);
            }
        }
    }

    #[test]
    fn arc_is_exact() {
        let p = drive_arc(&Pose::new(0.0, 0.0, 0.0), 0.5, std::f64::consts::TAU); // half circle r=2
        assert!((p.x).abs() < 1e-12 && (p.y - 4.0).abs() < 1e-12);
    }
}
