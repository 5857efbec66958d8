//! The parallel split of the pair stage (see the module documentation of [`super`]): the
//! particles cut into segments of whole chunks that balance the segments' internal pairs,
//! the cross pairs (first particle in one segment, second in a later one) listed and cut into
//! runs of equal measured time, and the busy time each task adds to its segment's or run's
//! total for the next split.
//!
//! Invariants: segment bounds are multiples of [`PARTICLE_CHUNK`] (the last one `n`), in
//! ascending slot order, and cover every particle once; every pair is internal to the segment
//! of its first particle or listed once in `cross`, in ascending pair order; the cross pairs
//! ending in a segment are listed (in `incoming`) in ascending pair order. The split is
//! rebuilt only when the neighbour list, the number of particles or the number of segments
//! changes. It depends on measured time, so it differs from run to run; the results do not
//! depend on it (each particle sums its terms in ascending pair order whatever the split).

use super::PARTICLE_CHUNK;
use crate::counters::PairSplit;
use crate::dynamics::contact_model::Contact;
use crate::geometry::pairs::PairKey;
use crate::math::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// How the pairs are split between parallel tasks (see the module documentation); rebuilt
/// when the neighbour list, the number of particles or the number of segments changes.
#[derive(Clone, Debug, Default)]
pub(super) struct Segments {
    /// Particle slots of segment s: `bounds[s]..bounds[s + 1]` (multiples of the chunk size).
    pub(super) bounds: Vec<usize>,
    /// Pairs whose first particle lies in segment s: `pair_bounds[s]..pair_bounds[s + 1]`.
    pub(super) pair_bounds: Vec<usize>,
    /// Indices of the cross pairs, ascending (so grouped by the segment of their first particle).
    pub(super) cross: Vec<u32>,
    /// Cross pairs starting in segment s: `cross[cross_bounds[s]..cross_bounds[s + 1]]`.
    pub(super) cross_bounds: Vec<usize>,
    /// Positions in `cross` of the cross pairs ending in segment s, ascending, at
    /// `incoming_bounds[s]..incoming_bounds[s + 1]`.
    pub(super) incoming: Vec<u32>,
    pub(super) incoming_bounds: Vec<usize>,
    /// Contacts of the cross pairs (first phase), aligned with `cross`.
    pub(super) cross_out: Vec<Option<Contact>>,
    /// Tangential history of the cross pairs during the first phase, aligned with `cross`
    /// (copied from the pairs' history before it, copied back by the second phase).
    pub(super) cross_shear: Vec<Vec3>,
    /// What the last split made of the pairs, not yet added to the counters.
    pub(super) fresh: Option<PairSplit>,
    /// Scratch of [`Segments::balanced_bounds`]: the pairs' first chunks grouped by second
    /// chunk, and where each group starts.
    by_j_start: Vec<usize>,
    by_j_ci: Vec<u32>,
    /// (neighbour-list version, particles, segments) the split was made for.
    stamp: Option<(u64, usize, usize)>,
    /// Bounds in `cross` of the first phase's tasks ([`Segments::cross_runs`]).
    pub(super) cross_tb: Vec<usize>,
    /// Busy time (ns) of each first-phase task since the split was made.
    pub(super) cross_busy: BusyNs,
    /// Busy time (ns) of each segment's second-phase task since the split was made.
    pub(super) seg_busy: BusyNs,
}

/// Busy nanoseconds of each parallel task, added to by the tasks themselves (a clone copies
/// the values).
#[derive(Debug, Default)]
pub(super) struct BusyNs(pub(super) Vec<AtomicU64>);

impl BusyNs {
    fn zeros(n: usize) -> Self {
        BusyNs((0..n).map(|_| AtomicU64::new(0)).collect())
    }
}

impl Clone for BusyNs {
    fn clone(&self) -> Self {
        BusyNs(
            self.0
                .iter()
                .map(|a| AtomicU64::new(a.load(Ordering::Relaxed)))
                .collect(),
        )
    }
}

impl Segments {
    pub(super) fn count(&self) -> usize {
        self.bounds.len() - 1
    }

    /// Splits `n` particles into `s` segments of whole chunks and classifies the `keys`.
    pub(super) fn plan(&mut self, keys: &[PairKey], n: usize, s: usize, version: u64) {
        if self.stamp == Some((version, n, s)) {
            return;
        }
        let wanted = s;
        let seg_cost = self.measured_segment_costs(wanted);
        let cross_cost = self.measured_cross_costs(wanted);
        self.bounds = self.balanced_bounds(keys, n, wanted, seg_cost.as_deref());
        // At most `wanted` (fewer only where there are too few chunks to cut).
        let s = self.count();
        self.pair_bounds = self
            .bounds
            .iter()
            .map(|&b| keys.partition_point(|k| k.i() < b))
            .collect();
        self.cross.clear();
        self.cross_bounds.clear();
        self.cross_bounds.push(0);
        let mut ends_in = Vec::new();
        for q in 0..s {
            let end = self.bounds[q + 1];
            let (kb, ke) = (self.pair_bounds[q], self.pair_bounds[q + 1]);
            for (k, &key) in keys[kb..ke]
                .iter()
                .enumerate()
                .map(|(e, key)| (kb + e, key))
            {
                let j = key.j();
                if j >= end {
                    self.cross.push(k as u32);
                    ends_in.push(self.bounds.partition_point(|&b| b <= j) - 1);
                }
            }
            self.cross_bounds.push(self.cross.len());
        }
        // Counting sort of the cross pairs by the segment they end in (stable: ascending).
        self.incoming_bounds.clear();
        self.incoming_bounds.resize(s + 1, 0);
        for &q in &ends_in {
            self.incoming_bounds[q + 1] += 1;
        }
        for q in 0..s {
            self.incoming_bounds[q + 1] += self.incoming_bounds[q];
        }
        let mut fill = self.incoming_bounds.clone();
        self.incoming.clear();
        self.incoming.resize(self.cross.len(), 0);
        for (c, &q) in ends_in.iter().enumerate() {
            self.incoming[fill[q]] = c as u32;
            fill[q] += 1;
        }
        self.cross_out.clear();
        self.cross_out.resize(self.cross.len(), None);
        self.cross_tb = Self::cross_runs(self.cross.len(), s, cross_cost.as_deref());
        self.cross_busy = BusyNs::zeros(s);
        self.seg_busy = BusyNs::zeros(s);
        self.stamp = Some((version, n, wanted));
        let busiest = (0..s)
            .map(|q| {
                let own = self.pair_bounds[q + 1] - self.pair_bounds[q];
                own - (self.cross_bounds[q + 1] - self.cross_bounds[q])
            })
            .max()
            .unwrap_or(0);
        self.fresh = (s > 1).then_some(PairSplit {
            splits: 1,
            tasks: s as u64,
            pairs: keys.len() as u64,
            cross: self.cross.len() as u64,
            busiest_internal: busiest as u64,
        });
    }

    /// Bounds (slots) of `s` segments of whole chunks that balance the segments' *internal*
    /// pairs, those evaluated in the second phase: the least `t` for which cutting greedily,
    /// in slot order, a new segment wherever the current one would exceed `t` internal pairs
    /// makes at most `s` segments (found by bisection; the longest segments are then halved
    /// until there are `s`). Fragments appended at the end of the array have few partners
    /// among themselves, so equal slot counts left one task two thirds of that phase. With
    /// `cost` (busy time per internal pair of each segment of the last split, see
    /// [`Segments::measured_segment_costs`]), each chunk's pairs count with the cost of the
    /// old segment that held the chunk, relative to the cheapest (clamped to 1..16, in
    /// steps of 1/64).
    fn balanced_bounds(
        &mut self,
        keys: &[PairKey],
        n: usize,
        s: usize,
        cost: Option<&[f64]>,
    ) -> Vec<usize> {
        if s <= 1 {
            return vec![0, n];
        }
        let c = n.div_ceil(PARTICLE_CHUNK);
        // Weight of a pair of each chunk: the measured cost per pair of the segment that held
        // the chunk, relative to the cheapest, in 1/64 (1 without a measurement).
        let weight: Vec<usize> = match cost {
            Some(cost) => {
                let least = cost.iter().cloned().fold(f64::INFINITY, f64::min);
                let old = &self.bounds;
                (0..c)
                    .map(|b| {
                        let q = old.partition_point(|&x| x <= b * PARTICLE_CHUNK) - 1;
                        let r = cost[q.min(cost.len() - 1)] / least;
                        (64.0 * r.clamp(1.0, 16.0)).round() as usize
                    })
                    .collect()
            }
            None => vec![1; c],
        };
        // The first particles' chunks of the pairs, grouped by the second particle's chunk
        // (ascending within a group, as the keys ascend in i).
        let start = &mut self.by_j_start;
        start.clear();
        start.resize(c + 1, 0);
        for k in keys {
            start[k.j() / PARTICLE_CHUNK + 1] += 1;
        }
        for b in 0..c {
            start[b + 1] += start[b];
        }
        let ci = &mut self.by_j_ci;
        ci.clear();
        ci.resize(keys.len(), 0);
        let mut fill = start.clone();
        for k in keys {
            let b = k.j() / PARTICLE_CHUNK;
            ci[fill[b]] = (k.i() / PARTICLE_CHUNK) as u32;
            fill[b] += 1;
        }
        let (start, ci) = (&self.by_j_start, &self.by_j_ci);
        // Internal pairs chunk `b` adds to a segment that starts at chunk `a` <= b.
        let gain = |a: usize, b: usize| {
            let g = &ci[start[b]..start[b + 1]];
            (g.len() - g.partition_point(|&x| (x as usize) < a)) * weight[b]
        };
        let greedy = |t: usize| {
            let mut bounds = vec![0];
            let (mut a, mut w) = (0, 0);
            for b in 0..c {
                let g = gain(a, b);
                if b > a && w + g > t {
                    bounds.push(b);
                    a = b;
                    w = gain(a, b);
                } else {
                    w += g;
                }
            }
            bounds.push(c);
            bounds
        };
        let (mut lo, mut hi) = (0, keys.len() * weight.iter().max().copied().unwrap_or(1));
        while lo < hi {
            let t = lo + (hi - lo) / 2;
            if greedy(t).len() - 1 <= s {
                hi = t;
            } else {
                lo = t + 1;
            }
        }
        let mut bounds = greedy(lo);
        while bounds.len() - 1 < s {
            let q = (0..bounds.len() - 1)
                .max_by_key(|&q| (bounds[q + 1] - bounds[q], std::cmp::Reverse(q)))
                .unwrap();
            if bounds[q + 1] - bounds[q] < 2 {
                break;
            }
            bounds.insert(q + 1, (bounds[q] + bounds[q + 1]) / 2);
        }
        bounds
            .iter()
            .map(|&b| (b * PARTICLE_CHUNK).min(n))
            .collect()
    }

    /// Bounds in `cross` (of length `len`) of the first-phase tasks, whatever segment the
    /// pairs start in. Without a measurement, `tasks` runs of equal length (the last
    /// shorter). With `cost`, the busy time per pair of each task of the last split (whose
    /// runs were cut at the same fractions of the list, see [`Segments::measured_cross_costs`]),
    /// the runs of equal estimated time: the cost per pair is taken as constant within each
    /// former run's fraction of the list, and its integral cut into `tasks` equal parts.
    fn cross_runs(len: usize, tasks: usize, cost: Option<&[(f64, f64)]>) -> Vec<usize> {
        let tasks = tasks.max(1);
        let Some(cost) = cost else {
            let per = len.div_ceil(tasks);
            return (0..=tasks).map(|t| (t * per).min(len)).collect();
        };
        // cost[t] = (fraction of the list the former run t covered, its time per pair).
        let total: f64 = cost.iter().map(|&(f, c)| f * c).sum();
        let mut bounds = vec![0];
        let (mut at, mut acc) = (0.0, 0.0);
        let mut pieces = cost.iter();
        let mut piece = pieces.next().copied();
        for t in 1..tasks {
            let goal = total * t as f64 / tasks as f64;
            while let Some((f, c)) = piece {
                if acc + f * c >= goal || pieces.len() == 0 {
                    let x = if c > 0.0 { (goal - acc) / c } else { 0.0 };
                    let frac = (at + x.clamp(0.0, f)).clamp(0.0, 1.0);
                    bounds.push(((frac * len as f64).round() as usize).clamp(bounds[t - 1], len));
                    break;
                }
                acc += f * c;
                at += f;
                piece = pieces.next().copied();
            }
        }
        bounds.push(len);
        bounds
    }

    /// Busy time per internal pair of each segment since the last split, when that split had
    /// `s` segments, every one of them was timed and had internal pairs (else `None`).
    fn measured_segment_costs(&self, s: usize) -> Option<Vec<f64>> {
        if self.seg_busy.0.len() != s || self.count() != s || s < 2 {
            return None;
        }
        (0..s)
            .map(|q| {
                let own = self.pair_bounds[q + 1] - self.pair_bounds[q];
                let internal = own - (self.cross_bounds[q + 1] - self.cross_bounds[q]);
                let ns = self.seg_busy.0[q].load(Ordering::Relaxed);
                (internal > 0 && ns > 0).then(|| ns as f64 / internal as f64)
            })
            .collect()
    }

    /// (fraction of the cross list, busy time per pair) of each first-phase task since the
    /// last split, when it had `s` tasks, all timed and non-empty (else `None`).
    fn measured_cross_costs(&self, s: usize) -> Option<Vec<(f64, f64)>> {
        let len = self.cross.len();
        if self.cross_busy.0.len() != s || self.cross_tb.len() != s + 1 || s < 2 || len == 0 {
            return None;
        }
        (0..s)
            .map(|t| {
                let m = self.cross_tb[t + 1] - self.cross_tb[t];
                let ns = self.cross_busy.0[t].load(Ordering::Relaxed);
                (m > 0 && ns > 0).then(|| (m as f64 / len as f64, ns as f64 / m as f64))
            })
            .collect()
    }
}

/// Cuts `v` into consecutive pieces `bounds[q] * unit..bounds[q + 1] * unit` (an empty `v`
/// gives empty pieces).
pub(super) fn split_at_bounds<'a, T>(
    v: &'a mut [T],
    bounds: &[usize],
    unit: usize,
) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(bounds.len() - 1);
    if v.is_empty() {
        out.resize_with(bounds.len() - 1, || &mut [][..]);
        return out;
    }
    let mut rest = &mut v[bounds[0] * unit..];
    for q in 0..bounds.len() - 1 {
        let (a, b) = std::mem::take(&mut rest).split_at_mut((bounds[q + 1] - bounds[q]) * unit);
        out.push(a);
        rest = b;
    }
    out
}

/// One task's busy time since `t0`, added (ns) to the task's `total` since the split, and
/// returned as (slowest, sum) for [`crate::counters::TaskBusy`].
pub(super) fn busy_since(t0: Instant, total: &AtomicU64) -> (Duration, Duration) {
    let d = t0.elapsed();
    total.fetch_add(d.as_nanos() as u64, Ordering::Relaxed);
    (d, d)
}

pub(super) fn no_busy() -> (Duration, Duration) {
    (Duration::ZERO, Duration::ZERO)
}

pub(super) fn join_busy(a: (Duration, Duration), b: (Duration, Duration)) -> (Duration, Duration) {
    (a.0.max(b.0), a.1 + b.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pairs dense in the first half of the slots (8 partners each) and sparse in the second
    /// (1 each): segments of equal slot counts would leave the first task 8/9 of the internal
    /// pairs; the balanced split gives it half, to within a chunk's pairs.
    #[test]
    fn segments_balance_their_internal_pairs_where_the_pairs_are_unevenly_spread() {
        let n = 16 * PARTICLE_CHUNK;
        let mut keys = Vec::new();
        for i in 0..n - 1 {
            let partners = if i < n / 2 { 8 } else { 1 };
            for j in i + 1..(i + 1 + partners).min(n) {
                keys.push(PairKey::ordered(i, j));
            }
        }
        let mut seg = Segments::default();
        seg.plan(&keys, n, 2, 1);
        let sp = seg.fresh.unwrap();
        let share = sp.busiest_internal as f64 / (sp.pairs - sp.cross) as f64;
        let chunk_pairs = (8 * PARTICLE_CHUNK) as f64 / (sp.pairs - sp.cross) as f64;
        assert!(share - 0.5 <= chunk_pairs, "busiest share {share}");
        assert_eq!(seg.count(), 2);
        assert!(seg.bounds[1] % PARTICLE_CHUNK == 0 && seg.bounds[1] < n / 2);
        // Every pair is internal to its segment or listed as a cross pair exactly once.
        let internal = keys
            .iter()
            .filter(|k| (k.i() < seg.bounds[1]) == (k.j() < seg.bounds[1]))
            .count();
        assert_eq!(internal + seg.cross.len(), keys.len());
        // The equal split this replaces.
        let half = n / 2;
        let first = keys.iter().filter(|k| k.j() < half).count();
        let second = keys.iter().filter(|k| k.i() >= half).count();
        let equal_share = first.max(second) as f64 / (first + second) as f64;
        assert!(equal_share > 0.85, "equal split share {equal_share}");
    }

    /// Cross runs cut by measured time: the first half of the list took three times as long
    /// per pair as the second, so its run ends at a third of the list (3 × 1/3 = 1 × 1/3 +
    /// 1 × 1/3... of the total 2: each task gets time 1).
    #[test]
    fn cross_runs_give_each_task_an_equal_share_of_the_measured_time() {
        let equal = Segments::cross_runs(1000, 2, None);
        assert_eq!(equal, vec![0, 500, 1000]);
        let timed = Segments::cross_runs(1000, 2, Some(&[(0.5, 3.0), (0.5, 1.0)]));
        assert_eq!(timed, vec![0, 333, 1000]);
        // Three tasks over a uniform cost give equal runs; a free stretch is crossed.
        let three = Segments::cross_runs(900, 3, Some(&[(0.5, 2.0), (0.5, 2.0)]));
        assert_eq!(three, vec![0, 300, 600, 900]);
        let free = Segments::cross_runs(1000, 2, Some(&[(0.5, 0.0), (0.5, 1.0)]));
        assert_eq!(free, vec![0, 750, 1000]);
    }

    /// Segments re-cut with the measured busy time: when the first segment's pairs took
    /// three times as long each as the second's, the next split gives the first segment
    /// fewer pairs, so that the estimated times agree to within a chunk's pairs.
    #[test]
    fn segments_follow_the_measured_cost_of_their_pairs() {
        let n = 16 * PARTICLE_CHUNK;
        let keys: Vec<PairKey> = (0..n - 4)
            .flat_map(|i| (1..=4).map(move |d| PairKey::ordered(i, i + d)))
            .collect();
        let mut seg = Segments::default();
        seg.plan(&keys, n, 2, 1);
        let first = seg.bounds[1];
        assert_eq!(first, n / 2, "uniform pairs, no measurement: equal halves");
        let internal = |seg: &Segments, q: usize| {
            let own = seg.pair_bounds[q + 1] - seg.pair_bounds[q];
            own - (seg.cross_bounds[q + 1] - seg.cross_bounds[q])
        };
        // 3 ns per pair in the first segment, 1 in the second.
        for (q, per) in [(0, 3), (1, 1)] {
            let ns = (per * internal(&seg, q)) as u64;
            seg.seg_busy.0[q].store(ns, Ordering::Relaxed);
        }
        seg.plan(&keys, n, 2, 2);
        let cut = seg.bounds[1];
        assert!(cut < first && cut % PARTICLE_CHUNK == 0, "cut at {cut}");
        // Estimated time of each side, with the old segments' costs per pair.
        let cost = |k: &PairKey| if k.j() < first { 3.0 } else { 1.0 };
        let left: f64 = keys.iter().filter(|k| k.j() < cut).map(cost).sum();
        let right: f64 = keys.iter().filter(|k| k.i() >= cut).map(cost).sum();
        let chunk = 3.0 * 4.0 * PARTICLE_CHUNK as f64;
        assert!((left - right).abs() <= chunk, "left {left} right {right}");
        // Without a fresh measurement the next split keeps to the pair counts again.
        seg.plan(&keys, n, 2, 3);
        assert_eq!(seg.bounds[1], n / 2);
    }
}
