//! Path simplification by shortcuts (paper Fig. 8d -> 8e): greedy line-of-sight
//! reduction to the farthest visible vertex, then optional random shortcuts between
//! points anywhere on the path. Every new segment is checked with
//! `World::segment_collides`, and a change is kept only if it makes the path shorter,
//! so the result never collides where the input did not and is never longer.

use crate::geometry::{polyline_length, Vec2};
use crate::world::World;
use rand::{Rng, RngExt};

/// Result of [`simplify_path`].
#[derive(Clone, Debug, PartialEq)]
pub struct Simplified {
    pub points: Vec<Vec2>,
    /// Number of `segment_collides` calls made.
    pub collision_checks: u64,
}

/// Removes consecutive duplicate points (zero-length segments).
fn dedup(points: &[Vec2]) -> Vec<Vec2> {
    let mut out: Vec<Vec2> = Vec::with_capacity(points.len());
    for &p in points {
        if !matches!(out.last(), Some(q) if (*q - p).length() <= 1e-12) {
            out.push(p);
        }
    }
    out
}

/// Greedy line-of-sight reduction: from each kept vertex, jump to the farthest later
/// vertex reachable by a free straight segment (the next vertex if none is).
pub fn line_of_sight_reduce(world: &World, points: &[Vec2], radius: f64, checks: &mut u64) -> Vec<Vec2> {
    let pts = dedup(points);
    if pts.len() <= 2 {
        return pts;
    }
    let mut out = vec![pts[0]];
    let mut i = 0;
    while i + 1 < pts.len() {
        let mut next = i + 1;
        for j in (i + 2..pts.len()).rev() {
            *checks += 1;
            if !world.segment_collides(pts[i], pts[j], radius) {
                next = j;
                break;
            }
        }
        out.push(pts[next]);
        i = next;
    }
    out
}

/// Point at arc length `s` along `points` (with `cum` the cumulative lengths), and
/// the index of the segment it lies on.
fn point_at(points: &[Vec2], cum: &[f64], s: f64) -> (usize, Vec2) {
    let seg = match cum.binary_search_by(|c| c.total_cmp(&s)) {
        Ok(i) => i.min(points.len() - 2),
        Err(i) => i.saturating_sub(1).min(points.len() - 2),
    };
    let len = cum[seg + 1] - cum[seg];
    let t = if len > 0.0 { ((s - cum[seg]) / len).clamp(0.0, 1.0) } else { 0.0 };
    (seg, points[seg] + (points[seg + 1] - points[seg]) * t)
}

/// `attempts` random shortcuts: two arc-length positions drawn uniformly, joined by a
/// straight segment when it is free and saves more than 1 mm.
pub fn random_shortcuts<R: Rng + ?Sized>(
    world: &World,
    points: &[Vec2],
    radius: f64,
    attempts: usize,
    rng: &mut R,
    checks: &mut u64,
) -> Vec<Vec2> {
    let mut pts = dedup(points);
    for _ in 0..attempts {
        if pts.len() < 3 {
            break;
        }
        let mut cum = Vec::with_capacity(pts.len());
        cum.push(0.0);
        for w in pts.windows(2) {
            cum.push(cum.last().unwrap() + (w[1] - w[0]).length());
        }
        let total = *cum.last().unwrap();
        let (mut s1, mut s2) = (rng.random::<f64>() * total, rng.random::<f64>() * total);
        if s1 > s2 {
            std::mem::swap(&mut s1, &mut s2);
        }
        let (i, a) = point_at(&pts, &cum, s1);
        let (j, b) = point_at(&pts, &cum, s2);
        if j <= i {
            continue; // same segment: nothing to gain
        }
        let saved = (s2 - s1) - (b - a).length();
        if saved <= 1e-3 {
            continue;
        }
        *checks += 1;
        if world.segment_collides(a, b, radius) {
            continue;
        }
        // a lies on segment i, b on segment j: keep pts[..=i], a, b, pts[j+1..].
        let mut next = Vec::with_capacity(pts.len());
        next.extend_from_slice(&pts[..=i]);
        next.push(a);
        next.push(b);
        next.extend_from_slice(&pts[j + 1..]);
        pts = dedup(&next);
    }
    pts
}

/// Shortcut simplification: line-of-sight reduction, then `random_attempts` random
/// shortcuts (seeded by `rng`), then a final line-of-sight pass. Returns the input
/// (deduplicated) if, through rounding, a step did not shorten it.
pub fn simplify_path<R: Rng + ?Sized>(
    world: &World,
    points: &[Vec2],
    radius: f64,
    random_attempts: usize,
    rng: &mut R,
) -> Simplified {
    let mut checks = 0;
    let original = dedup(points);
    let mut best = original.clone();
    let reduced = line_of_sight_reduce(world, &best, radius, &mut checks);
    if polyline_length(&reduced) <= polyline_length(&best) {
        best = reduced;
    }
    if random_attempts > 0 {
        let shortcut = random_shortcuts(world, &best, radius, random_attempts, rng, &mut checks);
        let shortcut = line_of_sight_reduce(world, &shortcut, radius, &mut checks);
        if polyline_length(&shortcut) <= polyline_length(&best) {
            best = shortcut;
        }
    }
    Simplified { points: best, collision_checks: checks }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{vec2, Shape};
    use crate::world::{Bounds, Obstacle};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn wall_world() -> World {
        World::new(
            Bounds::new(0.0, 0.0, 50.0, 50.0),
            vec![Obstacle::new(1, Shape::aabb_rect(vec2(20.0, 0.0), vec2(30.0, 30.0)))],
        )
        .unwrap()
    }

    #[test]
    fn zigzag_around_a_wall_becomes_two_segments() {
        let w = wall_world();
        let path: Vec<Vec2> = vec![
            vec2(5.0, 5.0),
            vec2(8.0, 20.0),
            vec2(12.0, 33.0),
            vec2(18.0, 36.0),
            vec2(25.0, 35.0),
            vec2(33.0, 36.0),
            vec2(40.0, 20.0),
            vec2(45.0, 5.0),
        ];
        let mut rng = ChaCha8Rng::seed_from_u64(0);
        let s = simplify_path(&w, &path, 1.0, 50, &mut rng);
        // The taut path around the wall's top corners (inflated by 1 m) is about 69.5 m
        // long; the zigzag is 84.0 m.
        let len = polyline_length(&s.points);
        assert!(len < 73.0, "{len} {:?}", s.points);
        assert!(s.points.len() <= 6, "{:?}", s.points);
        for seg in s.points.windows(2) {
            assert!(!w.segment_collides(seg[0], seg[1], 1.0));
        }
        assert_eq!(s.points.first(), path.first());
        assert_eq!(s.points.last(), path.last());
    }

    #[test]
    fn point_at_interpolates() {
        let pts = vec![vec2(0.0, 0.0), vec2(1.0, 0.0), vec2(1.0, 2.0)];
        let cum = vec![0.0, 1.0, 3.0];
        assert_eq!(point_at(&pts, &cum, 2.0), (1, vec2(1.0, 1.0)));
        assert_eq!(point_at(&pts, &cum, 0.5), (0, vec2(0.5, 0.0)));
        assert_eq!(point_at(&pts, &cum, 3.0), (1, vec2(1.0, 2.0)));
    }
}
