//! The range sensor of the driving simulation: a sector of radius `range_m` and
//! opening `fov_rad`, centred on the vehicle's heading at its front bumper. An
//! obstacle is seen when any part of it lies inside the sector and, with
//! `occlusion` (the default), a ray from the sensor reaches it before any other
//! obstacle: rays every [`RAY_STEP`] across the field of view, like a scanning lidar,
//! so a parked car behind a building stays hidden until the street opens up.

use crate::error::{require_positive, Error, Result};
use crate::geometry::{Pose, Shape, Vec2};
use crate::vehicle::Vehicle;
use crate::world::{Obstacle, World};
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::query::{self, Ray};
use parry2d_f64::shape::{Ball, ConvexPolygon};
use serde::{Deserialize, Serialize};

/// Largest angle one chord of the sector's arc spans (radians, 5 degrees).
const ARC_STEP: f64 = 5.0 * std::f64::consts::PI / 180.0;

/// Angle between two rays of the occlusion test (radians, 0.25 degrees: a 0.5 m
/// object is hit by a ray up to ~115 m away).
pub const RAY_STEP: f64 = 0.25 * std::f64::consts::PI / 180.0;

/// Range (m) and field of view (rad, full opening angle, at most 2 pi).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RangeSensor {
    pub range_m: f64,
    pub fov_rad: f64,
    /// Whether other obstacles hide what is behind them (see the module docs).
    #[serde(default = "occlusion_default")]
    pub occlusion: bool,
}

fn occlusion_default() -> bool {
    true
}

impl Default for RangeSensor {
    /// 25 m, 120 degrees, with occlusion: a forward-looking lidar.
    fn default() -> Self {
        RangeSensor { range_m: 25.0, fov_rad: 2.1, occlusion: true }
    }
}

impl RangeSensor {
    /// Checks range > 0 and 0 < fov <= 2 pi.
    pub fn validate(&self) -> Result<()> {
        require_positive("range_m", self.range_m)?;
        require_positive("fov_rad", self.fov_rad)?;
        if self.fov_rad > std::f64::consts::TAU + 1e-12 {
            return Err(Error::argument(
                "fov_rad",
                format!("must be at most 2 pi, got {}", crate::error::Num(self.fov_rad)),
            ));
        }
        Ok(())
    }

    /// Where the sensor sits for a vehicle at `pose`: the middle of the front bumper.
    pub fn origin(&self, vehicle: &Vehicle, pose: &Pose) -> Vec2 {
        pose.position() + pose.heading() * (vehicle.length - vehicle.rear_overhang)
    }

    /// The sector as convex wedges (each at most 90 degrees), for drawing and tests.
    /// The arc is replaced by chords pushed out so the polygon contains the true
    /// sector (it over-reaches by at most `range * (1 / cos(2.5 deg) - 1)`, 2.4 cm at 25 m).
    pub fn wedges(&self, vehicle: &Vehicle, pose: &Pose) -> Vec<Vec<Vec2>> {
        let o = self.origin(vehicle, pose);
        let n_wedges = (self.fov_rad / std::f64::consts::FRAC_PI_2).ceil().max(1.0) as usize;
        let wedge = self.fov_rad / n_wedges as f64;
        let chords = (wedge / ARC_STEP).ceil().max(1.0) as usize;
        let step = wedge / chords as f64;
        let r = self.range_m / (0.5 * step).cos();
        let first = pose.theta - 0.5 * self.fov_rad;
        (0..n_wedges)
            .map(|w| {
                let a0 = first + w as f64 * wedge;
                // Vertices of the circumscribed polygon: the chords touch the arc
                // at their midpoints, so the vertices lie at radius `r`.
                let mut pts = vec![o];
                for k in 0..=chords {
                    let a = a0 + k as f64 * step;
                    pts.push(o + Vec2::new(a.cos(), a.sin()) * r);
                }
                pts
            })
            .collect()
    }

    /// True if any part of `shape` is inside the sensor's sector for a vehicle at `pose`.
    pub fn sees(&self, vehicle: &Vehicle, pose: &Pose, shape: &Shape) -> bool {
        let Ok((place, obstacle)) = shape.to_parry() else { return false };
        let o = self.origin(vehicle, pose);
        if self.fov_rad >= std::f64::consts::TAU - 1e-9 {
            let ball = Ball::new(self.range_m);
            return query::intersection_test(&PPose::new(o, 0.0), &ball, &place, obstacle.as_ref())
                .map(|r| r.intersecting)
                .unwrap_or(false);
        }
        self.wedges(vehicle, pose).into_iter().any(|pts| {
            ConvexPolygon::from_convex_hull(&pts).is_some_and(|poly| {
                query::intersection_test(&PPose::IDENTITY, &poly, &place, obstacle.as_ref())
                    .map(|r| r.intersecting)
                    .unwrap_or(false)
            })
        })
    }
}

impl RangeSensor {
    /// True if the sensor of a vehicle at `pose` sees `target`: inside the sector
    /// ([`RangeSensor::sees`]) and, with `occlusion`, not hidden behind the other
    /// obstacles of `world` (the target itself, if it is in `world`, is skipped).
    pub fn sees_in(&self, vehicle: &Vehicle, pose: &Pose, target: &Obstacle, world: &World) -> bool {
        if !self.sees(vehicle, pose, &target.shape) {
            return false;
        }
        if !self.occlusion {
            return true;
        }
        let Ok((place, shape)) = target.shape.to_parry() else { return false };
        let o = self.origin(vehicle, pose);
        let rays = ((self.fov_rad / RAY_STEP).ceil() as usize).max(1);
        let first = pose.theta - 0.5 * self.fov_rad;
        (0..=rays).any(|k| {
            let a = first + self.fov_rad * k as f64 / rays as f64;
            let dir = Vec2::new(a.cos(), a.sin());
            let Some(hit) = shape.cast_ray(&place, &Ray::new(o, dir), self.range_m, true) else { return false };
            world.ray_hit(o, dir, hit, Some(target.id)).is_none_or(|t| t >= hit)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn disc(x: f64, y: f64) -> Shape {
        Shape::Circle { center: [x, y], radius: 0.5 }
    }

    #[test]
    fn range_and_field_of_view() {
        let v = Vehicle::paper_car();
        let s = RangeSensor::default();
        let pose = Pose::new(0.0, 0.0, 0.0);
        let front = v.length - v.rear_overhang;
        assert!(s.sees(&v, &pose, &disc(front + 20.0, 0.0)));
        assert!(s.sees(&v, &pose, &disc(front + 25.3, 0.0)), "the disc's edge is in range");
        assert!(!s.sees(&v, &pose, &disc(front + 26.0, 0.0)), "beyond range");
        assert!(!s.sees(&v, &pose, &disc(front - 10.0, 0.0)), "behind");
        // 60 degrees off the heading is the edge of a 120 degree field of view.
        let a = 55f64.to_radians();
        assert!(s.sees(&v, &pose, &disc(front + 10.0 * a.cos(), 10.0 * a.sin())));
        let a = 70f64.to_radians();
        assert!(!s.sees(&v, &pose, &disc(front + 10.0 * a.cos(), 10.0 * a.sin())));
        // The sector turns with the vehicle.
        let up = Pose::new(0.0, 0.0, std::f64::consts::FRAC_PI_2);
        assert!(s.sees(&v, &up, &disc(0.0, front + 10.0)));
        assert!(!s.sees(&v, &up, &disc(front + 10.0, 0.0)));
    }

    #[test]
    fn full_circle_sees_behind() {
        let v = Vehicle::paper_car();
        let s = RangeSensor { range_m: 10.0, fov_rad: std::f64::consts::TAU, occlusion: true };
        assert!(s.sees(&v, &Pose::new(0.0, 0.0, 0.0), &disc(-3.0, 0.0)));
        assert!(RangeSensor { range_m: 10.0, fov_rad: 7.0, occlusion: true }.validate().is_err());
    }

    #[test]
    fn a_building_hides_what_is_behind_it_until_the_view_opens() {
        use crate::world::Bounds;
        let v = Vehicle::paper_car();
        let s = RangeSensor::default();
        let front = v.length - v.rear_overhang;
        // A box 15 m ahead, and a wall between the sensor and it.
        let target = Obstacle::new(9, disc(front + 15.0, 0.0));
        let wall = Obstacle::new(1, Shape::Rectangle { center: [front + 8.0, 0.0], size: [1.0, 6.0], angle: 0.0 });
        let world = World::new(Bounds::new(-50.0, -50.0, 50.0, 50.0), vec![wall, target.clone()]).unwrap();
        let pose = Pose::new(0.0, 0.0, 0.0);
        assert!(s.sees(&v, &pose, &target.shape), "inside the sector");
        assert!(!s.sees_in(&v, &pose, &target, &world), "hidden by the wall");
        assert!(
            RangeSensor { occlusion: false, ..s }.sees_in(&v, &pose, &target, &world),
            "seen through walls without occlusion"
        );
        // 9 m to the side the line of sight passes the wall's end (y = 3) at y = 4.2.
        let aside = Pose::new(0.0, 9.0, 0.0);
        assert!(s.sees_in(&v, &aside, &target, &world));
        // The target alone in the world is seen; an empty world changes nothing.
        let alone = World::new(Bounds::new(-50.0, -50.0, 50.0, 50.0), vec![]).unwrap();
        assert!(s.sees_in(&v, &pose, &target, &alone));
    }
}
