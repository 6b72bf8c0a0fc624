use super::{Pose, Vec2};
use parry2d_f64::math::Pose as PPose;
use parry2d_f64::shape::Cuboid;

/// The vehicle's oriented-rectangle footprint.
///
/// `offset` is the distance from the pose's reference point (rear-axle centre)
/// forward to the rectangle's centre.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Footprint {
    pub length: f64,
    pub width: f64,
    pub offset: f64,
    cuboid: Cuboid,
}

impl Footprint {
    pub fn new(length: f64, width: f64, offset: f64) -> Self {
        Footprint { length, width, offset, cuboid: Cuboid::new(Vec2::new(0.5 * length, 0.5 * width)) }
    }

    /// Centre of the rectangle for a vehicle at `pose`.
    pub fn center(&self, pose: &Pose) -> Vec2 {
        pose.position() + pose.heading() * self.offset
    }

    /// Placement of the rectangle for `pose`, as a parry isometry.
    pub fn placement(&self, pose: &Pose) -> PPose {
        PPose::new(self.center(pose), pose.theta)
    }

    /// The rectangle at `pose`, for the closed-form distances of [`super::contact`].
    pub fn oriented_box(&self, pose: &Pose) -> super::contact::OrientedBox {
        self.oriented_box_heading(pose, pose.heading())
    }

    /// As [`Footprint::oriented_box`], given `axis = pose.heading()`.
    #[inline]
    pub fn oriented_box_heading(&self, pose: &Pose, axis: Vec2) -> super::contact::OrientedBox {
        super::contact::OrientedBox {
            center: pose.position() + axis * self.offset,
            axis,
            half: self.cuboid.half_extents,
        }
    }

    /// The parry shape (centred at the origin).
    pub fn shape(&self) -> &Cuboid {
        &self.cuboid
    }

    /// The four corners, counter-clockwise, for a vehicle at `pose`.
    pub fn corners(&self, pose: &Pose) -> [Vec2; 4] {
        let c = self.center(pose);
        let f = pose.heading();
        let l = Vec2::new(-f.y, f.x);
        let hx = 0.5 * self.length;
        let hy = 0.5 * self.width;
        [c - f * hx - l * hy, c + f * hx - l * hy, c + f * hx + l * hy, c - f * hx + l * hy]
    }

    /// Radius of the circle around the centre that contains the footprint.
    pub fn bounding_radius(&self) -> f64 {
        (0.25 * self.length * self.length + 0.25 * self.width * self.width).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn corners_are_length_by_width() {
        let f = Footprint::new(5.0, 2.5, 1.5);
        let c = f.corners(&Pose::new(0.0, 0.0, 0.3));
        assert!(((c[1] - c[0]).length() - 5.0).abs() < 1e-12);
        assert!(((c[2] - c[1]).length() - 2.5).abs() < 1e-12);
        let centre = (c[0] + c[2]) * 0.5;
        assert!((centre - f.center(&Pose::new(0.0, 0.0, 0.3))).length() < 1e-12);
    }
}
