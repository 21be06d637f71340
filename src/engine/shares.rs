//! The step's work split into fixed shares, one per thread.
//!
//! Share t is a contiguous range of the moving particles, the pair slots whose body
//! j is among them (slots are sorted by j, so these are contiguous too) and their
//! wall slots. Thread t works on share t in every phase of every step, so a
//! particle's state, force sums and contacts stay in the cache of one core. With
//! work stealing each phase handed the particles to whichever thread came first,
//! and on the 2-core machine writing a cache line that the other core had read
//! cost about as much as a contact (BENCHMARKS.md).

use std::marker::PhantomData;
use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Smallest number of items (contact slots or particles) a parallel loop or a
/// share of the step hands to one thread: below this the cost of sharing work
/// exceeds the work (a contact or a particle update takes tens of nanoseconds,
/// waking a worker on the 2-core machine tens of microseconds; 4096 ran the
/// 2,500-bubble bench scene 12 % faster at 2 threads than 1024, and made no
/// difference with 11,000 bubbles: BENCHMARKS.md).
pub const MIN_CHUNK: usize = 4096;

/// The least work per share, in items (see [`Shares::plan`]).
static MIN_SHARE_WORK: AtomicUsize = AtomicUsize::new(MIN_CHUNK);

/// Sets the least work a share of a step gets, in items (contact slots and
/// particles; default [`MIN_CHUNK`]). Small values split small scenes across the
/// threads: for tests of the parallel path, and for tuning on other machines.
/// The results do not depend on it.
pub fn set_min_share_work(items: usize) {
    MIN_SHARE_WORK.store(items.max(1), Ordering::Relaxed);
}

/// One thread's part of a step.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Share {
    /// Moving particles (indices).
    pub particles: Range<usize>,
    /// Pair slots whose body j is in `particles`.
    pub pair_slots: Range<usize>,
    /// Wall slots of `particles`.
    pub wall_slots: Range<usize>,
}

/// The shares of this step, in particle order.
#[derive(Debug, Default)]
pub struct Shares {
    list: Vec<Share>,
    first_moving: usize,
}

impl Shares {
    /// Splits the particles `first_moving..n` into at most `threads` shares of about
    /// equal work (a pair slot and a particle update counted alike), with at least
    /// the [`set_min_share_work`] of work each (by default [`MIN_CHUNK`]: below
    /// that, waking a thread costs more than the work). `pairs` are the pair slots'
    /// bodies (sorted by j), `walls` the wall slots' (sorted by particle).
    pub fn plan(
        &mut self,
        first_moving: usize,
        n: usize,
        pairs: &[(u32, u32)],
        walls: &[(u32, u32)],
        threads: usize,
    ) {
        self.plan_with(
            first_moving,
            n,
            pairs,
            walls,
            threads,
            MIN_SHARE_WORK.load(Ordering::Relaxed),
        );
    }

    /// [`Shares::plan`] with at least `min_work` per share.
    pub fn plan_with(
        &mut self,
        first_moving: usize,
        n: usize,
        pairs: &[(u32, u32)],
        walls: &[(u32, u32)],
        threads: usize,
        min_work: usize,
    ) {
        self.first_moving = first_moving;
        self.list.clear();
        let slots_before = |b: usize| pairs.partition_point(|&(_, j)| (j as usize) < b);
        let walls_before = |b: usize| walls.partition_point(|&(i, _)| (i as usize) < b);
        // Work of the particles first_moving..b and of their pair slots.
        let work_before = |b: usize| slots_before(b) + (b - first_moving);
        let total = work_before(n);
        let count = (total / min_work.max(1)).clamp(1, threads.max(1));
        let mut start = first_moving;
        for t in 1..=count {
            let end = if t == count {
                n
            } else {
                let target = total * t / count;
                // The first particle boundary with at least `target` work before it.
                partition_point(start..n, |b| work_before(b) < target)
            };
            self.list.push(Share {
                particles: start..end,
                pair_slots: slots_before(start)..slots_before(end),
                wall_slots: walls_before(start)..walls_before(end),
            });
            start = end;
        }
    }

    /// The shares, in particle order.
    pub fn list(&self) -> &[Share] {
        &self.list
    }

    /// The first moving particle (the particles before it are fixed).
    pub fn first_moving(&self) -> usize {
        self.first_moving
    }

    /// Runs `work(t, share)` for every share, share t on thread t of the pool (one
    /// share runs on the calling thread without waking the others).
    pub fn run(&self, work: impl Fn(usize, &Share) + Sync) {
        if let [only] = self.list.as_slice() {
            work(0, only);
            return;
        }
        rayon::broadcast(|ctx| {
            if let Some(share) = self.list.get(ctx.index()) {
                work(ctx.index(), share);
            }
        });
    }
}

/// The first index of `range` at which `below` fails (it must hold on a prefix).
fn partition_point(range: Range<usize>, below: impl Fn(usize) -> bool) -> usize {
    let (mut lo, mut hi) = (range.start, range.end);
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if below(mid) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// A slice that the shares write at disjoint ranges, from their own threads.
pub struct Disjoint<'a, T> {
    ptr: *mut T,
    len: usize,
    _borrow: PhantomData<&'a mut [T]>,
}

// SAFETY: a `Disjoint` only hands out `&mut` to ranges that its callers promise do
// not overlap (see `range`), so sharing it between threads is sharing disjoint
// `&mut [T]`, which is sound for `T: Send`.
unsafe impl<T: Send> Sync for Disjoint<'_, T> {}
unsafe impl<T: Send> Send for Disjoint<'_, T> {}

impl<'a, T> Disjoint<'a, T> {
    /// Takes the slice for the duration of the borrow.
    pub fn new(slice: &'a mut [T]) -> Self {
        Disjoint {
            ptr: slice.as_mut_ptr(),
            len: slice.len(),
            _borrow: PhantomData,
        }
    }

    /// The elements `range`.
    ///
    /// # Safety
    /// No two ranges borrowed at the same time may overlap: each share takes only
    /// its own particles, slots or entry.
    #[allow(
        clippy::mut_from_ref,
        reason = "the point of the type; see the safety contract"
    )]
    pub unsafe fn range(&self, range: Range<usize>) -> &mut [T] {
        assert!(
            range.start <= range.end && range.end <= self.len,
            "range {range:?} outside 0..{}",
            self.len
        );
        // SAFETY: in bounds (checked above) and not aliased (the caller's promise).
        unsafe { std::slice::from_raw_parts_mut(self.ptr.add(range.start), range.end - range.start) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_cover_the_moving_particles_and_their_slots_once() {
        // 10 fixed, 30,000 moving; slots bunched on the last particles.
        let (first_moving, n) = (10, 30_010);
        let mut pairs: Vec<(u32, u32)> = (first_moving..n).map(|j| (0, j as u32)).collect();
        pairs.extend((n - 100..n).flat_map(|j| (0..50).map(move |i| (i, j as u32))));
        pairs.sort_unstable_by_key(|&(i, j)| (j, i));
        let walls: Vec<(u32, u32)> = (first_moving..n).step_by(7).map(|i| (i as u32, 0)).collect();
        for threads in [1, 2, 3, 8] {
            let mut shares = Shares::default();
            shares.plan(first_moving, n, &pairs, &walls, threads);
            let list = shares.list();
            assert_eq!(list.len(), threads);
            assert_eq!(list[0].particles.start, first_moving);
            assert_eq!(list.last().unwrap().particles.end, n);
            assert_eq!(
                (list[0].pair_slots.start, list.last().unwrap().pair_slots.end),
                (0, pairs.len())
            );
            assert_eq!(list.last().unwrap().wall_slots.end, walls.len());
            for w in list.windows(2) {
                assert_eq!(w[0].particles.end, w[1].particles.start);
                assert_eq!(w[0].pair_slots.end, w[1].pair_slots.start);
                assert_eq!(w[0].wall_slots.end, w[1].wall_slots.start);
            }
            for s in list {
                assert!(pairs[s.pair_slots.clone()]
                    .iter()
                    .all(|&(_, j)| s.particles.contains(&(j as usize))));
                assert!(walls[s.wall_slots.clone()]
                    .iter()
                    .all(|&(i, _)| s.particles.contains(&(i as usize))));
                // About equal work: slots plus particles within 1 % of the mean.
                let work = s.pair_slots.len() + s.particles.len();
                let mean = (pairs.len() + n - first_moving) / threads;
                assert!(work.abs_diff(mean) * 100 <= mean, "{work} against {mean}");
            }
        }
    }

    #[test]
    fn little_work_is_one_share() {
        let mut shares = Shares::default();
        shares.plan(0, 100, &[(0, 1)], &[], 8);
        assert_eq!(
            shares.list(),
            [Share {
                particles: 0..100,
                pair_slots: 0..1,
                wall_slots: 0..0
            }]
        );
    }
}
