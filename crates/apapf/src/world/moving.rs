//! Moving obstacles: a shape that follows a trajectory in time (other cars,
//! pedestrians, CommonRoad's dynamic obstacles). A plan meets one where it will be
//! when the vehicle gets there, never where it was at the start.

use super::ObstacleId;
use crate::error::{require_finite, Error, Result};
use crate::geometry::{angle_diff, vec2, wrap_angle, Footprint, Pose, Shape, Vec2};
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::query;
use parry2d_f64::shape::SharedShape;
use serde::{Deserialize, Serialize};

/// Where a moving obstacle is over time. Its shape is given in its own frame (its
/// reference point at the origin, heading along +x) and placed at the pose here.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Trajectory {
    /// `[t, x, y, theta]` at strictly increasing times, linearly interpolated (the
    /// heading along the shorter turn). The obstacle exists from the first time to
    /// the last only, as CommonRoad's predictions do.
    Waypoints(Vec<[f64; 4]>),
    /// From `start` (`[x, y, theta]`) at time 0 on, at `velocity` (`[vx, vy]`, m/s)
    /// forever, heading fixed.
    ConstantVelocity { start: [f64; 3], velocity: [f64; 2] },
}

impl Trajectory {
    /// The pose at time `t`, or `None` when the obstacle does not exist then.
    pub fn pose_at(&self, t: f64) -> Option<Pose> {
        match self {
            Trajectory::ConstantVelocity { start, velocity } => {
                (t >= 0.0).then(|| Pose::new(start[0] + velocity[0] * t, start[1] + velocity[1] * t, start[2]))
            }
            Trajectory::Waypoints(w) => {
                let first = w.first()?;
                let last = w.last()?;
                if !(t >= first[0] && t <= last[0]) {
                    return None;
                }
                // The first waypoint at or after t.
                let j = w.partition_point(|p| p[0] < t).min(w.len() - 1);
                if j == 0 {
                    return Some(Pose::new(first[1], first[2], first[3]));
                }
                let (a, b) = (w[j - 1], w[j]);
                let u = (t - a[0]) / (b[0] - a[0]);
                let theta = wrap_angle(a[3] + u * angle_diff(b[3], a[3]));
                Some(Pose::new(a[1] + u * (b[1] - a[1]), a[2] + u * (b[2] - a[2]), theta))
            }
        }
    }

    /// The velocity at time `t` (m/s; zero when it does not exist then or stands).
    pub fn velocity_at(&self, t: f64) -> Vec2 {
        match self {
            Trajectory::ConstantVelocity { velocity, .. } => vec2(velocity[0], velocity[1]),
            Trajectory::Waypoints(w) => {
                let j = w.partition_point(|p| p[0] <= t);
                if j == 0 || j >= w.len() {
                    return Vec2::ZERO;
                }
                let (a, b) = (w[j - 1], w[j]);
                vec2(b[1] - a[1], b[2] - a[2]) / (b[0] - a[0])
            }
        }
    }

    /// True if it stands still at one pose from time 0 (or before) for ever: a
    /// parked car, which blocks every profile along a path through it.
    pub fn parked_for_ever(&self) -> bool {
        match self {
            Trajectory::ConstantVelocity { velocity, .. } => velocity[0] == 0.0 && velocity[1] == 0.0,
            // A prediction ends with its waypoints, so it is never "for ever".
            Trajectory::Waypoints(_) => false,
        }
    }

    /// The largest speed along the trajectory (m/s).
    pub fn max_speed(&self) -> f64 {
        match self {
            Trajectory::ConstantVelocity { velocity, .. } => vec2(velocity[0], velocity[1]).length(),
            Trajectory::Waypoints(w) => w
                .windows(2)
                .map(|p| vec2(p[1][1] - p[0][1], p[1][2] - p[0][2]).length() / (p[1][0] - p[0][0]))
                .fold(0.0, f64::max),
        }
    }

    fn validate(&self) -> Result<()> {
        match self {
            Trajectory::ConstantVelocity { start, velocity } => {
                for (i, v) in start.iter().enumerate() {
                    require_finite(&format!("start[{i}]"), *v)?;
                }
                for (i, v) in velocity.iter().enumerate() {
                    require_finite(&format!("velocity[{i}]"), *v)?;
                }
            }
            Trajectory::Waypoints(w) => {
                if w.is_empty() {
                    return Err(Error::argument("waypoints", "needs at least one [t, x, y, theta]"));
                }
                for (i, p) in w.iter().enumerate() {
                    for (k, v) in p.iter().enumerate() {
                        require_finite(&format!("waypoints[{i}][{k}]"), *v)?;
                    }
                    if i > 0 && p[0] <= w[i - 1][0] {
                        return Err(Error::argument(
                            format!("waypoints[{i}][0]"),
                            format!("times must increase, got {} after {}", p[0], w[i - 1][0]),
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}

/// A shape on a trajectory, with its parry shape built once.
#[derive(Clone, Debug)]
pub struct MovingObstacle {
    pub id: ObstacleId,
    /// The shape in the obstacle's own frame (see [`Trajectory`]).
    pub shape: Shape,
    pub trajectory: Trajectory,
    local: PPose,
    parry: SharedShape,
    /// Farthest point of the shape from its reference point (m).
    radius: f64,
}

impl PartialEq for MovingObstacle {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id && self.shape == other.shape && self.trajectory == other.trajectory
    }
}

impl MovingObstacle {
    /// Validates the shape and the trajectory; errors name the field.
    pub fn new(id: u64, shape: Shape, trajectory: Trajectory) -> Result<Self> {
        shape.validate().map_err(|e| e.in_field("shape"))?;
        trajectory.validate()?;
        let (local, parry) = shape.to_parry().map_err(|e| e.in_field("shape"))?;
        let aabb = parry.compute_aabb(&local);
        let radius = [aabb.mins, aabb.maxs, vec2(aabb.mins.x, aabb.maxs.y), vec2(aabb.maxs.x, aabb.mins.y)]
            .iter()
            .map(|c| c.length())
            .fold(0.0, f64::max);
        Ok(MovingObstacle { id: ObstacleId(id), shape, trajectory, local, parry, radius })
    }

    /// Where it is at `t`, if it exists then.
    pub fn pose_at(&self, t: f64) -> Option<Pose> {
        self.trajectory.pose_at(t)
    }

    /// Its centre of reference at `t`, if it exists then.
    pub fn position_at(&self, t: f64) -> Option<Vec2> {
        self.pose_at(t).map(|p| p.position())
    }

    /// Its velocity at `t` (m/s).
    pub fn velocity_at(&self, t: f64) -> Vec2 {
        self.trajectory.velocity_at(t)
    }

    /// The farthest point of its shape from its reference point (m).
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// True if the footprint at `pose` comes within `margin` of the obstacle at time
    /// `t` (false when it does not exist then).
    pub fn overlaps(&self, fp: &Footprint, pose: &Pose, t: f64, margin: f64) -> bool {
        let Some(at) = self.pose_at(t) else {
            return false;
        };
        if (fp.center(pose) - at.position()).length() > fp.bounding_radius() + self.radius + margin {
            return false;
        }
        let place = PPose::new(at.position(), at.theta) * self.local;
        let ego = fp.placement(pose);
        query::distance(&ego, fp.shape(), &place, self.parry.as_ref()).map(|d| d.distance <= margin).unwrap_or(true)
    }

    /// Signed distance from the footprint at `pose` to the obstacle at time `t` and
    /// the unit vector pointing away from the obstacle, when it exists then and is
    /// within `max` (the field's repulsion from where the obstacle will be).
    pub fn separation(&self, fp: &Footprint, pose: &Pose, t: f64, max: f64) -> Option<(f64, Vec2)> {
        let at = self.pose_at(t)?;
        if (fp.center(pose) - at.position()).length() > fp.bounding_radius() + self.radius + max {
            return None;
        }
        let place = PPose::new(at.position(), at.theta) * self.local;
        let ego = fp.placement(pose);
        let c = query::contact(&ego, fp.shape(), &place, self.parry.as_ref(), max).ok()??;
        // normal1 points out of the footprint toward the obstacle.
        let away = -c.normal1;
        (away.is_finite() && c.dist.is_finite()).then_some((c.dist, away))
    }

    /// The shape where it is at `t` (for pictures and exports), if it exists then.
    pub fn shape_at(&self, t: f64) -> Option<Shape> {
        let at = self.pose_at(t)?;
        Some(place_shape(&self.shape, &at))
    }
}

/// `shape` (in a body frame) placed at `pose`.
fn place_shape(shape: &Shape, pose: &Pose) -> Shape {
    let (c, s) = (pose.theta.cos(), pose.theta.sin());
    let map = |p: [f64; 2]| [pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]];
    match shape {
        Shape::Circle { center, radius } => Shape::Circle { center: map(*center), radius: *radius },
        Shape::Rectangle { center, size, angle } => {
            Shape::Rectangle { center: map(*center), size: *size, angle: wrap_angle(angle + pose.theta) }
        }
        Shape::Polygon { points } => Shape::Polygon { points: points.iter().map(|p| map(*p)).collect() },
        Shape::Compound { parts } => Shape::Compound { parts: parts.iter().map(|p| place_shape(p, pose)).collect() },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn car(trajectory: Trajectory) -> MovingObstacle {
        MovingObstacle::new(1, Shape::Rectangle { center: [0.0, 0.0], size: [4.0, 2.0], angle: 0.0 }, trajectory)
            .unwrap()
    }

    #[test]
    fn waypoints_interpolate_and_exist_only_in_their_span() {
        let m = car(Trajectory::Waypoints(vec![[1.0, 0.0, 0.0, 0.0], [3.0, 10.0, 0.0, std::f64::consts::PI]]));
        assert_eq!(m.pose_at(0.5), None);
        assert_eq!(m.pose_at(3.5), None);
        let p = m.pose_at(2.0).unwrap();
        assert!((p.x - 5.0).abs() < 1e-12 && (p.theta.abs() - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        assert_eq!(m.pose_at(1.0).unwrap().x, 0.0);
        assert_eq!(m.pose_at(3.0).unwrap().x, 10.0);
        assert!((m.trajectory.max_speed() - 5.0).abs() < 1e-12);
    }

    #[test]
    fn a_car_is_met_where_it_is_at_that_time() {
        let m = car(Trajectory::ConstantVelocity { start: [0.0, 0.0, 0.0], velocity: [2.0, 0.0] });
        let fp = Footprint::new(5.0, 2.5, 1.5);
        let ego = Pose::new(20.0, 0.0, 0.0);
        assert!(!m.overlaps(&fp, &ego, 0.0, 0.0));
        assert!(m.overlaps(&fp, &ego, 10.0, 0.0), "at t = 10 s it is at x = 20");
        assert!(!m.overlaps(&fp, &ego, -1.0, 0.0), "before t = 0 it does not exist");
        // 1 m apart: outside a 0.5 m margin, inside a 1.5 m one.
        let beside = Pose::new(18.5, 3.25, 0.0);
        assert!(!m.overlaps(&fp, &beside, 10.0, 0.5) && m.overlaps(&fp, &beside, 10.0, 1.5));
    }

    #[test]
    fn separation_is_measured_where_the_obstacle_is_at_that_time() {
        let m = car(Trajectory::ConstantVelocity { start: [0.0, 10.0, 0.0], velocity: [2.0, 0.0] });
        let fp = Footprint::new(4.0, 2.0, 0.0);
        let ego = Pose::new(20.0, 6.0, 0.0);
        assert_eq!(m.separation(&fp, &ego, 0.0, 5.0), None, "20 m away at t = 0");
        let (d, away) = m.separation(&fp, &ego, 10.0, 5.0).unwrap();
        assert!((d - 2.0).abs() < 1e-9, "1 m half-widths, 4 m apart: {d}");
        assert!((away - vec2(0.0, -1.0)).length() < 1e-9, "{away:?}");
        assert_eq!(m.separation(&fp, &ego, 10.0, 1.0), None, "beyond max");
        assert_eq!(m.separation(&fp, &ego, -1.0, 5.0), None, "not yet there");
    }

    #[test]
    fn shapes_are_placed_in_the_obstacle_frame() {
        let m =
            car(Trajectory::ConstantVelocity { start: [5.0, 5.0, std::f64::consts::FRAC_PI_2], velocity: [0.0, 1.0] });
        let Some(Shape::Rectangle { center, angle, .. }) = m.shape_at(2.0) else { panic!() };
        assert!((center[0] - 5.0).abs() < 1e-12 && (center[1] - 7.0).abs() < 1e-12);
        assert!((angle - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    #[test]
    fn bad_trajectories_are_refused_with_the_field() {
        let shape = Shape::Circle { center: [0.0, 0.0], radius: 1.0 };
        let e = MovingObstacle::new(
            1,
            shape.clone(),
            Trajectory::Waypoints(vec![[1.0, 0.0, 0.0, 0.0], [1.0, 1.0, 0.0, 0.0]]),
        )
        .unwrap_err();
        assert!(e.to_string().contains("waypoints[1][0]"), "{e}");
        let e = MovingObstacle::new(1, shape, Trajectory::Waypoints(vec![])).unwrap_err();
        assert!(e.to_string().contains("waypoints"), "{e}");
    }
}
