//! Sampling regions for the elliptic limit (paper section III, Fig. 3).
//!
//! After iteration k found a path of length `l_k`, every point of any path no longer
//! than `l_k` satisfies `|p - start| + |p - goal| <= l_k`, so the next iteration
//! samples only in `C_{k+1} = C_k ∩ E_k`, with `C_0` the world bounds and `E_k` the
//! ellipse with foci start and goal and major axis `l_k`. The same region, with the
//! best cost as major axis, is Informed RRT*'s informed set in the plane.

use crate::geometry::Vec2;
use crate::world::Bounds;
use rand::{Rng, RngExt};

/// Ellipse with foci `f1`, `f2` and major axis (sum of focal distances) `major_axis`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipse {
    pub f1: Vec2,
    pub f2: Vec2,
    pub major_axis: f64,
}

impl Ellipse {
    /// The ellipse of points whose focal distances sum to at most `major_axis`. A
    /// major axis below the focal distance (rounding of a straight path) is raised to it.
    pub fn new(f1: Vec2, f2: Vec2, major_axis: f64) -> Self {
        Ellipse { f1, f2, major_axis: major_axis.max((f2 - f1).length()) }
    }

    pub fn center(&self) -> Vec2 {
        (self.f1 + self.f2) * 0.5
    }

    /// Semi-major axis `a = l / 2`.
    pub fn semi_major(&self) -> f64 {
        0.5 * self.major_axis
    }

    /// Semi-minor axis `b = sqrt(a^2 - c^2)`, `c` half the focal distance.
    pub fn semi_minor(&self) -> f64 {
        let a = self.semi_major();
        let c = 0.5 * (self.f2 - self.f1).length();
        (a * a - c * c).max(0.0).sqrt()
    }

    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.semi_major() * self.semi_minor()
    }

    /// True if `p` is inside or on the ellipse (with a relative tolerance of 1e-12).
    pub fn contains(&self, p: Vec2) -> bool {
        (p - self.f1).length() + (p - self.f2).length() <= self.major_axis * (1.0 + 1e-12) + 1e-12
    }

    /// Axis-aligned box around the ellipse `(min, max)`.
    pub fn aabb(&self) -> (Vec2, Vec2) {
        let (a, b) = (self.semi_major(), self.semi_minor());
        let d = self.f2 - self.f1;
        let (cos, sin) = if d.length() > 0.0 { (d.x / d.length(), d.y / d.length()) } else { (1.0, 0.0) };
        let hx = ((a * cos).powi(2) + (b * sin).powi(2)).sqrt();
        let hy = ((a * sin).powi(2) + (b * cos).powi(2)).sqrt();
        let c = self.center();
        (c - Vec2::new(hx, hy), c + Vec2::new(hx, hy))
    }

    /// A point uniformly distributed in the ellipse: a uniform point of the unit disc
    /// (radius `sqrt(u)`), scaled by the semi-axes, rotated onto the focal axis.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Vec2 {
        let r = rng.random::<f64>().sqrt();
        let phi = std::f64::consts::TAU * rng.random::<f64>();
        let (x, y) = (r * phi.cos() * self.semi_major(), r * phi.sin() * self.semi_minor());
        let d = self.f2 - self.f1;
        let len = d.length();
        let (cos, sin) = if len > 0.0 { (d.x / len, d.y / len) } else { (1.0, 0.0) };
        self.center() + Vec2::new(cos * x - sin * y, sin * x + cos * y)
    }
}

/// Where a search samples: the bounds intersected with every ellipse added so far.
#[derive(Clone, Debug, PartialEq)]
pub struct SamplingRegion {
    bounds: Bounds,
    ellipses: Vec<Ellipse>,
}

/// Tries per sample before the region is declared (numerically) empty.
const MAX_REJECTIONS: usize = 10_000;

impl SamplingRegion {
    /// `C_0`: the whole bounds.
    pub fn new(bounds: Bounds) -> Self {
        SamplingRegion { bounds, ellipses: Vec::new() }
    }

    pub fn bounds(&self) -> &Bounds {
        &self.bounds
    }

    /// The ellipses intersected so far (confocal ones are merged, see [`Self::restrict`]).
    pub fn ellipses(&self) -> &[Ellipse] {
        &self.ellipses
    }

    /// The smallest major axis among ellipses with foci `f1`, `f2`, if any.
    pub fn major_axis_for(&self, f1: Vec2, f2: Vec2) -> Option<f64> {
        self.ellipses.iter().filter(|e| e.f1 == f1 && e.f2 == f2).map(|e| e.major_axis).reduce(f64::min)
    }

    /// `C_{k+1} = C_k ∩ E_k`. Ellipses with the same foci are nested, so only the one
    /// with the smallest major axis is kept; a larger one leaves the region unchanged.
    pub fn restrict(&mut self, ellipse: Ellipse) {
        if let Some(e) = self.ellipses.iter_mut().find(|e| e.f1 == ellipse.f1 && e.f2 == ellipse.f2) {
            e.major_axis = e.major_axis.min(ellipse.major_axis);
        } else {
            self.ellipses.push(ellipse);
        }
    }

    /// Back to `C_0` (e.g. after the world changed and the paths behind the ellipses collide).
    pub fn reset(&mut self) {
        self.ellipses.clear();
    }

    pub fn contains(&self, p: Vec2) -> bool {
        self.bounds.contains(p) && self.ellipses.iter().all(|e| e.contains(p))
    }

    /// A point uniformly distributed in the region: drawn uniformly in the smallest of
    /// the bounds and the ellipses (direct ellipse sampling) and rejected until it lies
    /// in all of them. `None` if `MAX_REJECTIONS` draws all fell outside.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Option<Vec2> {
        let bounds_area = self.bounds.width() * self.bounds.height();
        let smallest = self
            .ellipses
            .iter()
            .enumerate()
            .map(|(i, e)| (i, e.area()))
            .filter(|&(_, a)| a < bounds_area)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(i, _)| i);
        for _ in 0..MAX_REJECTIONS {
            let p = match smallest {
                Some(i) => self.ellipses[i].sample(rng),
                None => Vec2::new(
                    self.bounds.min[0] + rng.random::<f64>() * self.bounds.width(),
                    self.bounds.min[1] + rng.random::<f64>() * self.bounds.height(),
                ),
            };
            if self.contains(p) {
                return Some(p);
            }
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn ellipse_axes_and_aabb() {
        let e = Ellipse::new(vec2(-3.0, 0.0), vec2(3.0, 0.0), 10.0);
        assert_eq!(e.semi_major(), 5.0);
        assert!((e.semi_minor() - 4.0).abs() < 1e-12);
        let (lo, hi) = e.aabb();
        assert!((lo - vec2(-5.0, -4.0)).length() < 1e-12 && (hi - vec2(5.0, 4.0)).length() < 1e-12);
        assert!(e.contains(vec2(0.0, 4.0)) && !e.contains(vec2(0.0, 4.01)));
    }

    #[test]
    fn ellipse_samples_are_uniform() {
        // Uniform density: the fraction of samples in the inner ellipse scaled by 1/2
        // about the centre must be 1/4 of all samples.
        let e = Ellipse::new(vec2(10.0, 10.0), vec2(40.0, 50.0), 70.0);
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let n = 40_000;
        let mut inner = 0;
        let axis = (e.f2 - e.f1).normalize();
        for _ in 0..n {
            let p = e.sample(&mut rng) - e.center();
            let (u, v) = (p.dot(axis), p.perp_dot(axis));
            if (u / e.semi_major()).powi(2) + (v / e.semi_minor()).powi(2) <= 0.25 {
                inner += 1;
            }
        }
        let frac = inner as f64 / n as f64;
        assert!((frac - 0.25).abs() < 0.01, "{frac}");
    }

    #[test]
    fn confocal_restrictions_keep_the_smallest() {
        let mut r = SamplingRegion::new(Bounds::new(0.0, 0.0, 10.0, 10.0));
        let (a, b) = (vec2(1.0, 1.0), vec2(9.0, 9.0));
        r.restrict(Ellipse::new(a, b, 14.0));
        r.restrict(Ellipse::new(a, b, 16.0));
        assert_eq!(r.ellipses().len(), 1);
        assert_eq!(r.major_axis_for(a, b), Some(14.0));
        r.restrict(Ellipse::new(a, b, 12.0));
        assert_eq!(r.major_axis_for(a, b), Some(12.0));
    }
}
