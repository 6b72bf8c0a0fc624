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
/// most keys held at once, where a binary heap keeps just that. Big buckets are
/// drained rarely, so giving their room back costs little.
fn spare(mut keys: Vec<u128>) -> Vec<u128> {
    keys.clear();
    keys.shrink_to(KEPT);
    keys
}

/// A radix heap on the `f` bits, for searches whose keys are (nearly) monotone:
/// a push costs a leading-zero count and a `Vec` push, and a key moves between
/// buckets only a few times on its way out, where a binary heap sifts it through
/// `log n` levels twice.
///
/// Keys whose `f` is at most the last `f` taken out of the buckets wait in a small
/// binary heap, `low`, ordered by the whole key. Every other key sits in the bucket
/// of the highest bit in which its `f` differs from that last `f`; all of them are
/// above every key in `low`. So a pop is always the smallest key held, exactly as
/// from one binary heap: ties in `f` come out by cell index, and a key pushed
/// below the last popped one (a rounding step of the heuristic) still comes out
/// next instead of breaking the order.
#[derive(Clone, Debug)]
pub(super) struct RadixQueue {
    /// The `f` bits that bucket membership is measured from.
    last: u64,
    low: BinaryHeap<Reverse<u128>>,
    /// Bucket `b` holds keys whose `f ^ last` has its highest set bit at `b`.
    buckets: Vec<Vec<u128>>,
    /// Bit `b` set when bucket `b` is not empty.
    filled: u64,
}

impl Default for RadixQueue {
    fn default() -> Self {
        RadixQueue { last: 0, low: BinaryHeap::new(), buckets: vec![Vec::new(); 64], filled: 0 }
    }
}

impl RadixQueue {
    /// Empties the queue, keeping its buffers.
    pub(super) fn clear(&mut self) {
        self.last = 0;
        self.low.clear();
        while self.filled != 0 {
            let b = self.filled.trailing_zeros() as usize;
            self.buckets[b] = spare(std::mem::take(&mut self.buckets[b]));
            self.filled &= self.filled - 1;
        }
    }

    #[inline(always)]
    fn bucket(&self, f: u64) -> usize {
        63 - (f ^ self.last).leading_zeros() as usize
    }
}

impl OpenList for RadixQueue {
    #[inline(always)]
    fn push(&mut self, key: u128) {
        let f = f_bits(key);
        if f <= self.last {
            self.low.push(Reverse(key));
        } else {
            let b = self.bucket(f);
            self.buckets[b].push(key);
            self.filled |= 1 << b;
        }
    }

    #[inline(always)]
    fn pop(&mut self) -> Option<u128> {
        if let Some(Reverse(k)) = self.low.pop() {
            return Some(k);
        }
        if self.filled == 0 {
            return None;
        }
        // The lowest filled bucket holds the smallest `f`s: measure from the least,
        // which sends each key of the bucket to `low` or to a lower bucket.
        let b = self.filled.trailing_zeros() as usize;
        self.filled &= !(1 << b);
        let keys = std::mem::take(&mut self.buckets[b]);
        self.last = keys.iter().map(|&k| f_bits(k)).min().expect("a filled bucket");
        for &k in &keys {
            let f = f_bits(k);
            if f == self.last {
                self.low.push(Reverse(k));
            } else {
                let to = self.bucket(f);
                self.buckets[to].push(k);
                self.filled |= 1 << to;
            }
        }
        self.buckets[b] = spare(keys);
        self.low.pop().map(|Reverse(k)| k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Pushes and pops in any interleaving (keys mostly at or above the last pop,
        /// some below it) come out as from a binary heap.
        #[test]
        fn pops_as_a_binary_heap_does(ops in proptest::collection::vec((0u8..4, 0u64..2000, 0u32..50), 1..400)) {
            let mut radix = RadixQueue::default();
            let mut heap: BinaryHeap<Reverse<u128>> = BinaryHeap::new();
            let mut last = 0u64;
            for (op, step, cell) in ops {
                if op == 0 {
                    let (a, b) = (OpenList::pop(&mut radix), OpenList::pop(&mut heap));
                    prop_assert_eq!(a, b);
                    if let Some(k) = a {
                        last = f_bits(k);
                    }
                } else {
                    // Mostly at or above the last popped f (as A* pushes), now and then below it.
                    let f = if op == 1 { last.saturating_sub(step / 8) } else { last + step };
                    let key = (u128::from(f) << 32) | u128::from(cell);
                    OpenList::push(&mut radix, key);
                    OpenList::push(&mut heap, key);
                }
            }
            while let Some(b) = OpenList::pop(&mut heap) {
                prop_assert_eq!(OpenList::pop(&mut radix), Some(b));
            }
            prop_assert_eq!(OpenList::pop(&mut radix), None);
        }
    }
}
