//! Shortening a cell route on the clearance map while keeping its clearance.
//!
//! A segment is *visible* at clearance `need` when samples every quarter cell along
//! it all have a clearance bound ([`ClearanceMap::clearance_bound`], a proven lower
//! bound) of at least `need + s/8`: every point of the segment is within `s/8` of a
//! sample, so the disc of radius `need` swept along it is free. No world query is
//! made, so a shortcut costs a few hundred array reads.

use crate::geometry::{point_segment_distance, Vec2};
use crate::world::ClearanceMap;

/// True if the disc of radius `need` swept from `a` to `b` is free by the map's bound.
pub fn visible(map: &ClearanceMap, a: Vec2, b: Vec2, need: f64) -> bool {
    let step = 0.25 * map.cell();
    let len = (b - a).length();
    let n = (len / step).ceil().max(1.0) as usize;
    (0..=n).all(|k| {
        let p = a + (b - a) * (k as f64 / n as f64);
        map.clearance_bound(p).is_some_and(|v| v >= need + 0.5 * step)
    })
}

/// String pulling: from each kept vertex, the route goes straight to the farthest
/// later vertex that stays visible (all intermediate ones too) at the clearance the
/// route had there. `need(i, j)` is the clearance a shortcut from vertex `i` to `j`
/// must keep; vertices whose shortcut fails are kept, so the result is a
/// subsequence of `points` with the same ends.
/// Returns the indices of the kept vertices.
pub fn pull_string(map: &ClearanceMap, points: &[Vec2], need: impl Fn(usize, usize) -> f64) -> Vec<usize> {
    if points.len() <= 2 {
        return (0..points.len()).collect();
    }
    let mut out = vec![0];
    let mut i = 0;
    while i + 1 < points.len() {
        let mut j = i + 1;
        while j + 1 < points.len() && visible(map, points[i], points[j + 1], need(i, j + 1)) {
            j += 1;
        }
        out.push(j);
        i = j;
    }
    out
}

/// Tightens a pulled string: greedy pulling keeps a corner where the route first
/// bent, so each interior vertex slides along either neighbouring segment as far as
/// the shortcut it opens stays visible at `need[k]` (bisection, to 1/256 of the
/// segment), whichever is shorter. Every move shortens the polyline.
pub fn tighten(map: &ClearanceMap, points: &mut [Vec2], need: &[f64]) {
    for k in 1..points.len().saturating_sub(1) {
        let (prev, v, next) = (points[k - 1], points[k], points[k + 1]);
        let slide = |toward: Vec2, keep: Vec2| {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..8 {
                let mid = 0.5 * (lo + hi);
                if visible(map, v + (toward - v) * mid, keep, need[k]) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            v + (toward - v) * lo
        };
        let length = |p: Vec2| (p - prev).length() + (next - p).length();
        let back = slide(prev, next);
        let ahead = slide(next, prev);
        let best = if length(back) <= length(ahead) { back } else { ahead };
        if length(best) < length(v) {
            points[k] = best;
        }
    }
}

/// Eases the corners of `points` for a car of turning radius `turn`: each interior
/// vertex turning by `theta` is replaced by the two tangent points of an arc of
/// radius `turn` (at `turn * tan(theta / 2)` along each side, at most a third of
/// either side), joined by a chord, when the chord is visible at `need`. The
/// directive force then turns the car before the corner, not at it.
pub fn ease_corners(map: &ClearanceMap, points: &[Vec2], turn: f64, need: f64) -> Vec<Vec2> {
    if points.len() < 3 {
        return points.to_vec();
    }
    let mut out = vec![points[0]];
    for k in 1..points.len() - 1 {
        let (a, v, b) = (points[k - 1], points[k], points[k + 1]);
        let (u, w) = (v - a, b - v);
        let (lu, lw) = (u.length(), w.length());
        if lu <= 0.0 || lw <= 0.0 {
            continue;
        }
        let theta = (u.dot(w) / (lu * lw)).clamp(-1.0, 1.0).acos();
        let cut = (turn * (0.5 * theta).tan()).min(lu / 3.0).min(lw / 3.0);
        if theta < 1e-3 || cut <= 0.5 * map.cell() {
            out.push(v);
            continue;
        }
        let (p, q) = (v - u * (cut / lu), v + w * (cut / lw));
        // The pieces before p and after q lie on the input's (free) segments.
        if visible(map, p, q, need) {
            out.push(p);
            out.push(q);
        } else {
            out.push(v);
        }
    }
    out.push(*points.last().expect("at least three points"));
    out
}

/// Fraction of `route`'s length (sampled every `step` m) within `distance` of `other`.
pub fn overlap(route: &[Vec2], other: &[Vec2], distance: f64, step: f64) -> f64 {
    let mut near = 0usize;
    let mut total = 0usize;
    for s in route.windows(2) {
        let n = ((s[1] - s[0]).length() / step).ceil().max(1.0) as usize;
        for k in 0..n {
            let p = s[0] + (s[1] - s[0]) * (k as f64 / n as f64);
            total += 1;
            if other.windows(2).any(|o| point_segment_distance(p, o[0], o[1]).0 <= distance) {
                near += 1;
            }
        }
    }
    if total == 0 {
        1.0
    } else {
        near as f64 / total as f64
    }
}
