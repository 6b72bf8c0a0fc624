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
    contact_with(a, b, prediction, true)
}

/// [`contact`], with (`across`) or without the shortcut of a corner that lies across
/// the face of the axis of largest separation (without: all eight corners, the
/// reference the shortcut is tested against).
#[inline(always)]
fn contact_with(a: &OrientedBox, b: &OrientedBox, prediction: f64, across: bool) -> Option<Contact> {
    let d = b.center - a.center;
    let (ax, ay, bx, by) = (a.axis, a.y_axis(), b.axis, b.y_axis());
    // b's axes in a's frame: u = (cos, sin) of the angle between them and v = u turned
    // by +90 degrees. `by.dot(ax)` is `-bx.dot(ay)` and `by.dot(ay)` is `bx.dot(ax)` bit
    // for bit (the same products, negated or swapped), so two dot products give all four.
    let (cos, sin) = (bx.dot(ax), bx.dot(ay));
    let (u, v) = (Vec2::new(cos, sin), Vec2::new(-sin, cos));
    let (c, s) = (cos.abs(), sin.abs());
    let ta = Vec2::new(d.dot(ax), d.dot(ay));
    let tb = Vec2::new(d.dot(bx), d.dot(by));
    // Separation along each axis: the gap between the two projections (negative: overlap).
    let seps = [
        ta.x.abs() - (a.half.x + b.half.x * c + b.half.y * s),
        ta.y.abs() - (a.half.y + b.half.x * s + b.half.y * c),
        tb.x.abs() - (b.half.x + a.half.x * c + a.half.y * s),
        tb.y.abs() - (b.half.y + a.half.x * s + a.half.y * c),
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
    // The corner of the other box nearest the face of the axis of largest separation:
    // when it lies across that face (within the face's extent), it is a closest point
    // and the distance is the separation itself (no pair can be closer than a
    // separation), so the other seven corners need no visit. Its distance is computed
    // as the loop below computes it, so only a near tie between two corners can make
    // the answers differ, by rounding (`the_corner_across_the_face_is_the_nearest`).
    // Otherwise (a corner faces a corner) the loop decides.
    let across = match k {
        _ if !across => None,
        0 => {
            let t = sign(ta.x);
            let (sx, sy) = (-sign(bu.x * t), -sign(bv.x * t));
            let (x, y) = (ta.x + sx * bu.x + sy * bv.x, ta.y + sx * bu.y + sy * bv.y);
            (y.abs() <= a.half.y).then_some((false, Vec2::new(x, y)))
        }
        1 => {
            let t = sign(ta.y);
            let (sx, sy) = (-sign(bu.y * t), -sign(bv.y * t));
            let (x, y) = (ta.x + sx * bu.x + sy * bv.x, ta.y + sx * bu.y + sy * bv.y);
            (x.abs() <= a.half.x).then_some((false, Vec2::new(x, y)))
        }
        2 => {
            let t = sign(tb.x);
            let (sx, sy) = (sign(ap.x * t), sign(aq.x * t));
            let (x, y) = (-tb.x + sx * ap.x + sy * aq.x, -tb.y + sx * ap.y + sy * aq.y);
            (y.abs() <= b.half.y).then_some((true, Vec2::new(x, y)))
        }
        _ => {
            let t = sign(tb.y);
            let (sx, sy) = (sign(ap.y * t), sign(aq.y * t));
            let (x, y) = (-tb.x + sx * ap.x + sy * aq.x, -tb.y + sx * ap.y + sy * aq.y);
            (x.abs() <= b.half.x).then_some((true, Vec2::new(x, y)))
        }
    };
    let (best2, which) = match across {
        Some((on_a, c)) => {
            let half = if on_a { b.half } else { a.half };
            (excess(c.x, c.y, half.x, half.y), (on_a, c))
        }
        None => {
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
            (best2, which)
        }
    };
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

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn oriented(x: f64, y: f64, theta: f64, hx: f64, hy: f64) -> OrientedBox {
        OrientedBox { center: Vec2::new(x, y), axis: Vec2::new(theta.cos(), theta.sin()), half: Vec2::new(hx, hy) }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 5000, ..ProptestConfig::default() })]

        /// The shortcut gives the eight corners' distance to within rounding, and the
        /// same direction; boxes nearly parallel (near ties between two corners) are
        /// drawn often.
        #[test]
        fn the_corner_across_the_face_is_the_nearest(
            x in -12.0f64..12.0, y in -12.0f64..12.0, th in -4.0f64..4.0,
            hx in 0.1f64..4.0, hy in 0.1f64..3.0,
            bth in -4.0f64..4.0, parallel in 0u8..3, bx in 0.05f64..6.0, by in 0.05f64..6.0,
        ) {
            let a = oriented(x, y, th, hx, hy);
            // A third of the obstacles parallel to the footprint, up to a rounding error.
            let bth = if parallel == 0 { th + 1e-15 * bth } else { bth };
            let b = oriented(1.0, -2.0, bth, bx, by);
            let fast = contact_with(&a, &b, 20.0, true);
            let full = contact_with(&a, &b, 20.0, false);
            match (fast, full) {
                (Some(f), Some(r)) => {
                    prop_assert!((f.distance - r.distance).abs() <= 1e-12 * (1.0 + r.distance.abs()),
                        "{} vs {}", f.distance, r.distance);
                    if r.distance > 1e-9 {
                        prop_assert!((f.away - r.away).length() <= 1e-6, "{:?} vs {:?}", f.away, r.away);
                    }
                }
                (None, None) => {}
                (f, r) => prop_assert!(false, "{:?} vs {:?}", f, r),
            }
        }
    }
}
