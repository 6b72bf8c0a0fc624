//! Planar geometry: vectors, poses, obstacle shapes and the vehicle footprint.
//!
//! Collision queries are delegated to `parry2d-f64`; the footprint-obstacle
//! distances of the repulsive force have closed forms here ([`contact`]), checked
//! against parry. This module also turns our user-facing shapes into parry shapes
//! and validates them.

pub mod contact;
mod footprint;
mod polygon;
mod pose;
mod shape;

pub use footprint::Footprint;
pub use polygon::{convex_parts_with_holes, polygon_area, validate_polygon, MAX_POLYGON_VERTICES};
pub use pose::{angle_diff, wrap_angle, Pose};
pub use shape::Shape;

/// 2-D vector in metres (parry's `DVec2`).
pub type Vec2 = parry2d_f64::math::Vector;

/// Shorthand constructor for [`Vec2`].
#[inline]
pub fn vec2(x: f64, y: f64) -> Vec2 {
    Vec2::new(x, y)
}

/// Distance from point `p` to segment `a`-`b`, and the closest point on it.
pub fn point_segment_distance(p: Vec2, a: Vec2, b: Vec2) -> (f64, Vec2) {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    let q = a + ab * t;
    ((p - q).length(), q)
}

/// Total length of a polyline.
pub fn polyline_length(points: &[Vec2]) -> f64 {
    points.windows(2).map(|w| (w[1] - w[0]).length()).sum()
}
