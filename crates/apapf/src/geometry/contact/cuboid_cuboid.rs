//! Footprint box to obstacle box: four separating axes, then eight vertex clamps.

use super::{beyond, overlap, Contact, OrientedBox, Separation};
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

/// [`contact`]'s distance and direction alone, without the witness points: what the
/// repulsive force (eq. 2) needs. Where the corner lies across the face, the direction
/// is the face's normal itself and the distance that corner's excess over the face
/// (the contact's distance, bit for bit); a corner facing a corner gives the direction
/// from the corner's offset in the box frame, divided by the distance, instead of the
/// difference of the two world points normalised (the same vector up to rounding,
/// `separation_is_the_contacts`).
#[inline]
pub(super) fn separation(a: &OrientedBox, b: &OrientedBox, prediction: f64) -> Option<Separation> {
    let near = nearest(a, b, prediction, true)?;
    let n = near.n;
    let Some((on_a, c, best2)) = near.corner else {
        return Some(Separation { distance: near.s, away: -n });
    };
    if near.across {
        // One excess only (the corner is within the face's extent), so its square root
        // is the excess itself.
        let e = if near.k & 1 == 0 {
            c.x.abs() - if on_a { b.half.x } else { a.half.x }
        } else {
            c.y.abs() - if on_a { b.half.y } else { a.half.y }
        };
        let distance = if e > 0.0 { e } else { 0.0 };
        if distance > prediction {
            return None;
        }
        return Some(Separation { distance, away: -n });
    }
    let best = best2.sqrt();
    if best > prediction {
        return None;
    }
    // The offset from the clamped corner to the corner, in the frame of the box it
    // was clamped to; from the footprint towards the solid for a corner of b.
    let (frame, offset) = if on_a { (b, c - c.clamp(-b.half, b.half)) } else { (a, c.clamp(-a.half, a.half) - c) };
    let away = frame.direction_to_world(offset) * (1.0 / best);
    let away = if best > 0.0 && away.is_finite() { away } else { -n };
    Some(Separation { distance: best, away })
}

/// The nearest feature pair of two boxes: the separation `s` along the axis `k` of
/// largest separation (`n`, from a towards b), and unless they overlap the nearest
/// corner (`on_a`: a corner of a, in b's frame; else a corner of b, in a's frame) with
/// its squared excess, and whether it lies across the face.
struct Nearest {
    s: f64,
    k: usize,
    n: Vec2,
    corner: Option<(bool, Vec2, f64)>,
    across: bool,
}

/// [`contact`], with (`across`) or without the shortcut of a corner that lies across
/// the face of the axis of largest separation (without: all eight corners, the
/// reference the shortcut is tested against).
#[inline(always)]
fn contact_with(a: &OrientedBox, b: &OrientedBox, prediction: f64, across: bool) -> Option<Contact> {
    let near = nearest(a, b, prediction, across)?;
    let (s, k, n) = (near.s, near.k, near.n);
    let Some((on_a, c, best2)) = near.corner else {
        // Overlap: depth = the smallest overlap of the projections (SAT).
        return Some(if k < 2 { overlap(s, n, b.support(-n), false) } else { overlap(s, n, a.support(n), true) });
    };
    let best = best2.sqrt();
    let (on_footprint, on_solid) = if on_a {
        (b.world(c), b.world(c.clamp(-b.half, b.half)))
    } else {
        (a.world(c.clamp(-a.half, a.half)), a.world(c))
    };
    if best > prediction {
        return None;
    }
    let gap = on_footprint - on_solid;
    let away = if best > 0.0 { gap / gap.length() } else { -n };
    let away = if away.is_finite() { away } else { -n };
    Some(Contact { distance: best, on_footprint, on_solid, away })
}

/// The separating axes, then the nearest corner (see [`Nearest`]); `None` when the
/// separation alone is beyond `prediction`.
#[inline(always)]
fn nearest(a: &OrientedBox, b: &OrientedBox, prediction: f64, across: bool) -> Option<Nearest> {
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
        return Some(Nearest { s, k, n, corner: None, across: false });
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
    Some(Nearest { s, k, n, corner: Some((which.0, which.1, best2)), across: across.is_some() })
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

        /// The lean form gives the contact's distance (bit for bit but for rounding at
        /// a subnormal excess) and its direction within rounding, for separated,
        /// touching and overlapping pairs, boxes nearly parallel a third of the time
        /// (where the face case is common); a footprint far from the origin makes the
        /// world points' rounding show in the contact's direction.
        #[test]
        fn separation_is_the_contacts(
            x in -12.0f64..12.0, y in -12.0f64..12.0, th in -4.0f64..4.0,
            hx in 0.1f64..4.0, hy in 0.1f64..3.0,
            bth in -4.0f64..4.0, parallel in 0u8..3, bx in 0.05f64..6.0, by in 0.05f64..6.0,
            far in prop_oneof![Just(0.0), Just(1000.0)], prediction in -1.0f64..20.0,
        ) {
            let a = oriented(x + far, y - far, th, hx, hy);
            let bth = if parallel == 0 { th + 1e-15 * bth } else { bth };
            let b = oriented(1.0 + far, -2.0 - far, bth, bx, by);
            match (separation(&a, &b, prediction), contact(&a, &b, prediction)) {
                (Some(f), Some(r)) => {
                    prop_assert!((f.distance - r.distance).abs() <= 1e-12 * (1.0 + r.distance.abs()),
                        "{} vs {}", f.distance, r.distance);
                    prop_assert!((f.away.length() - 1.0).abs() <= 1e-12, "{:?}", f.away);
                    // The contact's direction is a difference of world points, so its
                    // rounding grows with the coordinates over the distance.
                    let tolerance = 1e-12 + 1e-15 * (1.0 + far) / r.distance.abs().max(1e-300);
                    prop_assert!((f.away - r.away).length() <= tolerance, "{:?} vs {:?} at {}", f.away, r.away, r.distance);
                }
                (None, None) => {}
                (f, r) => prop_assert!(false, "{:?} vs {:?}", f, r),
            }
        }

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
