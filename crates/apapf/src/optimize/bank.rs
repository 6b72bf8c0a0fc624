//! Prior-path bank (paper section IV, Fig. 4): the paths the directive force can
//! follow, kept sorted by length, chosen by roulette wheel, invalidated when the
//! world changes.
//!
//! Choices the paper leaves open, made here:
//! - **Seed.** The bank starts with the one-segment path start -> goal, so APA-APF
//!   begins as naive APF. The seed is treated like any other path: it is kept unless
//!   an invalidation predicate holds for it (e.g. a world change makes it collide)
//!   or it is the longest path of a full bank. Because an empty bank would leave the
//!   planner without a directive force, a bank emptied by [`PriorPathBank::invalidate`]
//!   is re-seeded with the one-segment path (a fresh id), which restores the paper's
//!   "act like naive APF until a prior path is found".
//! - **Selection.** Path `i` of length `L_i` is chosen with probability
//!   `P_i = (1 / L_i) / sum_j (1 / L_j)` (lengths below 1e-9 m count as 1e-9 m).
//! - **Duplicates.** A path with the same vertices (each within 1e-9 m) as one in the
//!   bank is not added again.

use crate::error::{Error, Result};
use crate::geometry::{polyline_length, Vec2};
use crate::world::World;
use rand::{Rng, RngExt};

/// The paper's bank capacity (section V).
pub const DEFAULT_CAPACITY: usize = 100;

/// Lengths are floored at this for the 1/L selection weight.
const MIN_WEIGHT_LENGTH: f64 = 1e-9;

/// Stable id of a path in a bank, so a GA individual can refer to "path 17".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct PathId(pub u64);

impl std::fmt::Display for PathId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.0)
    }
}

/// A path in the bank.
#[derive(Clone, Debug, PartialEq)]
pub struct BankedPath {
    pub id: PathId,
    /// Polyline vertices (m).
    pub points: Vec<Vec2>,
    /// Polyline length (m).
    pub length: f64,
    /// True for the one-segment start -> goal seed.
    pub is_seed: bool,
}

impl BankedPath {
    /// Roulette-wheel weight `1 / L`.
    pub fn weight(&self) -> f64 {
        1.0 / self.length.max(MIN_WEIGHT_LENGTH)
    }
}

/// What [`PriorPathBank::insert`] did.
#[derive(Clone, Debug, PartialEq)]
pub enum Insertion {
    /// Added under `id`; `evicted` is the longest path, removed because the bank was full.
    Added { id: PathId, evicted: Option<BankedPath> },
    /// The bank already holds this path under the given id.
    Duplicate(PathId),
    /// The bank is full and the path is no shorter than its longest one.
    TooLong,
}

impl Insertion {
    /// The id of the path in the bank, if it is there.
    pub fn id(&self) -> Option<PathId> {
        match self {
            Insertion::Added { id, .. } | Insertion::Duplicate(id) => Some(*id),
            Insertion::TooLong => None,
        }
    }
}

/// A generator of prior paths (the "path generator" unit of Fig. 4). Any planner
/// that yields a polyline may serve; RRT with elliptic limits
/// ([`crate::planner::rrt::EllipticRrtSource`]) is the built-in one, and a closure
/// `FnMut(&World, Vec2, Vec2) -> Option<Vec<Vec2>>` works too.
pub trait PriorPathSource: Send {
    /// The next collision-free polyline from `start` to `goal` in `world`, or `None`
    /// if the source found none within its budget.
    fn next_path(&mut self, world: &World, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>>;
}

impl<F> PriorPathSource for F
where
    F: FnMut(&World, Vec2, Vec2) -> Option<Vec<Vec2>> + Send,
{
    fn next_path(&mut self, world: &World, start: Vec2, goal: Vec2) -> Option<Vec<Vec2>> {
        self(world, start, goal)
    }
}

/// The bank of prior paths, sorted by increasing length (ties: older first).
#[derive(Clone, Debug)]
pub struct PriorPathBank {
    start: Vec2,
    goal: Vec2,
    capacity: usize,
    paths: Vec<BankedPath>,
    next_id: u64,
}

fn check_point(field: &str, p: Vec2) -> Result<()> {
    if p.x.is_finite() && p.y.is_finite() {
        Ok(())
    } else {
        Err(Error::argument(
            field,
            format!("must be finite, got ({}, {})", crate::error::Num(p.x), crate::error::Num(p.y)),
        ))
    }
}

impl PriorPathBank {
    /// A bank of [`DEFAULT_CAPACITY`] paths seeded with the segment `start -> goal`.
    pub fn new(start: Vec2, goal: Vec2) -> Result<Self> {
        Self::with_capacity(start, goal, DEFAULT_CAPACITY)
    }

    /// A bank of `capacity` (>= 1) paths seeded with the segment `start -> goal`.
    pub fn with_capacity(start: Vec2, goal: Vec2, capacity: usize) -> Result<Self> {
        check_point("start", start)?;
        check_point("goal", goal)?;
        if capacity == 0 {
            return Err(Error::argument("capacity", "must be at least 1"));
        }
        let mut bank = PriorPathBank { start, goal, capacity, paths: Vec::with_capacity(capacity + 1), next_id: 0 };
        bank.seed();
        Ok(bank)
    }

    fn seed(&mut self) -> PathId {
        let id = PathId(self.next_id);
        self.next_id += 1;
        let points = vec![self.start, self.goal];
        let length = polyline_length(&points);
        let at = self.paths.partition_point(|p| p.length <= length);
        self.paths.insert(at, BankedPath { id, points, length, is_seed: true });
        id
    }

    /// Adds `points` (at least two finite vertices) in length order. When the bank is
    /// full the longest path is evicted, unless the new one is no shorter than it.
    pub fn insert(&mut self, points: Vec<Vec2>) -> Result<Insertion> {
        if points.len() < 2 {
            return Err(Error::argument("path", format!("needs at least 2 points, got {}", points.len())));
        }
        for (i, p) in points.iter().enumerate() {
            check_point(&format!("path[{i}]"), *p)?;
        }
        let length = polyline_length(&points);
        if let Some(dup) = self.paths.iter().find(|p| {
            p.points.len() == points.len() && p.points.iter().zip(&points).all(|(a, b)| (*a - *b).length() <= 1e-9)
        }) {
            return Ok(Insertion::Duplicate(dup.id));
        }
        if self.paths.len() >= self.capacity && self.paths.last().is_some_and(|l| length >= l.length) {
            return Ok(Insertion::TooLong);
        }
        let id = PathId(self.next_id);
        self.next_id += 1;
        let at = self.paths.partition_point(|p| p.length <= length);
        self.paths.insert(at, BankedPath { id, points, length, is_seed: false });
        let evicted = if self.paths.len() > self.capacity { self.paths.pop() } else { None };
        Ok(Insertion::Added { id, evicted })
    }

    /// Roulette-wheel choice with `P_i = (1 / L_i) / sum_j (1 / L_j)`; `None` only for an empty bank.
    pub fn select<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<&BankedPath> {
        let total: f64 = self.paths.iter().map(BankedPath::weight).sum();
        let mut ball = rng.random::<f64>() * total;
        for p in &self.paths {
            ball -= p.weight();
            if ball < 0.0 {
                return Some(p);
            }
        }
        self.paths.last()
    }

    /// The selection probability of every path, in bank order.
    pub fn probabilities(&self) -> Vec<(PathId, f64)> {
        let total: f64 = self.paths.iter().map(BankedPath::weight).sum();
        self.paths.iter().map(|p| (p.id, p.weight() / total)).collect()
    }

    /// Removes exactly the paths for which `collides(points)` holds (call it after a
    /// world change) and returns them in bank order. An emptied bank is re-seeded
    /// with the one-segment path (see the module docs).
    pub fn invalidate(&mut self, mut collides: impl FnMut(&[Vec2]) -> bool) -> Vec<BankedPath> {
        let (removed, kept): (Vec<_>, Vec<_>) =
            std::mem::take(&mut self.paths).into_iter().partition(|p| collides(&p.points));
        self.paths = kept;
        if self.paths.is_empty() {
            self.seed();
        }
        removed
    }

    /// [`Self::invalidate`] with the predicate "some segment, swept by a disc of
    /// `radius`, collides in `world`".
    pub fn invalidate_in(&mut self, world: &World, radius: f64) -> Vec<BankedPath> {
        self.invalidate(|pts| pts.windows(2).any(|s| world.segment_collides(s[0], s[1], radius)))
    }

    /// Asks `source` for up to `attempts` paths from the bank's start to its goal and
    /// inserts them; returns how many were added.
    pub fn fill_from(&mut self, source: &mut dyn PriorPathSource, world: &World, attempts: usize) -> usize {
        let mut added = 0;
        for _ in 0..attempts {
            if let Some(path) = source.next_path(world, self.start, self.goal) {
                if matches!(self.insert(path), Ok(Insertion::Added { .. })) {
                    added += 1;
                }
            }
        }
        added
    }

    /// Removes the path with `id`, if present.
    pub fn remove(&mut self, id: PathId) -> Option<BankedPath> {
        let i = self.paths.iter().position(|p| p.id == id)?;
        Some(self.paths.remove(i))
    }

    pub fn get(&self, id: PathId) -> Option<&BankedPath> {
        self.paths.iter().find(|p| p.id == id)
    }

    /// All paths, shortest first.
    pub fn paths(&self) -> &[BankedPath] {
        &self.paths
    }

    pub fn shortest(&self) -> Option<&BankedPath> {
        self.paths.first()
    }

    pub fn len(&self) -> usize {
        self.paths.len()
    }

    pub fn is_empty(&self) -> bool {
        self.paths.is_empty()
    }

    pub fn capacity(&self) -> usize {
        self.capacity
    }

    pub fn start(&self) -> Vec2 {
        self.start
    }

    pub fn goal(&self) -> Vec2 {
        self.goal
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    fn detour(h: f64) -> Vec<Vec2> {
        vec![vec2(0.0, 0.0), vec2(5.0, h), vec2(10.0, 0.0)]
    }

    #[test]
    fn starts_with_the_seed_segment() {
        let b = PriorPathBank::new(vec2(0.0, 0.0), vec2(10.0, 0.0)).unwrap();
        assert_eq!(b.len(), 1);
        let s = b.shortest().unwrap();
        assert!(s.is_seed && s.length == 10.0 && s.points == vec![vec2(0.0, 0.0), vec2(10.0, 0.0)]);
        assert_eq!(b.capacity(), DEFAULT_CAPACITY);
    }

    #[test]
    fn rejects_bad_input() {
        assert!(PriorPathBank::with_capacity(vec2(0.0, 0.0), vec2(1.0, 0.0), 0).is_err());
        assert!(PriorPathBank::new(vec2(f64::NAN, 0.0), vec2(1.0, 0.0)).is_err());
        let mut b = PriorPathBank::new(vec2(0.0, 0.0), vec2(10.0, 0.0)).unwrap();
        assert!(b.insert(vec![vec2(0.0, 0.0)]).is_err());
        let e = b.insert(vec![vec2(0.0, 0.0), vec2(f64::INFINITY, 1.0)]).unwrap_err();
        assert!(e.to_string().contains("path[1]"), "{e}");
    }

    #[test]
    fn duplicates_and_too_long_paths_are_not_added() {
        let mut b = PriorPathBank::with_capacity(vec2(0.0, 0.0), vec2(10.0, 0.0), 2).unwrap();
        let id = b.insert(detour(3.0)).unwrap().id().unwrap();
        assert_eq!(b.insert(detour(3.0)).unwrap(), Insertion::Duplicate(id));
        assert_eq!(b.insert(detour(4.0)).unwrap(), Insertion::TooLong);
        match b.insert(detour(1.0)).unwrap() {
            Insertion::Added { evicted: Some(e), .. } => assert_eq!(e.id, id),
            other => panic!("expected an eviction, got {other:?}"),
        }
    }

    #[test]
    fn emptied_bank_is_reseeded() {
        let mut b = PriorPathBank::new(vec2(0.0, 0.0), vec2(10.0, 0.0)).unwrap();
        let seed = b.shortest().unwrap().id;
        let removed = b.invalidate(|_| true);
        assert_eq!(removed.len(), 1);
        assert_eq!(removed[0].id, seed);
        assert_eq!(b.len(), 1);
        assert!(b.shortest().unwrap().is_seed && b.shortest().unwrap().id != seed);
    }
}
