//! Footprint box to disc: the disc's centre clamped to the box, less the radius.

use super::{beyond, Contact, Disc, OrientedBox};
use crate::geometry::Vec2;

/// Signed distance from the footprint `a` to the disc `d`, if at most `prediction`.
pub(super) fn contact(a: &OrientedBox, d: &Disc, prediction: f64) -> Option<Contact> {
    let q = a.local(d.center);
    let e = q.abs() - a.half;
    if e.x > 0.0 || e.y > 0.0 {
        // The centre is outside the box: distance to the box less the radius.
        let dq = e.max(Vec2::ZERO).length();
        let distance = dq - d.radius;
        if beyond(distance, prediction) {
            return None;
        }
        let on_box = q.clamp(-a.half, a.half);
        let away = a.direction_to_world((on_box - q) / dq);
        return Some(Contact { distance, on_footprint: a.world(on_box), on_solid: d.center + away * d.radius, away });
    }
    // The centre is inside: out through the nearest face, then the radius.
    let (depth, face) = if e.x >= e.y {
        (e.x, Vec2::new(if q.x >= 0.0 { 1.0 } else { -1.0 }, 0.0))
    } else {
        (e.y, Vec2::new(0.0, if q.y >= 0.0 { 1.0 } else { -1.0 }))
    };
    let distance = depth - d.radius;
    if beyond(distance, prediction) {
        return None;
    }
    // `n` points from the footprint towards the disc: the footprint leaves the other way.
    let n = a.direction_to_world(face);
    let on_face = if face.x != 0.0 { Vec2::new(face.x * a.half.x, q.y) } else { Vec2::new(q.x, face.y * a.half.y) };
    Some(Contact { distance, on_footprint: a.world(on_face), on_solid: d.center - n * d.radius, away: -n })
}
