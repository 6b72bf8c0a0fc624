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
    grid: MidpointGrid,
}

/// Uniform grid over the segments' midpoints, for an exact pruned search of eq. 5.
///
/// Since `|s - a| + |s - b| >= 2 |s - m|` (m the midpoint), eq. 3 gives
/// `d(s, l_i) >= 2 |s - m_i| / len_i >= 2 |s - m_i| / max_len`: once every cell
/// within distance `g` of `s` has been visited, no unvisited segment can beat a best
/// distance below `2 g / max_len`.
#[derive(Clone, Debug, PartialEq)]
struct MidpointGrid {
    origin: Vec2,
    cell: f64,
    nx: usize,
    ny: usize,
    /// Segments of cell `c` (row-major, `iy * nx + ix`) are
    /// `segments[cell_start[c]..cell_start[c + 1]]`, in increasing index order.
    cell_start: Vec<u32>,
    segments: Vec<u32>,
    max_len: f64,
    /// Largest absolute coordinate of the grid, for the rounding margin.
    scale: f64,
}

/// Points this many rings or more outside the grid use the linear scan: the
/// segments are then all at similar distances and pruning saves little.
const MAX_OUTSIDE_RINGS: i64 = 8;

/// Largest square (in grid cells) [`DirectiveForce::nearest_segment_from`] searches
/// before it leaves the point to the ring search.
pub const MAX_HINT_CELLS: usize = 36;

/// Most pieces one prior-path segment is cut into by [`DirectiveForce::subdivided`]
/// (100 km at 1 m pieces).
pub const MAX_PIECES_PER_SEGMENT: usize = 100_000;

impl MidpointGrid {
    fn new(starts: &[Vec2], ends: &[Vec2]) -> Self {
        let n = starts.len();
        let mids: Vec<Vec2> = starts.iter().zip(ends).map(|(&a, &b)| (a + b) * 0.5).collect();
        let max_len = starts.iter().zip(ends).map(|(&a, &b)| (b - a).length()).fold(0.0, f64::max);
        let lo = mids.iter().fold(Vec2::splat(f64::INFINITY), |m, &p| m.min(p));
        let hi = mids.iter().fold(Vec2::splat(f64::NEG_INFINITY), |m, &p| m.max(p));
        let extent = hi - lo;
        // Cells about one segment long, but not more than ~32 per segment.
        let max_cells = (32 * n).max(1024) as f64;
        let mut cell = max_len.max(1e-9);
        if ((extent.x / cell).floor() + 1.0) * ((extent.y / cell).floor() + 1.0) > max_cells {
            cell = cell.max((extent.x * extent.y / max_cells).sqrt()).max(extent.x.max(extent.y) / max_cells);
        }
        let nx = ((extent.x / cell).floor() as usize + 1).max(1);
        let ny = ((extent.y / cell).floor() as usize + 1).max(1);
        let cell_of = |p: Vec2| {
            let ix = (((p.x - lo.x) / cell).floor().max(0.0) as usize).min(nx - 1);
            let iy = (((p.y - lo.y) / cell).floor().max(0.0) as usize).min(ny - 1);
            iy * nx + ix
        };
        let mut cell_start = vec![0u32; nx * ny + 1];
        for &m in &mids {
            cell_start[cell_of(m) + 1] += 1;
        }
        for c in 0..nx * ny {
            cell_start[c + 1] += cell_start[c];
        }
        let mut fill = cell_start.clone();
        let mut segments = vec![0u32; n];
        for (i, &m) in mids.iter().enumerate() {
            let c = cell_of(m);
            segments[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        let scale = lo.abs().max(hi.abs()).max_element() + extent.max_element();
        MidpointGrid { origin: lo, cell, nx, ny, cell_start, segments, max_len, scale }
    }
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
    /// At most [`MAX_PIECES_PER_SEGMENT`] pieces per segment (longer pieces beyond).
    pub fn subdivided(path: &[Vec2], max_segment: f64) -> Option<Self> {
        let (mut starts, mut ends, mut inv_len, mut units) = (vec![], vec![], vec![], vec![]);
        for w in path.windows(2) {
            let d = w[1] - w[0];
            let len = d.length();
            if !(len > 1e-9 && len.is_finite()) {
                continue;
            }
            // Capped: a hostile vertex 1e62 m away must not ask for 1e62 pieces.
            let pieces = if max_segment.is_finite() && max_segment > 0.0 {
                ((len / max_segment).ceil().max(1.0) as usize).min(MAX_PIECES_PER_SEGMENT)
            } else {
                1
            };
            let unit = d / len;
            let piece = len / pieces as f64;
            for k in 0..pieces {
                let a = w[0] + d * (k as f64 / pieces as f64);
                let b = if k + 1 == pieces { w[1] } else { w[0] + d * ((k + 1) as f64 / pieces as f64) };
                starts.push(a);
                ends.push(b);
                inv_len.push(1.0 / piece);
                units.push(unit);
            }
        }
        if starts.is_empty() || starts.len() > u32::MAX as usize {
            return None;
        }
        let grid = MidpointGrid::new(&starts, &ends);
        Some(DirectiveForce { starts, ends, inv_len, units, grid })
    }

    pub fn segment_count(&self) -> usize {
        self.starts.len()
    }

    /// Elliptic distance of eq. 3 from `s` to segment `i`.
    #[inline]
    pub fn elliptic_distance(&self, s: Vec2, i: usize) -> f64 {
        ((s - self.starts[i]).length() + (s - self.ends[i]).length()) * self.inv_len[i]
    }

    /// Index of the nearest segment (eq. 5); ties go to the later segment, so a
    /// vehicle on a vertex is directed onward.
    ///
    /// Visits the midpoint grid in rings around `s` and stops once the bound of
    /// [`MidpointGrid`] rules out every unvisited segment (with a margin for
    /// rounding), so the result is the linear scan's, bit for bit.
    pub fn nearest_segment(&self, s: Vec2) -> usize {
        let g = &self.grid;
        if !(s.x.is_finite() && s.y.is_finite()) {
            return self.nearest_segment_linear(s);
        }
        let fx = ((s.x - g.origin.x) / g.cell).floor();
        let fy = ((s.y - g.origin.y) / g.cell).floor();
        let (nx, ny) = (g.nx as i64, g.ny as i64);
        let limit = (nx + ny + MAX_OUTSIDE_RINGS) as f64;
        if !(fx.abs() <= limit && fy.abs() <= limit) {
            return self.nearest_segment_linear(s);
        }
        let (cx, cy) = (fx as i64, fy as i64);
        let outside = |c: i64, n: i64| (-c).max(c - (n - 1)).max(0);
        let first_ring = outside(cx, nx).max(outside(cy, ny));
        if first_ring > MAX_OUTSIDE_RINGS {
            return self.nearest_segment_linear(s);
        }
        // Absolute rounding margin on distances (m) and relative one on eq. 3.
        let margin = 1e-9 * (1.0 + g.scale + s.abs().max_element());
        let mut best = usize::MAX;
        let mut best_d = f64::INFINITY;
        let visit_cell = |ix: i64, iy: i64, best: &mut usize, best_d: &mut f64| {
            let c = (iy * nx + ix) as usize;
            for &i in &g.segments[g.cell_start[c] as usize..g.cell_start[c + 1] as usize] {
                let i = i as usize;
                let d = self.elliptic_distance(s, i);
                // The linear scan's tie rule: the later segment wins.
                if d < *best_d || (d == *best_d && i > *best) {
                    *best_d = d;
                    *best = i;
                }
            }
        };
        let mut k = first_ring;
        loop {
            // Ring k: cells at Chebyshev distance k from (cx, cy), clipped to the grid.
            let (x0, x1) = ((cx - k).max(0), (cx + k).min(nx - 1));
            let (y0, y1) = ((cy - k).max(0), (cy + k).min(ny - 1));
            for iy in [cy - k, cy + k] {
                if (0..ny).contains(&iy) {
                    for ix in x0..=x1 {
                        visit_cell(ix, iy, &mut best, &mut best_d);
                    }
                }
                if k == 0 {
                    break;
                }
            }
            for ix in [cx - k, cx + k] {
                if k > 0 && (0..nx).contains(&ix) {
                    for iy in (cy - k + 1).max(y0)..=(cy + k - 1).min(y1) {
                        visit_cell(ix, iy, &mut best, &mut best_d);
                    }
                }
            }
            if cx - k <= 0 && cy - k <= 0 && cx + k >= nx - 1 && cy + k >= ny - 1 {
                break; // every cell visited
            }
            // Every unvisited midpoint lies outside the square of rings 0..=k.
            let left = g.origin.x + (cx - k) as f64 * g.cell;
            let right = g.origin.x + (cx + k + 1) as f64 * g.cell;
            let bottom = g.origin.y + (cy - k) as f64 * g.cell;
            let top = g.origin.y + (cy + k + 1) as f64 * g.cell;
            let gap = (s.x - left).min(right - s.x).min(s.y - bottom).min(top - s.y) - margin;
            if best != usize::MAX && 2.0 * gap / g.max_len > best_d * (1.0 + 1e-9) {
                break;
            }
            k += 1;
        }
        if best == usize::MAX {
            self.nearest_segment_linear(s)
        } else {
            best
        }
    }

    /// [`Self::nearest_segment`] started from a guess: `hint` (and the segment after
    /// it) give an upper bound `d*` on eq. 5's minimum, and by the bound of
    /// [`MidpointGrid`] only segments whose midpoint lies within `d* max_len / 2` of
    /// `s` can reach it, so only the grid cells that square meets are searched. A
    /// rollout passes the previous step's segment: the car moves half a metre a step,
    /// so `d*` is the minimum or close to it and the square covers a few cells instead
    /// of the ring search's nine or more. The result does not depend on `hint`: it is
    /// the linear scan's, bit for bit (ties included), whatever the guess (a margin
    /// covers rounding; the cell of a point is a monotone function of its coordinates,
    /// so the square's cells contain every midpoint within it). A far point (a square
    /// of more than [`MAX_HINT_CELLS`] cells), a non-finite one or a hint out of range
    /// use the ring search.
    pub fn nearest_segment_from(&self, s: Vec2, hint: usize) -> usize {
        let n = self.starts.len();
        if hint >= n || !(s.x.is_finite() && s.y.is_finite()) {
            return self.nearest_segment(s);
        }
        let g = &self.grid;
        let mut best = hint;
        let mut best_d = self.elliptic_distance(s, hint);
        if hint + 1 < n {
            let d = self.elliptic_distance(s, hint + 1);
            if d <= best_d {
                best_d = d;
                best = hint + 1;
            }
        }
        let margin = 1e-9 * (1.0 + g.scale + s.abs().max_element());
        let reach = best_d * (1.0 + 1e-9) * 0.5 * g.max_len * (1.0 + 1e-9) + margin;
        if !reach.is_finite() {
            return self.nearest_segment(s);
        }
        // Truncation instead of `floor` (a library call on baseline x86-64): both are
        // monotone, and they differ only on (-1, 0), where the clamps below make the
        // lower ends equal and the truncated upper end at most one cell wider, so the
        // square's cells still contain every midpoint within it.
        let cell_x = |x: f64| ((x - g.origin.x) / g.cell) as i64;
        let cell_y = |y: f64| ((y - g.origin.y) / g.cell) as i64;
        let (nx, ny) = (g.nx as i64, g.ny as i64);
        let x0 = cell_x(s.x - reach).max(0);
        let x1 = cell_x(s.x + reach).min(nx - 1);
        let y0 = cell_y(s.y - reach).max(0);
        let y1 = cell_y(s.y + reach).min(ny - 1);
        if x1 < x0 || y1 < y0 {
            return best; // no midpoint within reach: nothing can match the guess
        }
        if (x1 - x0 + 1).saturating_mul(y1 - y0 + 1) > MAX_HINT_CELLS as i64 {
            return self.nearest_segment(s);
        }
        let (x0, x1, y0, y1) = (x0 as usize, x1 as usize, y0 as usize, y1 as usize);
        for iy in y0..=y1 {
            let row = iy * g.nx;
            // The cells of one row are contiguous in `segments`.
            let cells = &g.segments[g.cell_start[row + x0] as usize..g.cell_start[row + x1 + 1] as usize];
            for &i in cells {
                let i = i as usize;
                // The guess and its successor are measured already; the result is the
                // least (distance, later index) pair, whatever the order of the visits.
                if i.wrapping_sub(hint) < 2 {
                    continue;
                }
                let d = self.elliptic_distance(s, i);
                // The linear scan's tie rule: the later segment wins.
                if d < best_d || (d == best_d && i > best) {
                    best_d = d;
                    best = i;
                }
            }
        }
        best
    }

    /// Eq. 5 by a scan over all segments: the reference [`Self::nearest_segment`]
    /// must agree with, and its fallback far from the path.
    fn nearest_segment_linear(&self, s: Vec2) -> usize {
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
        self.converging_from(s, lateral_length, usize::MAX).0
    }

    /// As [`Self::converging_at`], with the nearest segment found by
    /// [`Self::nearest_segment_from`] from `hint` (the same segment, so the same
    /// force); also returns that segment, the hint for the next point.
    pub fn converging_from(&self, s: Vec2, lateral_length: f64, hint: usize) -> (Vec2, usize) {
        let i = self.nearest_segment_from(s, hint);
        (self.converging_to(s, lateral_length, i), i)
    }

    /// The offset `e` back to the segment is the part of `start - s` across the
    /// segment's direction `t` (whatever the nearest point, it differs from the start
    /// by a multiple of `t`), so with `w = e.(t_perp) / lateral_length` the vector
    /// `t + e / lateral_length` is `t + w t_perp`, of length `sqrt(1 + w^2)`: one square
    /// root and one division. Within rounding of normalising the projection's offset
    /// (`converging_is_the_projections`).
    fn converging_to(&self, s: Vec2, lateral_length: f64, i: usize) -> Vec2 {
        let t = self.units[i];
        if !(lateral_length > 0.0 && lateral_length.is_finite()) {
            return t;
        }
        let across = t.perp();
        let w = (self.starts[i] - s).dot(across) / lateral_length;
        let v = (t + across * w) * (1.0 / (1.0 + w * w).sqrt());
        if v.is_finite() {
            v
        } else {
            t
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::vec2;
    use proptest::prelude::*;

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

    /// Small-integer coordinates make exact ties (a point on a vertex, a path that
    /// doubles back over itself) common, so the tie rule is exercised too.
    fn lattice_path() -> impl Strategy<Value = Vec<Vec2>> {
        prop::collection::vec((-20i32..20, -20i32..20), 2..14)
            .prop_map(|v| v.into_iter().map(|(x, y)| vec2(x as f64, y as f64)).collect())
    }

    fn real_path() -> impl Strategy<Value = Vec<Vec2>> {
        prop::collection::vec((-300.0..300.0f64, -300.0..300.0f64), 2..14)
            .prop_map(|v| v.into_iter().map(|(x, y)| vec2(x, y)).collect())
    }

    fn agrees_with_linear_scan(path: &[Vec2], max_segment: f64, points: &[Vec2]) -> Result<(), TestCaseError> {
        let Some(f) = DirectiveForce::subdivided(path, max_segment) else { return Ok(()) };
        for &p in points.iter().chain(path).chain(&f.starts) {
            prop_assert_eq!(
                f.nearest_segment(p),
                f.nearest_segment_linear(p),
                "point {:?}, {} segments",
                p,
                f.segment_count()
            );
        }
        Ok(())
    }

    /// The warm-started search from every hint (and a few past the end) against the scan.
    fn hinted_agrees_with_linear_scan(path: &[Vec2], max_segment: f64, points: &[Vec2]) -> Result<(), TestCaseError> {
        let Some(f) = DirectiveForce::subdivided(path, max_segment) else { return Ok(()) };
        for &p in points.iter().chain(path).chain(&f.starts) {
            let want = f.nearest_segment_linear(p);
            let n = f.segment_count();
            let stride = (n / 8).max(1);
            let near = [want.saturating_sub(1), want, want + 1, n - 1, n, n + 1, usize::MAX];
            for hint in (0..n).step_by(stride).chain(near) {
                prop_assert_eq!(f.nearest_segment_from(p, hint), want, "point {:?}, hint {}", p, hint);
            }
            prop_assert_eq!(f.converging_from(p, 3.0, want).0, f.converging_at(p, 3.0));
        }
        Ok(())
    }

    /// Eq. 4 with the lateral pull as [`DirectiveForce::converging_to`] states it: the
    /// offset to the segment's nearest point, added and normalised.
    fn converging_by_projection(f: &DirectiveForce, s: Vec2, lateral_length: f64, i: usize) -> Vec2 {
        let t = f.units[i];
        let (_, q) = crate::geometry::point_segment_distance(s, f.starts[i], f.ends[i]);
        let d = q - s;
        let v = t + (d - t * d.dot(t)) / lateral_length;
        v / v.length()
    }

    proptest! {
        /// Points near and far (up to 400 m) from random paths, lateral lengths from
        /// centimetres to the default's: the closed form is the projection's within
        /// rounding: both round the coordinates of the point and of the pieces (whose
        /// ends lie on the path's segment within its rounding), over the lateral length.
        #[test]
        fn converging_is_the_projections(
            path in real_path(),
            max_segment in prop_oneof![Just(f64::INFINITY), 0.5..20.0f64],
            points in prop::collection::vec((-400.0..400.0f64, -400.0..400.0f64), 1..20),
            lateral_length in prop_oneof![Just(3.0), 0.01..10.0f64],
        ) {
            let Some(f) = DirectiveForce::subdivided(&path, max_segment) else { return Ok(()) };
            let scale = path.iter().fold(0.0f64, |m, v| m.max(v.abs().max_element()));
            for p in points.into_iter().map(|(x, y)| vec2(x, y)).chain(f.starts.iter().map(|&a| a + vec2(0.3, -0.2))) {
                let i = f.nearest_segment(p);
                let (ours, reference) = (f.converging_to(p, lateral_length, i), converging_by_projection(&f, p, lateral_length, i));
                let size = p.abs().max_element() + 2.0 * scale;
                let tolerance = 1e-15 * (4.0 + size / lateral_length);
                prop_assert!((ours - reference).length() <= tolerance, "{:?} vs {:?} at {:?}", ours, reference, p);
                prop_assert!((ours.length() - 1.0).abs() <= 1e-15);
            }
        }

        #[test]
        fn hinted_search_is_the_linear_scan_on_lattices(
            path in lattice_path(),
            max_segment in prop_oneof![Just(f64::INFINITY), Just(1.0), Just(2.5), Just(5.0)],
            points in prop::collection::vec((-60i32..60, -60i32..60), 1..20),
        ) {
            let points: Vec<Vec2> = points.into_iter().map(|(x, y)| vec2(x as f64 * 0.5, y as f64 * 0.5)).collect();
            hinted_agrees_with_linear_scan(&path, max_segment, &points)?;
        }

        #[test]
        fn hinted_search_is_the_linear_scan_on_real_paths(
            path in real_path(),
            max_segment in prop_oneof![Just(f64::INFINITY), 0.5..20.0f64],
            points in prop::collection::vec((-400.0..400.0f64, -400.0..400.0f64), 1..20),
        ) {
            let points: Vec<Vec2> = points.into_iter().map(|(x, y)| vec2(x, y)).collect();
            hinted_agrees_with_linear_scan(&path, max_segment, &points)?;
        }

        #[test]
        fn pruned_search_is_the_linear_scan_on_lattices(
            path in lattice_path(),
            max_segment in prop_oneof![Just(f64::INFINITY), Just(1.0), Just(2.5), Just(5.0)],
            points in prop::collection::vec((-60i32..60, -60i32..60), 1..40),
        ) {
            let points: Vec<Vec2> = points.into_iter().map(|(x, y)| vec2(x as f64 * 0.5, y as f64 * 0.5)).collect();
            agrees_with_linear_scan(&path, max_segment, &points)?;
        }

        #[test]
        fn pruned_search_is_the_linear_scan_on_real_paths(
            path in real_path(),
            max_segment in prop_oneof![Just(f64::INFINITY), 0.5..20.0f64],
            points in prop::collection::vec((-1500.0..1500.0f64, -1500.0..1500.0f64), 1..40),
        ) {
            let points: Vec<Vec2> = points.into_iter().map(|(x, y)| vec2(x, y)).collect();
            agrees_with_linear_scan(&path, max_segment, &points)?;
        }
    }

    #[test]
    fn non_finite_points_fall_back_to_the_linear_scan() {
        let f = DirectiveForce::subdivided(&[vec2(0.0, 0.0), vec2(30.0, 0.0), vec2(30.0, 30.0)], 5.0).unwrap();
        for p in [vec2(f64::NAN, 0.0), vec2(f64::INFINITY, 1.0), vec2(1e300, -1e300)] {
            assert_eq!(f.nearest_segment(p), f.nearest_segment_linear(p), "{p:?}");
        }
    }

    #[test]
    fn degenerate_paths_are_rejected() {
        assert!(DirectiveForce::new(&[vec2(1.0, 1.0)]).is_none());
        assert!(DirectiveForce::new(&[vec2(1.0, 1.0), vec2(1.0, 1.0)]).is_none());
    }
}
