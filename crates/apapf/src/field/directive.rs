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
    /// Builds the force for a polyline; zero-length segments are skipped.
    /// Returns None if the path has no segment of positive length.
    pub fn new(path: &[Vec2]) -> Option<Self> {
        let mut f = DirectiveForce { starts: vec![], ends: vec![], inv_len: vec![], units: vec![] };
        for w in path.windows(2) {
            let d = w[1] - w[0];
            let len = d.length();
            if len > 1e-9 && len.is_finite() {
                f.starts.push(w[0]);
                f.ends.push(w[1]);
                f.inv_len.push(1.0 / len);
                f.units.push(d / len);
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

    /// The directive force at `s` (eq. 4): a unit vector.
    pub fn at(&self, s: Vec2) -> Vec2 {
        self.units[self.nearest_segment(s)]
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
    fn degenerate_paths_are_rejected() {
        assert!(DirectiveForce::new(&[vec2(1.0, 1.0)]).is_none());
        assert!(DirectiveForce::new(&[vec2(1.0, 1.0), vec2(1.0, 1.0)]).is_none());
    }
}
