//! Shortening a cell route on the clearance map while keeping its clearance.
//!
//! A segment is *visible* at clearance `need` when a walk along it finds it free by
//! the map's clearance bound ([`ClearanceMap::clearance_bound`], a proven lower
//! bound): at a point with bound `v >= need + s/8`, every point within `v - need` of
//! it is free for a disc of radius `need` (the true clearance is 1-Lipschitz), so the
//! walk jumps that far. In open space a jump is several metres, in a tight corridor
//! an eighth of a cell. No world query is made. Where less than about half a cell
//! is left on each side the bound cannot see; [`Sight`] then asks the world.

use crate::geometry::{point_segment_distance, Vec2};
use crate::world::{ClearanceMap, World};

/// How the simplifier tells a free segment: by the map's bound ([`visible`]), and
/// where that cannot tell, by the world's exact check if one is given.
#[derive(Clone, Copy)]
pub struct Sight<'a> {
    pub map: &'a ClearanceMap,
    pub world: Option<&'a World>,
}

impl<'a> Sight<'a> {
    /// By the map's bound alone.
    pub fn map(map: &'a ClearanceMap) -> Self {
        Sight { map, world: None }
    }

    /// True if the disc of radius `need` swept from `a` to `b` is free.
    pub fn sees(&self, a: Vec2, b: Vec2, need: f64) -> bool {
        visible(self.map, a, b, need) || self.world.is_some_and(|w| !w.segment_collides(a, b, need))
    }
}

/// True if the disc of radius `need` swept from `a` to `b` is free by the map's bound.
pub fn visible(map: &ClearanceMap, a: Vec2, b: Vec2, need: f64) -> bool {
    let margin = 0.125 * map.cell();
    let len = (b - a).length();
    let mut t = 0.0;
    loop {
        let p = if len > 0.0 { a + (b - a) * (t / len) } else { a };
        match map.clearance_bound(p) {
            Some(v) if v >= need + margin => {
                if t >= len {
                    return true;
                }
                // `v - need >= margin`: the walk always advances.
                t = (t + (v - need)).min(len);
            }
            _ => return false,
        }
    }
}

/// String pulling: from each kept vertex, the route goes straight to a far later
/// vertex that is visible at the clearance the route had there. `need(i, j)` is the
/// clearance a shortcut from vertex `i` to `j` must keep. The far vertex is found by
/// galloping (steps of 1, 2, 4, ... while visible) and then bisection between the
/// last visible and the first hidden vertex, so a long straight run costs a
/// logarithmic number of checks instead of one per cell; every kept shortcut was
/// checked. The result is a subsequence of `points` with the same ends.
/// Returns the indices of the kept vertices.
pub fn pull_string(sight: Sight, points: &[Vec2], need: impl Fn(usize, usize) -> f64) -> Vec<usize> {
    if points.len() <= 2 {
        return (0..points.len()).collect();
    }
    let last = points.len() - 1;
    let sees = |i: usize, j: usize| sight.sees(points[i], points[j], need(i, j));
    let mut out = vec![0];
    let mut i = 0;
    while i < last {
        // `ok` is visible from `i` (a neighbour always counts); `bad` is not, or past the end.
        let mut ok = i + 1;
        let mut step = 1;
        let mut bad = loop {
            let j = ok + step;
            if j > last {
                break if sees(i, last) { last + 1 } else { last };
            }
            if !sees(i, j) {
                break j;
            }
            ok = j;
            step *= 2;
        };
        if bad == last + 1 {
            ok = last;
            bad = ok;
        }
        while bad > ok + 1 {
            let mid = ok + (bad - ok) / 2;
            if sees(i, mid) {
                ok = mid;
            } else {
                bad = mid;
            }
        }
        out.push(ok);
        i = ok;
    }
    out
}

/// Tightens a pulled string: greedy pulling keeps a corner where the route first
/// bent, so each interior vertex slides along either neighbouring segment as far as
/// the shortcut it opens stays visible at `need[k]` (bisection, to 1/256 of the
/// segment), whichever is shorter. Every move shortens the polyline.
pub fn tighten(sight: Sight, points: &mut [Vec2], need: &[f64]) {
    for k in 1..points.len().saturating_sub(1) {
        let (prev, v, next) = (points[k - 1], points[k], points[k + 1]);
        let slide = |toward: Vec2, keep: Vec2| {
            let (mut lo, mut hi) = (0.0, 1.0);
            for _ in 0..8 {
                let mid = 0.5 * (lo + hi);
                if sight.sees(v + (toward - v) * mid, keep, need[k]) {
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
pub fn ease_corners(sight: Sight, points: &[Vec2], turn: f64, need: f64) -> Vec<Vec2> {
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
        if theta < 1e-3 || cut <= 0.5 * sight.map.cell() {
            out.push(v);
            continue;
        }
        let (p, q) = (v - u * (cut / lu), v + w * (cut / lw));
        // The pieces before p and after q lie on the input's (free) segments.
        if sight.sees(p, q, need) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::world::{Bounds, Obstacle, World};

    #[test]
    fn pulling_keeps_only_corners_and_every_shortcut_is_visible() {
        // An L-shaped run of cell centres around a block: the string keeps vertices near
        // the corner, drops the straight runs, and each kept segment is visible.
        let w = World::new(
            Bounds::new(0.0, 0.0, 60.0, 60.0),
            vec![Obstacle::new(0, Shape::aabb_rect(vec2(10.0, 10.0), vec2(60.0, 60.0)))],
        )
        .unwrap();
        let map = ClearanceMap::new(&w, 0.25, 8.0).unwrap();
        let mut points: Vec<Vec2> = (0..=200).map(|k| vec2(5.0, 55.0 - 0.25 * k as f64)).collect();
        points.extend((1..=200).map(|k| vec2(5.0 + 0.25 * k as f64, 5.0)));
        let kept = pull_string(Sight::map(&map), &points, |_, _| 1.0);
        assert_eq!((kept[0], *kept.last().unwrap()), (0, points.len() - 1));
        assert!(kept.len() <= 4 && points[kept[1]].y < 12.0, "{kept:?}");
        for k in kept.windows(2) {
            assert!(visible(&map, points[k[0]], points[k[1]], 1.0), "{k:?}");
        }
        let open = pull_string(Sight::map(&map), &points[..201], |_, _| 1.0);
        assert_eq!(open, vec![0, 200], "a straight free run is one segment");
    }
}
