use super::speed_profile::TimedPath;
use super::Status;
use crate::field::PlanField;
use crate::geometry::Pose;
use crate::optimize::Metrics;
use std::sync::Arc;

/// A plan: timed poses (rear-axle pose, time in seconds from the start, speed), the
/// status of the planner that made it and, once scored, its metrics.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    pub planner: String,
    pub status: Status,
    pub poses: Vec<Pose>,
    /// When the vehicle is at each pose (s from the start).
    pub times: Vec<f64>,
    /// Its speed there (m/s).
    pub speeds: Vec<f64>,
    /// The evaluator's metrics in the world the plan was made for (`None` before it
    /// was scored).
    pub metrics: Option<Metrics>,
    /// The potential field the plan was rolled out in (APA-APF's plans: the weights
    /// and prior path it was made with); `None` for planners without one.
    pub field: Option<Arc<PlanField>>,
}

impl Plan {
    /// Plan from poses spaced by equal time steps `dt`.
    pub fn from_poses(planner: impl Into<String>, status: Status, poses: Vec<Pose>, dt: f64) -> Self {
        let times = (0..poses.len()).map(|i| i as f64 * dt).collect();
        let speeds = step_speeds(&poses, dt);
        Plan { planner: planner.into(), status, poses, times, speeds, metrics: None, field: None }
    }

    /// Plan from a geometric polyline (RRT family): headings along the segments,
    /// times from arc length at `speed`.
    pub fn from_polyline(
        planner: impl Into<String>,
        status: Status,
        points: &[crate::geometry::Vec2],
        start_theta: f64,
        speed: f64,
    ) -> Self {
        let mut poses = Vec::with_capacity(points.len());
        let mut times = Vec::with_capacity(points.len());
        let mut t = 0.0;
        for (i, p) in points.iter().enumerate() {
            let theta = if i + 1 < points.len() {
                let d = points[i + 1] - *p;
                d.y.atan2(d.x)
            } else if i > 0 {
                let d = *p - points[i - 1];
                d.y.atan2(d.x)
            } else {
                start_theta
            };
            if i > 0 {
                t += (*p - points[i - 1]).length() / speed;
            }
            poses.push(Pose::new(p.x, p.y, if i == 0 { start_theta } else { theta }));
            times.push(t);
        }
        let speeds = vec![speed; poses.len()];
        Plan { planner: planner.into(), status, poses, times, speeds, metrics: None, field: None }
    }

    /// Plan from a path in time (a speed profile's poses, times and speeds).
    pub fn from_timed(planner: impl Into<String>, status: Status, timed: TimedPath) -> Self {
        let TimedPath { poses, times, speeds } = timed;
        Plan { planner: planner.into(), status, poses, times, speeds, metrics: None, field: None }
    }

    /// Drives the same path in time along `timed` (its metrics, made for the path,
    /// are kept).
    pub fn set_timing(&mut self, timed: TimedPath) {
        self.poses = timed.poses;
        self.times = timed.times;
        self.speeds = timed.speeds;
    }

    /// Poses as rows `[x, y, theta, t]`; speeds are [`Plan::speeds`].
    pub fn rows(&self) -> Vec<[f64; 4]> {
        self.poses.iter().zip(&self.times).map(|(p, t)| [p.x, p.y, p.theta, *t]).collect()
    }

    pub fn positions(&self) -> Vec<crate::geometry::Vec2> {
        self.poses.iter().map(|p| p.position()).collect()
    }
}

/// Speeds of poses `dt` apart: each step's length over `dt` (the last pose keeps the
/// last step's).
fn step_speeds(poses: &[Pose], dt: f64) -> Vec<f64> {
    let mut v: Vec<f64> = poses.windows(2).map(|w| (w[1].position() - w[0].position()).length() / dt).collect();
    v.push(v.last().copied().unwrap_or(0.0));
    v
}
