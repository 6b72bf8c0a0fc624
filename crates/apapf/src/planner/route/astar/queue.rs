//! Open lists of the cell search: keys are `u128`, `f`'s bits (`f >= 0`, so they
//! order as the numbers) above a cell index, and the smallest key comes out first.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A min-priority queue of keys.
pub(super) trait OpenList {
    fn push(&mut self, key: u128);
    fn pop(&mut self) -> Option<u128>;
}

impl OpenList for BinaryHeap<Reverse<u128>> {
    #[inline(always)]
    fn push(&mut self, key: u128) {
        BinaryHeap::push(self, Reverse(key));
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<u128> {
        BinaryHeap::pop(self).map(|Reverse(k)| k)
    }
}

/// The `f` part of a key.
#[inline(always)]
fn f_bits(key: u128) -> u64 {
    (key >> 32) as u64
}

/// Keys a bucket keeps room for once emptied.
const KEPT: usize = 1024;

/// `keys` emptied, with room for at most [`KEPT`] keys: each bucket would otherwise
/// keep the room of its own peak, and those peaks can add up to several times the
/// most keys held at once, where a binary heap keeps just that.
fn spare<T>(mut keys: Vec<T>) -> Vec<T> {
    keys.clear();
    keys.shrink_to(KEPT);
    keys
}

/// Buckets the ring holds at once (a power of two).
const RING: usize = 1024;
const WORDS: usize = RING / 64;

/// Bucket indices stop here, so `cur + RING` cannot overflow (keys that far up share
/// the last bucket, which keeps the order).
const TOP_BUCKET: f64 = (1u64 << 52) as f64;

/// The bucket of `key` at `per_unit` buckets per unit of `f`.
#[inline(always)]
fn bucket(key: u128, per_unit: f64) -> u64 {
    // `f >= 0`; `min` keeps the index monotone and within `i64`, whose conversion is
    // one instruction (a `u64` one is several).
    (f64::from_bits(f_bits(key)) * per_unit).min(TOP_BUCKET) as i64 as u64
}

/// A bucket queue on `f`, for searches whose keys are (nearly) monotone: bucket `b`
/// holds the keys whose `f` lies in `[b, b + 1)` bucket widths. A push costs a
/// multiplication and a `Vec` push, and a key moves once, into a small binary heap,
/// when its bucket comes up; a radix heap on the `f` bits moves each key through
/// several buckets and scans each bucket for its least key.
///
/// The bucket index `trunc(f / width)` never decreases as `f` grows (a product by a
/// positive number and a truncation are both monotone under rounding), so every key
/// of a lower bucket is below every key of a higher one. `low` holds every key whose
/// bucket is at most `cur`, as a binary heap by the whole key; the ring holds buckets
/// `cur + 1 .. cur + RING`, and `overflow` the keys beyond. So a pop is always the
/// smallest key held, exactly as from one binary heap: ties in `f` come out by cell
/// index, and a key pushed below the last popped one (a rounding step of the
/// heuristic) goes to `low` and still comes out next.
#[derive(Clone, Debug)]
pub(super) struct BucketQueue {
    /// Buckets per unit of `f`.
    per_unit: f64,
    /// The bucket `low` was last filled from.
    cur: u64,
    low: BinaryHeap<Reverse<u128>>,
    /// Slot `b % RING` holds bucket `b`, for `cur < b < cur + RING`.
    ring: Vec<Vec<Reverse<u128>>>,
    /// Bit `s` set when slot `s` is not empty.
    filled: [u64; WORDS],
    /// Keys of buckets `cur + RING` and beyond, and their least bucket.
    overflow: Vec<Reverse<u128>>,
    overflow_min: u64,
}

impl Default for BucketQueue {
    fn default() -> Self {
        BucketQueue {
            per_unit: 1.0,
            cur: 0,
            low: BinaryHeap::new(),
            ring: vec![Vec::new(); RING],
            filled: [0; WORDS],
            overflow: Vec::new(),
            overflow_min: u64::MAX,
        }
    }
}

impl BucketQueue {
    /// Empties the queue, keeping its buffers, with buckets `width` wide (`> 0`).
    pub(super) fn clear(&mut self, width: f64) {
        self.per_unit = 1.0 / width;
        self.cur = 0;
        self.low.clear();
        for w in 0..WORDS {
            while self.filled[w] != 0 {
                let s = w * 64 + self.filled[w].trailing_zeros() as usize;
                self.ring[s] = spare(std::mem::take(&mut self.ring[s]));
                self.filled[w] &= self.filled[w] - 1;
            }
        }
        self.overflow = spare(std::mem::take(&mut self.overflow));
        self.overflow_min = u64::MAX;
    }

    /// Puts `key` of bucket `b > cur` in the ring or the overflow.
    #[inline(always)]
    fn put_above(&mut self, key: u128, b: u64) {
        if b - self.cur < RING as u64 {
            let s = b as usize % RING;
            self.ring[s].push(Reverse(key));
            self.filled[s / 64] |= 1 << (s % 64);
        } else {
            self.overflow.push(Reverse(key));
            self.overflow_min = self.overflow_min.min(b);
        }
    }

    /// The least bucket in the ring, if any (all of them are above `cur`).
    fn next_filled(&self) -> Option<u64> {
        let start = (self.cur as usize + 1) % RING;
        let mut w = start / 64;
        let mut bits = self.filled[w] & (!0u64 << (start % 64));
        // One more word than the ring has: the first word again, below `start`.
        for _ in 0..=WORDS {
            if bits != 0 {
                let s = w * 64 + bits.trailing_zeros() as usize;
                return Some(self.cur + 1 + ((s + RING - start) % RING) as u64);
            }
            w = (w + 1) % WORDS;
            bits = self.filled[w];
        }
        None
    }

    /// With `low` empty, moves the least bucket held into it; false if none is.
    #[inline(never)]
    fn refill(&mut self) -> bool {
        loop {
            // Overflow keys now within the ring's reach go in first, so the least
            // filled slot is the least bucket held.
            if !self.overflow.is_empty() && self.overflow_min - self.cur < RING as u64 {
                let (per_unit, cur) = (self.per_unit, self.cur);
                let (ring, filled) = (&mut self.ring, &mut self.filled);
                let mut least = u64::MAX;
                self.overflow.retain(|&Reverse(k)| {
                    let b = bucket(k, per_unit);
                    if b - cur < RING as u64 {
                        let s = b as usize % RING;
                        ring[s].push(Reverse(k));
                        filled[s / 64] |= 1 << (s % 64);
                        false
                    } else {
                        least = least.min(b);
                        true
                    }
                });
                self.overflow_min = least;
            }
            if let Some(b) = self.next_filled() {
                self.cur = b;
                let s = b as usize % RING;
                self.filled[s / 64] &= !(1 << (s % 64));
                let keys = std::mem::take(&mut self.ring[s]);
                // Trade buffers: the emptied heap's room goes to the slot.
                self.ring[s] = spare(std::mem::take(&mut self.low).into_vec());
                self.low = BinaryHeap::from(keys);
                return true;
            }
            if self.overflow.is_empty() {
                return false;
            }
            // Every overflow key is above `cur`: bring the least into reach.
            self.cur = self.overflow_min - 1;
        }
    }
}

impl OpenList for BucketQueue {
    #[inline(always)]
    fn push(&mut self, key: u128) {
        let b = bucket(key, self.per_unit);
        if b <= self.cur {
            self.low.push(Reverse(key));
        } else {
            self.put_above(key, b);
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<u128> {
        if let Some(Reverse(k)) = self.low.pop() {
            return Some(k);
        }
        if !self.refill() {
            return None;
        }
        self.low.pop().map(|Reverse(k)| k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Pushes and pops in any interleaving come out as from a binary heap: keys
        /// mostly at or above the last pop, some equal to it, some below it, some far
        /// above (the overflow), and clears in between, at any bucket width.
        #[test]
        fn pops_as_a_binary_heap_does(
            width in 0.001f64..1.0,
            ops in proptest::collection::vec((0u8..7, 0u32..4000, 0u32..50), 1..600),
        ) {
            let mut queue = BucketQueue::default();
            queue.clear(width);
            let mut heap: BinaryHeap<Reverse<u128>> = BinaryHeap::new();
            let mut last = 0.0f64;
            for (op, step, cell) in ops {
                if op == 0 {
                    let (a, b) = (OpenList::pop(&mut queue), OpenList::pop(&mut heap));
                    prop_assert_eq!(a, b);
                    if let Some(k) = a {
                        last = f64::from_bits(f_bits(k));
                    }
                    continue;
                }
                if op == 6 {
                    queue.clear(width);
                    heap.clear();
                    last = 0.0;
                    continue;
                }
                let step = f64::from(step);
                let f = match op {
                    1 => (last - step * 1e-4).max(0.0),
                    2 => last,
                    3 => last + step * 0.05,
                    _ => last + step * 1e-3,
                };
                let key = (u128::from(f.to_bits()) << 32) | u128::from(cell);
                OpenList::push(&mut queue, key);
                OpenList::push(&mut heap, key);
            }
            while let Some(b) = OpenList::pop(&mut heap) {
                prop_assert_eq!(OpenList::pop(&mut queue), Some(b));
            }
            prop_assert_eq!(OpenList::pop(&mut queue), None);
        }
    }
}
