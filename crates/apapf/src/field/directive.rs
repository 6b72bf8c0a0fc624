use crate::geometry::Vec2;

/// The directive force of a prior path (paper eq. 3-5): the unit vector of the
/// segment nearest to `s` under the elliptic distance
/// `d(s, l_i) = (|s - v_i^s| + |s - v_i^e|) / |v_i^e - v_i^s|` (eq. 3);
/// only the nearest segment contributes (eq. 5, Gamma).
#[derive(Clone, Debug, PartialEq)]
pub struct DirectiveForce {
    starts: Vec<Vec2>,
    ends: Vec<Vec2>,
    inv_len: Vec<f64>,
    units: Vec<Vec2>,
}

impl DirectiveForce {
    /// Builds the force for a polyline, exactly as given; zero-length segments are
    /// skipped. Returns None if the path has no segment of positive length.
    pub fn new(path: &[Vec2]) -> Option<Self> {
        Self::subdivided(path, f64::INFINITY)
    }

    /// Builds the force for the same polyline cut into pieces of at most
    /// `max_segment` metres. The geometry is unchanged, but eq. 3 divides by the
    /// segment length, which favours long segments: past a corner joining a long
    /// segment L to a short one l, the long one stays nearest (to first order) as
    /// long as L > 2 l, so the vehicle would be directed straight on. Equal short
    /// pieces put the region boundary on the corner's bisector (paper Fig. 2).
    pub fn subdivided(path: &[Vec2], max_segment: f64) -> Option<Self> {
        let mut f = DirectiveForce { starts: vec![], ends: vec![], inv_len: vec![], units: vec![] };
        for w in path.windows(2) {
            let d = w[1] - w[0];
            let len = d.length();
            if !(len > 1e-9 && len.is_finite()) {
                continue;
            }
            let pieces = if max_segment.is_finite() && max_segment > 0.0 { (len / max_segment).ceil().max(1.0) as usize } else { 1 };
            let unit = d / len;
            let piece = len / pieces as f64;
            for k in 0..pieces {
                let a = w[0] + d * (k as f64 / pieces as f64);
                let b = if k + 1 == pieces { w[1] } else { w[0] + d * ((k + 1) as f64 / pieces as f64) };
                f.starts.push(a);
                f.ends.push(b);
                f.inv_len.push(1.0 / piece);
                f.units.push(unit);
            }
        }
        if f.starts.is_empty() {
            None
        } else {
            Some(f)
        }
    }

    pub fn segment_count(&self) -> usize {
        self.starts.len()
    }

    /// Elliptic distance of eq. 3 from `s` to segment `i`.
    pub fn elliptic_distance(&self, s: Vec2, i: usize) -> f64 {
        ((s - self.starts[i]).length() + (s - self.ends[i]).length()) * self.inv_len[i]
    }

    /// Index of the nearest segment (eq. 5); ties go to the later segment, so a
    /// vehicle on a vertex is directed onward.
    pub fn nearest_segment(&self, s: Vec2) -> usize {
        let mut best = 0;
        let mut best_d = f64::INFINITY;
        for i in 0..self.starts.len() {
            let d = self.elliptic_distance(s, i);
            if d <= best_d {
                best_d = d;
                best = i;
            }
        }
        best
    }

    /// The directive force at `s` (eq. 4): the unit vector of the nearest segment.
    pub fn at(&self, s: Vec2) -> Vec2 {
        self.units[self.nearest_segment(s)]
    }

    /// Eq. 4 with a lateral pull: the unit vector of `t + e / lateral_length`,
    /// where `t` is the nearest segment's unit vector (eq. 4-5) and `e` the
    /// perpendicular offset from `s` back to that segment. On the path it equals
    /// eq. 4; off it, it steers back, which a car that cannot turn on the spot
    /// needs after every corner. `lateral_length <= 0` or infinite gives eq. 4.
    pub fn converging_at(&self, s: Vec2, lateral_length: f64) -> Vec2 {
        let i = self.nearest_segment(s);
        let t = self.units[i];
        if !(lateral_length > 0.0 && lateral_length.is_finite()) {
            return t;
        }
        let (_, q) = crate::geometry::point_segment_distance(s, self.starts[i], self.ends[i]);
        let d = q - s;
        let e = d - t * d.dot(t);
        let v = t + e / lateral_length;
        let n = v.length();
        if n > 1e-12 && n.is_finite() {
            v / n
        } else {
            t
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;

    #[test]
    fn nearest_segment_by_elliptic_distance() {
        let path = [vec2(0.0, 0.0), vec2(10.0, 0.0), vec2(10.0, 10.0)];
        let f = DirectiveForce::new(&path).unwrap();
        // On a segment the elliptic distance is exactly 1.
        assert!((f.elliptic_distance(vec2(5.0, 0.0), 0) - 1.0).abs() < 1e-12);
        assert_eq!(f.at(vec2(3.0, 1.0)), vec2(1.0, 0.0));
        assert_eq!(f.at(vec2(11.0, 6.0)), vec2(0.0, 1.0));
        assert_eq!(f.at(vec2(10.0, 0.0)), vec2(0.0, 1.0), "vertex: onward");
    }

    #[test]
    fn subdivision_switches_at_the_corner() {
        // Long segment then a short one turning left: eq. 3 on the raw path keeps the
        // long segment nearest just past the corner; the subdivided path switches.
        let path = [vec2(0.0, 0.0), vec2(200.0, 0.0), vec2(200.0, 40.0)];
        let past = vec2(202.0, 0.5);
        assert_eq!(DirectiveForce::new(&path).unwrap().at(past), vec2(1.0, 0.0));
        let f = DirectiveForce::subdivided(&path, 5.0).unwrap();
        assert_eq!(f.at(past), vec2(0.0, 1.0));
        assert_eq!(f.segment_count(), 40 + 8);
    }

    #[test]
    fn degenerate_paths_are_rejected() {
        assert!(DirectiveForce::new(&[vec2(1.0, 1.0)]).is_none());
        assert!(DirectiveForce::new(&[vec2(1.0, 1.0), vec2(1.0, 1.0)]).is_none());
    }
}
