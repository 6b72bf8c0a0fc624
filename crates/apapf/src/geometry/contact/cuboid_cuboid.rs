//! Footprint box to obstacle box: four separating axes, then eight vertex clamps.

use super::{beyond, overlap, Contact, OrientedBox};
use crate::geometry::Vec2;

#[inline]
fn sign(v: f64) -> f64 {
    if v >= 0.0 {
        1.0
    } else {
        -1.0
    }
}

/// Signed distance from the footprint `a` to the box `b`, if at most `prediction`.
pub(super) fn contact(a: &OrientedBox, b: &OrientedBox, prediction: f64) -> Option<Contact> {
    let d = b.center - a.center;
    let (ax, ay, bx, by) = (a.axis, a.y_axis(), b.axis, b.y_axis());
    // |cos| of the angles between the axes of the two boxes.
    let (c00, c01, c10, c11) = (bx.dot(ax).abs(), by.dot(ax).abs(), bx.dot(ay).abs(), by.dot(ay).abs());
    let ta = Vec2::new(d.dot(ax), d.dot(ay));
    let tb = Vec2::new(d.dot(bx), d.dot(by));
    // Separation along each axis: the gap between the two projections (negative: overlap).
    let seps = [
        ta.x.abs() - (a.half.x + b.half.x * c00 + b.half.y * c01),
        ta.y.abs() - (a.half.y + b.half.x * c10 + b.half.y * c11),
        tb.x.abs() - (b.half.x + a.half.x * c00 + a.half.y * c10),
        tb.y.abs() - (b.half.y + a.half.x * c01 + a.half.y * c11),
    ];
    let mut k = 0;
    for i in 1..4 {
        if seps[i] > seps[k] {
            k = i;
        }
    }
    let s = seps[k];
    // A lower bound on the distance: beyond the prediction nothing else is needed.
    if beyond(s, prediction) {
        return None;
    }
    // The axis of largest separation, pointing from a towards b.
    let n = match k {
        0 => ax * sign(ta.x),
        1 => ay * sign(ta.y),
        2 => bx * sign(tb.x),
        _ => by * sign(tb.y),
    };
    if s <= 0.0 {
        // Overlap: depth = the smallest overlap of the projections (SAT).
        return Some(if k < 2 { overlap(s, n, b.support(-n), false) } else { overlap(s, n, a.support(n), true) });
    }
    // Separated: the closest pair has a vertex of one box in it. Corners of b in a's
    // frame and of a in b's frame, compared by squared excess over the half extents
    // (scalar code: this loop is most of a rollout step's distance work).
    let (u, v) = (Vec2::new(bx.dot(ax), bx.dot(ay)), Vec2::new(by.dot(ax), by.dot(ay)));
    let (bu, bv) = (u * b.half.x, v * b.half.y);
    // a's axes in b's frame are the rows of (u v).
    let (ap, aq) = (Vec2::new(u.x, v.x) * a.half.x, Vec2::new(u.y, v.y) * a.half.y);
    #[inline(always)]
    fn excess(x: f64, y: f64, hx: f64, hy: f64) -> f64 {
        let ex = x.abs() - hx;
        let ey = y.abs() - hy;
        let ex = if ex > 0.0 { ex } else { 0.0 };
        let ey = if ey > 0.0 { ey } else { 0.0 };
        ex * ex + ey * ey
    }
    let mut best2 = f64::INFINITY;
    let mut which = (false, Vec2::ZERO); // (a corner?, the corner in the other box's frame)
    for (sx, sy) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
        let (x, y) = (ta.x + sx * bu.x + sy * bv.x, ta.y + sx * bu.y + sy * bv.y);
        let e = excess(x, y, a.half.x, a.half.y);
        if e < best2 {
            best2 = e;
            which = (false, Vec2::new(x, y));
        }
        let (x, y) = (-tb.x + sx * ap.x + sy * aq.x, -tb.y + sx * ap.y + sy * aq.y);
        let e = excess(x, y, b.half.x, b.half.y);
        if e < best2 {
            best2 = e;
            which = (true, Vec2::new(x, y));
        }
    }
    let best = best2.sqrt();
    let (on_footprint, on_solid) = match which {
        (false, c) => (a.world(c.clamp(-a.half, a.half)), a.world(c)),
        (true, c) => (b.world(c), b.world(c.clamp(-b.half, b.half))),
    };
    if best > prediction {
        return None;
    }
    let gap = on_footprint - on_solid;
    let away = if best > 0.0 { gap / gap.length() } else { -n };
    let away = if away.is_finite() { away } else { -n };
    Some(Contact { distance: best, on_footprint, on_solid, away })
}
