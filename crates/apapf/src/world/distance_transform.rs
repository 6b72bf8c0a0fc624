//! Exact Euclidean distance transform of a raster, to the nearest blocked cell's
//! *square* rather than its centre, in linear time.
//!
//! Hand-written rather than taken from crates.io: the one maintained-looking crate
//! (`distance-transform` 0.1) measures centre to centre and works on whole images
//! only, while the clearance map needs the distance to the blocked squares (a lower
//! bound on the true clearance with no half-cell loss) and windows of a larger
//! raster (local updates).
//!
//! Method (Felzenszwalb & Huttenlocher, "Distance Transforms of Sampled Functions",
//! 2012). With `phi(t) = max(0, |t| - 1/2)^2` the squared distance from the centre
//! of cell `(c, r)` to the square of cell `(c', r')` is `phi(c - c') + phi(r - r')`,
//! which separates: a column pass finds the vertical offset `k` to the nearest
//! blocked cell (`phi` grows with `|k|`), then a row pass takes
//! `min_c' phi(c - c') + g(c')`. For `c' < c`, `phi(c - c') = ((c - 1/2) - c')^2`, and
//! for `c' > c` it is `((c + 1/2) - c')^2`: both are the lower envelope of the
//! parabolas `(x - c')^2 + g(c')` evaluated at half-integers, and evaluating the
//! "wrong" side only overestimates, so `D(c) = min(g(c), E(c - 1/2), E(c + 1/2))`.
//! Every value is a multiple of 1/4 below 2^50, hence exact in `f64`: the result does
//! not depend on the window it was computed in (local updates equal full rebuilds).

use rayon::prelude::*;

/// Vertical offset meaning "no blocked cell in this column".
const NO_BLOCK: u32 = u32::MAX;

/// A raster cell the transform reads: blocked or not.
pub(crate) trait Blocked: Copy + Sync {
    fn blocked(self) -> bool;
}

impl Blocked for bool {
    fn blocked(self) -> bool {
        self
    }
}

/// A coverage count: blocked when any obstacle meets the cell.
impl Blocked for u16 {
    fn blocked(self) -> bool {
        self > 0
    }
}

/// Columns per task of the column pass: a strip's offsets (`rows x STRIP` of them)
/// stay in cache between its two sweeps.
const STRIP: usize = 64;

/// Squared distances (in cell widths squared) from every cell centre of a
/// `cols x rows` raster to the nearest blocked cell, for the rows `first_row ..`
/// that `out` holds (`out` is `stride` entries per row). Row `r` of the raster is
/// `raster[r * raster_stride..][..cols]`. `emit(row, distances, out_row)` is called
/// once per output row. Both passes run in parallel (rayon: strips of columns, then
/// rows); each strip and each row is computed alone, so the result does not depend
/// on the thread count. Distances beyond `limit` (squared, in cells squared) may be
/// reported as `inf`: a column whose nearest blocked cell is farther than that
/// cannot bring any cell below the limit, so its parabola is left out (most of
/// them, in open space).
#[allow(clippy::too_many_arguments)]
pub(crate) fn squared_distances<B: Blocked, T: Send>(
    cols: usize,
    rows: usize,
    limit: f64,
    raster: &[B],
    raster_stride: usize,
    out: &mut [T],
    stride: usize,
    first_row: usize,
    emit: impl Fn(usize, &[f64], &mut [T]) + Sync,
) {
    if cols == 0 || rows == 0 || stride == 0 {
        return;
    }
    if let Some(reach) = tap_reach(limit) {
        // Offsets past the reach all mean "too far"; they saturate at `reach + 1`.
        let far = u8::try_from(reach + 1).expect("the tap reach is below 255");
        let strips = column_pass(cols, rows, raster, raster_stride, far);
        // Row pass, short reach: the minimum over the few columns that can matter.
        // `table[off] = phi(off)` up to the reach, `inf` beyond; exact in f32 (a
        // multiple of 1/4 at most `limit`, far below 2^22).
        let mut table = [f32::INFINITY; 256];
        for (d, t) in table.iter_mut().enumerate().take(reach + 1) {
            *t = phi(d) as f32;
        }
        let taps = &table[..=reach];
        let lanes = cols.div_ceil(TAP_LANES) * TAP_LANES;
        let strips = &strips;
        out.par_chunks_mut(stride).enumerate().for_each_init(
            || (vec![f32::INFINITY; lanes + 2 * reach], vec![0.0; lanes]),
            |(g, row), (k, sink)| {
                let r = first_row + k;
                if r >= rows {
                    return;
                }
                for (gs, strip) in g[reach..reach + cols].chunks_mut(STRIP).zip(strips) {
                    let w = gs.len();
                    for (gc, &off) in gs.iter_mut().zip(&strip[r * w..(r + 1) * w]) {
                        *gc = table[usize::from(off)];
                    }
                }
                min_over_taps(g, taps, row);
                emit(r, &row[..cols], sink);
            },
        );
        return;
    }
    let strips = column_pass(cols, rows, raster, raster_stride, NO_BLOCK);
    let strips = &strips;
    // Row pass: lower envelope of parabolas, evaluated at the half-integers.
    out.par_chunks_mut(stride).enumerate().for_each_init(
        || RowScratch::new(cols),
        |scratch, (k, sink)| {
            let r = first_row + k;
            if r >= rows {
                return;
            }
            let RowScratch { g, out: row, half, apex, from } = scratch;
            for (gs, strip) in g.chunks_mut(STRIP).zip(strips) {
                let w = gs.len();
                for (gc, &off) in gs.iter_mut().zip(&strip[r * w..(r + 1) * w]) {
                    let v = phi(off as usize);
                    *gc = if v > limit || off == NO_BLOCK { f64::INFINITY } else { v };
                }
            }
            lower_envelope_at_half_integers(g, apex, from, half);
            for (c, o) in row.iter_mut().enumerate() {
                *o = g[c].min(half[c]).min(half[c + 1]);
            }
            emit(r, row, sink);
        },
    );
}

/// A vertical offset in cells, saturating at a given "too far" value.
trait Offset: Copy + Ord + Send + Sync {
    const ZERO: Self;
    fn step(self, far: Self) -> Self;
}

impl Offset for u8 {
    const ZERO: Self = 0;
    fn step(self, far: Self) -> Self {
        self.saturating_add(1).min(far)
    }
}

impl Offset for u32 {
    const ZERO: Self = 0;
    fn step(self, far: Self) -> Self {
        self.saturating_add(1).min(far)
    }
}

/// Column pass: the offset to the nearest blocked cell below, then the nearer of
/// that and the one above, saturating at `far`. Strip `s` holds columns
/// `s * STRIP ..` as `rows x width`, row-major; strips run in parallel, each alone.
fn column_pass<B: Blocked, O: Offset>(
    cols: usize,
    rows: usize,
    raster: &[B],
    raster_stride: usize,
    far: O,
) -> Vec<Vec<O>> {
    (0..cols.div_ceil(STRIP))
        .into_par_iter()
        .map(|s| {
            let (c0, w) = (s * STRIP, STRIP.min(cols - s * STRIP));
            let src = |r: usize| &raster[r * raster_stride + c0..r * raster_stride + c0 + w];
            let mut strip = vec![far; w * rows];
            for (v, b) in strip[..w].iter_mut().zip(src(0)) {
                *v = if b.blocked() { O::ZERO } else { far };
            }
            for r in 1..rows {
                let (below, here) = strip[(r - 1) * w..(r + 1) * w].split_at_mut(w);
                for ((v, b), &p) in here.iter_mut().zip(src(r)).zip(below.iter()) {
                    // Both sides computed, then one selected: the loop vectorises.
                    let up = p.step(far);
                    *v = if b.blocked() { O::ZERO } else { up };
                }
            }
            for r in (0..rows - 1).rev() {
                let (here, above) = strip[r * w..(r + 2) * w].split_at_mut(w);
                for (v, &a) in here.iter_mut().zip(above.iter()) {
                    *v = (*v).min(a.step(far));
                }
            }
            strip
        })
        .collect()
}

/// `phi(d) = max(0, d - 1/2)^2`: the squared distance along one axis from a cell
/// centre to the square of the cell `d` cells away (exact in `f64`).
fn phi(d: usize) -> f64 {
    let t = (d as f64 - 0.5).max(0.0);
    t * t
}

/// Largest reach (in cells along a row) that [`min_over_taps`] serves: its work
/// grows with the reach, the lower envelope's does not. On the clearance bench a
/// reach of 12 (25 taps) took about half the envelope's time for the row pass, and
/// a reach of 38 (paper-city's map) was about even, so the envelope keeps the
/// longer reaches.
const MAX_TAP_REACH: usize = 32;

/// Cells computed together by [`min_over_taps`] (its vector width, in registers).
const TAP_LANES: usize = 16;

/// The largest `d` with `phi(d) <= limit`, when it is at most [`MAX_TAP_REACH`]:
/// only the columns that close can bring a cell within the limit (`None` for a
/// negative or NaN limit too).
fn tap_reach(limit: f64) -> Option<usize> {
    (0..=MAX_TAP_REACH).take_while(|&d| phi(d) <= limit).last().filter(|&d| phi(d + 1) > limit)
}

/// `row[c] = min_{|d| <= reach} phi(d) + g[reach + c + d]` with `taps[d] = phi(d)`:
/// the row pass by its definition (`g` holds `reach` cells of `inf` either side and
/// its middle is padded with `inf` to a whole number of [`TAP_LANES`]). Sums are of
/// multiples of 1/4 far below 2^22, so exact in `f32`.
fn min_over_taps(g: &[f32], taps: &[f32], row: &mut [f64]) {
    let reach = taps.len() - 1;
    // `a < b ? a : b`, which is one vector instruction (no NaN can occur here).
    let lesser = |a: f32, b: f32| if a < b { a } else { b };
    for (k, out) in row.chunks_exact_mut(TAP_LANES).enumerate() {
        let centre = reach + k * TAP_LANES;
        let mut acc: [f32; TAP_LANES] = g[centre..centre + TAP_LANES].try_into().expect("one chunk");
        for (d, &p) in taps.iter().enumerate().skip(1) {
            let left = &g[centre - d..centre - d + TAP_LANES];
            let right = &g[centre + d..centre + d + TAP_LANES];
            for ((a, &l), &r) in acc.iter_mut().zip(left).zip(right) {
                *a = lesser(*a, lesser(l, r) + p);
            }
        }
        for (o, &a) in out.iter_mut().zip(&acc) {
            *o = f64::from(a);
        }
    }
}

/// Buffers of one row of the row pass (one set per worker).
struct RowScratch {
    g: Vec<f64>,
    out: Vec<f64>,
    half: Vec<f64>,
    apex: Vec<usize>,
    from: Vec<f64>,
}

impl RowScratch {
    fn new(cols: usize) -> Self {
        RowScratch {
            g: vec![0.0; cols],
            out: vec![0.0; cols],
            half: vec![0.0; cols + 1],
            apex: Vec::with_capacity(cols),
            from: Vec::with_capacity(cols + 1),
        }
    }
}

/// `half[i] = min_j (i - 1/2 - j)^2 + g[j]` for `i` in `0..=g.len()` (inf when every `g` is inf).
fn lower_envelope_at_half_integers(g: &[f64], apex: &mut Vec<usize>, from: &mut Vec<f64>, half: &mut [f64]) {
    apex.clear();
    from.clear();
    for (q, &gq) in g.iter().enumerate() {
        if !gq.is_finite() {
            continue;
        }
        let qf = q as f64;
        loop {
            let Some(&p) = apex.last() else {
                apex.push(q);
                from.push(f64::NEG_INFINITY);
                break;
            };
            let pf = p as f64;
            // Where the parabola of q starts to lie below the one of p.
            let s = ((gq + qf * qf) - (g[p] + pf * pf)) / (2.0 * (qf - pf));
            if s <= *from.last().expect("one boundary per apex") {
                apex.pop();
                from.pop();
                continue;
            }
            apex.push(q);
            from.push(s);
            break;
        }
    }
    if apex.is_empty() {
        half.fill(f64::INFINITY);
        return;
    }
    let mut k = 0;
    for (i, h) in half.iter_mut().enumerate() {
        let x = i as f64 - 0.5;
        while k + 1 < apex.len() && from[k + 1] < x {
            k += 1;
        }
        let d = x - apex[k] as f64;
        *h = d * d + g[apex[k]];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Squared distance from each centre to the nearest blocked square, by brute force.
    fn brute(cols: usize, rows: usize, blocked: &[bool]) -> Vec<f64> {
        let axis = |t: isize| {
            let d = (t.unsigned_abs() as f64 - 0.5).max(0.0);
            d * d
        };
        let mut out = vec![f64::INFINITY; cols * rows];
        for r in 0..rows {
            for c in 0..cols {
                for rb in 0..rows {
                    for cb in 0..cols {
                        if blocked[rb * cols + cb] {
                            let d = axis(c as isize - cb as isize) + axis(r as isize - rb as isize);
                            out[r * cols + c] = out[r * cols + c].min(d);
                        }
                    }
                }
            }
        }
        out
    }

    fn transform_capped(cols: usize, rows: usize, blocked: &[bool], limit: f64) -> Vec<f64> {
        let mut got = vec![f64::NAN; cols * rows];
        squared_distances(cols, rows, limit, blocked, cols, &mut got, cols, 0, |_, row, sink| {
            sink.copy_from_slice(row)
        });
        got
    }

    fn transform(cols: usize, rows: usize, blocked: &[bool]) -> Vec<f64> {
        transform_capped(cols, rows, blocked, f64::INFINITY)
    }

    #[test]
    fn a_limit_changes_nothing_below_it() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (cols, rows) = (40, 30);
        let blocked: Vec<bool> = (0..cols * rows).map(|_| rng.random::<f64>() < 0.01).collect();
        let full = transform(cols, rows, &blocked);
        let capped = transform_capped(cols, rows, &blocked, 9.0);
        for (a, b) in full.iter().zip(&capped) {
            assert!(if *a <= 9.0 { a == b } else { *b > 9.0 }, "{a} vs {b}");
        }
    }

    proptest! {
        #[test]
        fn equals_brute_force_on_random_rasters(
            cols in 1usize..14, rows in 1usize..14, density in 0.0f64..0.6, seed in any::<u64>()
        ) {
            use rand::{RngExt, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let blocked: Vec<bool> = (0..cols * rows).map(|_| rng.random::<f64>() < density).collect();
            prop_assert_eq!(transform(cols, rows, &blocked), brute(cols, rows, &blocked));
        }
    }

    proptest! {
        /// Both row passes (a few taps for short limits, the lower envelope for long
        /// ones) give the exact distance at or below the limit and something above
        /// it otherwise.
        #[test]
        fn a_capped_transform_is_exact_up_to_its_limit(
            cols in 1usize..70, rows in 1usize..12, density in 0.0f64..0.3, seed in any::<u64>(),
            limit in prop_oneof![0.0f64..40.0, 900.0f64..1300.0, Just(0.25), Just(2.25), Just(6.25)],
        ) {
            use rand::{RngExt, SeedableRng};
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
            let blocked: Vec<bool> = (0..cols * rows).map(|_| rng.random::<f64>() < density).collect();
            let want = brute(cols, rows, &blocked);
            let got = transform_capped(cols, rows, &blocked, limit);
            for (i, (a, b)) in want.iter().zip(&got).enumerate() {
                prop_assert!(if *a <= limit { a.to_bits() == b.to_bits() } else { *b > limit }, "cell {i}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn the_tap_reach_is_the_farthest_column_within_the_limit() {
        assert_eq!(tap_reach(0.0), Some(0));
        assert_eq!(tap_reach(0.25), Some(1));
        assert_eq!(tap_reach(2.2), Some(1));
        assert_eq!(tap_reach(2.25), Some(2));
        assert_eq!(tap_reach(f64::INFINITY), None);
        assert_eq!(tap_reach(f64::NAN), None);
        assert_eq!(tap_reach(phi(MAX_TAP_REACH)), Some(MAX_TAP_REACH));
        assert_eq!(tap_reach(phi(MAX_TAP_REACH + 1)), None);
    }

    #[test]
    fn strips_of_columns_join_exactly_and_any_thread_count_gives_the_same_values() {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        // Three strips, the last one partial.
        let (cols, rows) = (2 * STRIP + 9, 13);
        let blocked: Vec<bool> = (0..cols * rows).map(|_| rng.random::<f64>() < 0.02).collect();
        let want = brute(cols, rows, &blocked);
        // An unlimited transform (the lower envelope) and a short one (taps).
        for limit in [f64::INFINITY, 20.0] {
            let one = transform_capped(cols, rows, &blocked, limit);
            let exact = |(a, b): (&f64, &f64)| if *b <= limit { a.to_bits() == b.to_bits() } else { *a > limit };
            assert!(one.iter().zip(&want).all(exact), "limit {limit}");
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let got = pool.install(|| transform_capped(cols, rows, &blocked, limit));
                assert!(got.iter().zip(&one).all(|(a, b)| a.to_bits() == b.to_bits()), "{threads} threads, {limit}");
            }
        }
    }

    #[test]
    fn one_blocked_cell_gives_the_distance_to_its_square() {
        let (cols, rows) = (5, 3);
        let mut blocked = vec![false; cols * rows];
        blocked[cols + 2] = true;
        let d = transform(cols, rows, &blocked);
        assert_eq!(d[cols + 2], 0.0);
        assert_eq!(d[cols + 3], 0.25, "a neighbour's centre is half a cell from the square");
        assert_eq!(d[4], 1.5 * 1.5 + 0.25);
        assert!(transform(2, 2, &[false; 4]).iter().all(|v| v.is_infinite()));
    }
}
