//! The force pass of a step: sphere–sphere contacts scattered onto the particles, then walls,
//! body forces, local damping and the second half kick.
//!
//! **Pairs.** The listed pairs are evaluated in ascending pair order (sorted keys (i, j),
//! i < j) and each pair's force and torques are added to its two particles as soon as it is
//! evaluated, so every particle sums its pair contributions in ascending pair order:
//! - on one thread, a single loop over the pairs;
//! - on T threads, the particles are cut into T segments of whole chunks, chosen so that the
//!   segments' internal pairs are balanced ([`Segments::balanced_bounds`]). A pair whose second
//!   particle lies in a later segment than its first (a *cross* pair) is evaluated first, all
//!   of them in parallel, in T runs (their history copied out, then back by the segment that
//!   owns it); then the segments run in parallel, each adding first the cross pairs that end
//!   in it (their indices are below those of all its own pairs, whose first particle lies in
//!   the segment) and then its own pairs in order, taking the cross ones from the first phase.
//!
//!   Slots follow space after a spatial sort, but fragments take new slots at the end of the
//!   array, so after much crushing a third of the pairs of a two-way split are cross pairs
//!   (33-38 % in the late window of `bench --scene crush`; counted in
//!   [`crate::counters::PairSplit`]). Cut by the segment of their first particle, all of them
//!   fell to the first task; they are now cut into runs of their own.
//!
//!   **Balance by measured time.** A pair costs more when its spheres touch than when they
//!   are only listed, so equal pair counts are not equal work (in that window the segment of
//!   the early, large grains took 57 % of the second phase with 50 % of its pairs). Each
//!   task therefore adds its busy time to its segment's or run's total, and the next split
//!   (at the next neighbour-list build) weights each chunk's pairs by the measured cost per
//!   pair of the segment that held it, and cuts the cross runs where the measured time per
//!   pair, taken as constant within each former run, integrates to equal shares
//!   ([`Segments::cross_runs`]). A split without a measurement (the first, or after a change
//!   of thread count) balances pair counts. The split depends on timing, so it differs from
//!   run to run, but the results do not depend on the split (next paragraph).
//!
//! Either way each particle's sum is taken over the same terms in the same order, so results
//! are bitwise identical for any number of threads. (They are also those of the earlier
//! scheme, one force record per pair summed per particle in ascending pair order: pairs that
//! do not touch added exact zeros to sums that start at +0.)
//!
//! Every pair also leaves its [`PairForce`] record (zero when not touching) for the analyses
//! that read contacts after a step (particle stresses, energies, contact counts).
//!
//! **Walls and particles.** Then, per fixed chunk of particles in parallel: the wall contacts
//! (wall by wall, testing only the particles listed near the wall at the last neighbour-list
//! rebuild), gravity, local damping and the second half kick. Wall loads are summed per chunk,
//! then over chunks in chunk order.
//!
//! **State and workspace.** Like a stage of rapier's pipeline, the pass is a struct that owns
//! its workspace ([`ForcePass`]: the packed particles, the pair-force accumulators, the
//! per-pair constants, the parallel split, the near-wall candidate lists, the per-chunk wall
//! loads and problem flags, the released pairs of this step) and is handed the state sets it
//! works on ([`PassState`]: particles, pairs, walls, sphere–wall history, sibling releases),
//! the contact law and the integration parameters by the [`super::World`] that owns them. The
//! workspace holds nothing a checkpoint needs: everything in it is rebuilt from the state
//! (the packed particles each step, the rest at a neighbour-list build), so the pass does not
//! depend on the `World` and a restored world steps bitwise as one that never stopped.

use super::error::StepError;
use super::release::SiblingRelease;
use crate::counters::{Counters, PairSplit};
pub(crate) use crate::dynamics::contact_law::PairConst;
pub(crate) use crate::dynamics::contact_model::Body;
use crate::dynamics::contact_model::{Contact, ContactModel};
use crate::dynamics::{IntegrationParameters, ParticleSet};
use crate::geometry::pairs::{PairForce, PairKey};
use crate::geometry::{PairList, Wall};
use crate::math::*;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The contact law of the pass: the `World`'s law, whose kernels the pass calls through
/// [`ContactModel`] (a second law is a new type implementing it, and this alias).
pub(crate) type Law = crate::dynamics::ContactLaw;

/// Particles per parallel task in the integration and gather passes.
pub(crate) const PARTICLE_CHUNK: usize = 256;
/// Fewest particle chunks a parallel task takes (small scenes run on one thread, without
/// synchronisation; the split never changes results, only who computes them).
pub(super) const MIN_CHUNKS_PER_TASK: usize = 4;

/// Per-chunk partial wall loads of the force pass.
#[derive(Clone, Copy, Debug, Default)]
struct WallAcc {
    force: Vec3,
    moment: Vec3,
    contacts: usize,
    stiffness: f64,
}

/// A problem the force pass found at a particle.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Problem {
    /// None.
    #[default]
    None,
    /// A non-finite force or torque.
    NonFiniteLoad,
    /// The particle lies wholly beyond a wall.
    Escape,
    /// A non-finite own position, velocity or spin: the source of a NaN that spreads through
    /// contacts within the step.
    NonFiniteState,
}

#[derive(Clone, Copy, Debug, Default)]
struct ChunkFlag {
    /// Lowest slot with a problem in the chunk, and the problem (at one slot an escape is
    /// reported before a non-finite force; [`Problem::NonFiniteState`] is reported before the
    /// others at any slot).
    slot: usize,
    kind: Problem,
    wall: usize,
}

/// True when some contact needs tangential history (grain friction of `law` or a wall's
/// friction > 0).
pub(crate) fn has_friction(law: &Law, walls: &[Wall]) -> bool {
    law.friction > 0.0 || walls.iter().any(|w| w.friction > 0.0)
}

/// Columns of the sphere–wall history per particle: the number of frictional walls, at
/// least 1.
pub(crate) fn wall_stride(walls: &[Wall]) -> usize {
    walls.iter().filter(|w| w.friction > 0.0).count().max(1)
}

/// The state sets one force pass reads and writes, borrowed from the `World` that owns them.
pub(crate) struct PassState<'a> {
    /// The grains: the pass reads their masses and ids, and writes force, torque, velocity
    /// and spin (positions were moved by the first half kick).
    pub particles: &'a mut ParticleSet,
    /// The listed pairs: the pass writes their records and tangential history.
    pub pairs: &'a mut PairList,
    /// The walls: the pass writes their loads (force, moment, contacts, stiffness).
    pub walls: &'a mut [Wall],
    /// Sphere–wall tangential history, `wall_shear[p * stride + q]` for the q-th frictional
    /// wall ([`wall_stride`]), m.
    pub wall_shear: &'a mut Vec<Vec3>,
    /// Sibling releases in progress: advanced by one step, ended ones dropped.
    pub release: &'a mut Vec<SiblingRelease>,
}

/// The step a force pass belongs to.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PassStep {
    /// Time step of the contact kernels (viscous damping, history increments), s: the
    /// world's current step, also when only forces are evaluated.
    pub pair_dt: f64,
    /// Time step of the second half kick, s (0: forces only, nothing moves).
    pub dt: f64,
    /// Number of the step being taken (1 for the first), reported in a [`StepError`].
    pub step: u64,
}

/// The force pass and its workspace (see the module documentation). Every buffer is
/// scratch: rebuilt from the state it is handed, never saved.
#[derive(Clone, Debug)]
pub(crate) struct ForcePass {
    /// Packed copy of the particle fields the pass reads, loaded by the first half kick.
    bodies: Vec<Body>,
    /// Pair force and torque sums of each particle (cleared by the first half kick).
    acc: Vec<Acc>,
    /// Contact-law constants of each listed pair, and the (list version, law) they are for.
    pair_k: Vec<PairConst>,
    pair_k_stamp: Option<(u64, Law)>,
    /// How the pairs are split between parallel tasks.
    segments: Segments,
    /// Particles that may touch each wall before the next rebuild, per chunk and wall:
    /// `wall_cand[wall_cand_start[c * n_walls + w]..wall_cand_start[c * n_walls + w + 1]]`.
    wall_cand: Vec<u32>,
    wall_cand_start: Vec<u32>,
    /// Per-chunk partial wall loads, `wall_acc[c * n_walls + w]`.
    wall_acc: Vec<WallAcc>,
    /// The first problem found in each chunk of particles.
    flags: Vec<ChunkFlag>,
    /// (pair, allowance) of the released sibling pairs in this force evaluation, by pair.
    release_pairs: Vec<(usize, f64)>,
    /// Set when the releases' pair indices must be looked up again (the pairs or the
    /// particles changed).
    release_dirty: bool,
    /// Counts neighbour-list builds (keys the parallel split and the pair constants).
    list_version: u64,
    /// Segments of the pair pass whatever the pool's threads (`None`: one per thread, capped
    /// by the chunks); set by [`super::World::set_pair_segments`], a benchmark's knob.
    pub(super) segments_override: Option<usize>,
}

impl Default for ForcePass {
    fn default() -> Self {
        Self {
            bodies: Vec::new(),
            acc: Vec::new(),
            pair_k: Vec::new(),
            pair_k_stamp: None,
            segments: Segments::default(),
            wall_cand: Vec::new(),
            wall_cand_start: Vec::new(),
            wall_acc: Vec::new(),
            flags: Vec::new(),
            release_pairs: Vec::new(),
            release_dirty: true,
            list_version: 0,
            segments_override: None,
        }
    }
}

/// The record of a contact for the analyses that read contacts after a step.
#[inline(always)]
fn record(c: &Contact) -> PairForce {
    PairForce {
        force: c.force,
        torque_dir: c.torque_dir,
        normal_force: c.normal_force,
        overlap: c.overlap,
    }
}

/// Sum of the pair forces (N) and torques (N m) on one particle.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Acc {
    pub f: Vec3,
    pub t: Vec3,
}

/// How the pairs are split between parallel tasks (see the module documentation); rebuilt
/// when the neighbour list, the number of particles or the number of segments changes.
#[derive(Clone, Debug, Default)]
pub(super) struct Segments {
    /// Particle slots of segment s: `bounds[s]..bounds[s + 1]` (multiples of the chunk size).
    bounds: Vec<usize>,
    /// Pairs whose first particle lies in segment s: `pair_bounds[s]..pair_bounds[s + 1]`.
    pair_bounds: Vec<usize>,
    /// Indices of the cross pairs, ascending (so grouped by the segment of their first particle).
    cross: Vec<u32>,
    /// Cross pairs starting in segment s: `cross[cross_bounds[s]..cross_bounds[s + 1]]`.
    cross_bounds: Vec<usize>,
    /// Positions in `cross` of the cross pairs ending in segment s, ascending, at
    /// `incoming_bounds[s]..incoming_bounds[s + 1]`.
    incoming: Vec<u32>,
    incoming_bounds: Vec<usize>,
    /// Contacts of the cross pairs (first phase), aligned with `cross`.
    cross_out: Vec<Option<Contact>>,
    /// Tangential history of the cross pairs during the first phase, aligned with `cross`
    /// (copied from the pairs' history before it, copied back by the second phase).
    cross_shear: Vec<Vec3>,
    /// What the last split made of the pairs, not yet added to the counters.
    fresh: Option<PairSplit>,
    /// Scratch of [`Segments::balanced_bounds`]: the pairs' first chunks grouped by second
    /// chunk, and where each group starts.
    by_j_start: Vec<usize>,
    by_j_ci: Vec<u32>,
    /// (neighbour-list version, particles, segments) the split was made for.
    stamp: Option<(u64, usize, usize)>,
    /// Bounds in `cross` of the first phase's tasks ([`Segments::cross_runs`]).
    cross_tb: Vec<usize>,
    /// Busy time (ns) of each first-phase task since the split was made.
    cross_busy: BusyNs,
    /// Busy time (ns) of each segment's second-phase task since the split was made.
    seg_busy: BusyNs,
}

/// Busy nanoseconds of each parallel task, added to by the tasks themselves (a clone copies
/// the values).
#[derive(Debug, Default)]
struct BusyNs(Vec<AtomicU64>);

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
    fn count(&self) -> usize {
        self.bounds.len() - 1
    }

    /// Splits `n` particles into `s` segments of whole chunks and classifies the `keys`.
    fn plan(&mut self, keys: &[PairKey], n: usize, s: usize, version: u64) {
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
fn split_at_bounds<'a, T>(v: &'a mut [T], bounds: &[usize], unit: usize) -> Vec<&'a mut [T]> {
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

/// The release allowance of pair `k`, if it is a released sibling pair (`release` sorted).
#[inline(always)]
fn released(release: &[(usize, f64)], k: usize) -> Option<f64> {
    release
        .binary_search_by_key(&k, |e| e.0)
        .ok()
        .map(|q| release[q].1)
}

/// Evaluates pair `k` = (i, j) (indices into `b`, constants `pk`) with its history `shear`;
/// with `RELEASE`, a released sibling pair is frictionless with its allowance and its history
/// is cleared.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn eval_pair<L: ContactModel, const FRICTION: bool, const VISCOUS: bool, const RELEASE: bool>(
    b: &[Body],
    kern: &L::Step,
    pk: &L::PairConst,
    release: &[(usize, f64)],
    k: usize,
    i: usize,
    j: usize,
    shear: &mut Vec3,
) -> Option<Contact> {
    let mut dummy = [0.0; 3];
    if RELEASE {
        if let Some(allowance) = released(release, k) {
            if FRICTION {
                *shear = [0.0; 3];
            }
            return L::pair::<false, VISCOUS>(kern, pk, &b[i], &b[j], &mut dummy, allowance);
        }
    }
    if FRICTION {
        L::pair::<true, VISCOUS>(kern, pk, &b[i], &b[j], shear, 0.0)
    } else {
        L::pair::<false, VISCOUS>(kern, pk, &b[i], &b[j], &mut dummy, 0.0)
    }
}

/// Adds contact `c` of a pair to its first particle `i` (force and torque).
#[inline(always)]
fn add_to_i<const FRICTION: bool>(acc: &mut Acc, c: &Contact) {
    acc.f = add(acc.f, c.force);
    if FRICTION {
        acc.t = axpy(acc.t, c.arm_i, c.torque_dir);
    }
}

/// Adds contact `c` of a pair to its second particle `j` (opposite force, own torque arm).
#[inline(always)]
fn add_to_j<const FRICTION: bool>(acc: &mut Acc, c: &Contact) {
    acc.f = sub(acc.f, c.force);
    if FRICTION {
        acc.t = axpy(acc.t, c.arm_j, c.torque_dir);
    }
}

/// Evaluates the pairs `keys` (pair indices from `k0`, constants `pk`) whose particles all lie
/// in `b` (slots from `base`), writing their records and history and adding them to `acc`
/// (same slots as `b`).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn scatter_run<L: ContactModel, const FRICTION: bool, const VISCOUS: bool, const RELEASE: bool>(
    b: &[Body],
    acc: &mut [Acc],
    base: usize,
    kern: &L::Step,
    release: &[(usize, f64)],
    k0: usize,
    keys: &[PairKey],
    pk: &[L::PairConst],
    out: &mut [PairForce],
    shear: &mut [Vec3],
) {
    let mut dummy = [0.0; 3];
    let pk = &pk[..keys.len()];
    for (kl, ((&key, pk), o)) in keys.iter().zip(pk).zip(out.iter_mut()).enumerate() {
        let i = key.i() - base;
        let j = key.j() - base;
        let s = if FRICTION { &mut shear[kl] } else { &mut dummy };
        match eval_pair::<L, FRICTION, VISCOUS, RELEASE>(b, kern, pk, release, k0 + kl, i, j, s) {
            Some(c) => {
                *o = record(&c);
                add_to_i::<FRICTION>(&mut acc[i], &c);
                add_to_j::<FRICTION>(&mut acc[j], &c);
            }
            None => *o = PairForce::default(),
        }
    }
}

impl ForcePass {
    /// Clears the pair-force accumulators and sizes the packed particle copy for `n`
    /// particles, and hands both to the first half kick, which fills the copy.
    pub(crate) fn kick_buffers(&mut self, n: usize) -> (&mut [Body], &mut [Acc]) {
        self.bodies.resize(n, Body::default());
        self.acc.resize(n, Acc::default());
        (&mut self.bodies, &mut self.acc)
    }

    /// Loads the packed particle copy and clears the accumulators as the first half kick
    /// does, without moving anything (for a force evaluation at rest).
    pub(crate) fn load_bodies(&mut self, p: &ParticleSet) {
        self.bodies.clear();
        self.bodies.extend((0..p.len()).map(|i| Body {
            x: p.position[i],
            r: p.radius[i],
            v: p.velocity[i],
            inv_m: p.inv_mass[i],
            w: p.omega[i],
            _pad: 0.0,
        }));
        self.acc.clear();
        self.acc.resize(p.len(), Acc::default());
    }

    /// The neighbour list was rebuilt: the parallel split, the pair constants and the
    /// releases' pair indices are made again at the next pass.
    pub(crate) fn neighbours_rebuilt(&mut self) {
        self.list_version += 1;
        self.release_dirty = true;
    }

    /// Particles were added or removed: the releases' pair indices are looked up again.
    pub(crate) fn particles_changed(&mut self) {
        self.release_dirty = true;
    }

    /// Lists, per chunk of particles and wall, the particles that may touch the wall before
    /// the next rebuild: those within `skin` (m) of it now ([`Wall::may_touch`]). The others
    /// cannot touch it while they and the wall each move less than skin/2, which the rebuild
    /// criterion ensures; their sphere–wall history in `wall_shear` is cleared (they do not
    /// touch now).
    pub(crate) fn list_wall_candidates(
        &mut self,
        particles: &ParticleSet,
        walls: &[Wall],
        skin: f64,
        wall_shear: &mut [Vec3],
    ) {
        let n = particles.len();
        let n_walls = walls.len();
        let stride = wall_stride(walls);
        let has_shear = wall_shear.len() == n * stride;
        let (pos, radius) = (&particles.position, &particles.radius);
        self.wall_cand.clear();
        self.wall_cand_start.clear();
        self.wall_cand_start.push(0);
        for c in 0..n.div_ceil(PARTICLE_CHUNK) {
            let slots = c * PARTICLE_CHUNK..((c + 1) * PARTICLE_CHUNK).min(n);
            let mut fq = 0;
            for wall in walls {
                for i in slots.clone() {
                    if wall.may_touch(pos[i], radius[i], skin) {
                        self.wall_cand.push(i as u32);
                    } else if wall.friction > 0.0 && has_shear {
                        wall_shear[i * stride + fq] = [0.0; 3];
                    }
                }
                if wall.friction > 0.0 {
                    fq += 1;
                }
                self.wall_cand_start.push(self.wall_cand.len() as u32);
            }
        }
        debug_assert_eq!(
            self.wall_cand_start.len(),
            n.div_ceil(PARTICLE_CHUNK) * n_walls + 1
        );
    }

    /// Pair forces, walls, body forces, damping and the second half kick (`at.dt` = 0:
    /// forces only) on the state sets `s`, from the packed particles and cleared accumulators
    /// left by the first half kick ([`ForcePass::kick_buffers`] or
    /// [`ForcePass::load_bodies`]), with the contact law `law` and the damping and gravity of
    /// `params`; stage timers into `counters` when they are enabled. See the module
    /// documentation.
    pub(crate) fn run(
        &mut self,
        mut s: PassState<'_>,
        law: &Law,
        params: &IntegrationParameters,
        at: PassStep,
        counters: &mut Counters,
    ) -> Result<(), StepError> {
        self.prepare_release(&mut s, law);
        let fr = has_friction(law, s.walls);
        let visc = law.damping_c > 0.0;
        let rel = !self.release_pairs.is_empty();
        let t1 = counters.enabled.then(std::time::Instant::now);
        let pdt = at.pair_dt;
        match (fr, visc, rel) {
            (false, false, false) => {
                self.pair_scatter::<false, false, false>(&mut s, law, pdt, counters)
            }
            (false, true, false) => {
                self.pair_scatter::<false, true, false>(&mut s, law, pdt, counters)
            }
            (true, false, false) => {
                self.pair_scatter::<true, false, false>(&mut s, law, pdt, counters)
            }
            (true, true, false) => {
                self.pair_scatter::<true, true, false>(&mut s, law, pdt, counters)
            }
            (false, false, true) => {
                self.pair_scatter::<false, false, true>(&mut s, law, pdt, counters)
            }
            (false, true, true) => {
                self.pair_scatter::<false, true, true>(&mut s, law, pdt, counters)
            }
            (true, false, true) => {
                self.pair_scatter::<true, false, true>(&mut s, law, pdt, counters)
            }
            (true, true, true) => self.pair_scatter::<true, true, true>(&mut s, law, pdt, counters),
        }
        if let Some(t1) = t1 {
            counters.pair_forces.total += t1.elapsed();
            counters.pair_forces.calls += 1;
        }
        if let Some(split) = self.segments.fresh.take() {
            counters.pair_split.add(&split);
        }
        let t2 = counters.enabled.then(std::time::Instant::now);
        let damp = params.local_damping > 0.0;
        let grav = params.gravity.is_some();
        macro_rules! go {
            ($($f:literal $v:literal $d:literal $g:literal),*) => {
                match (fr, visc, damp, grav) {
                    $(($f, $v, $d, $g) => {
                        self.finish_impl::<$f, $v, $d, $g>(&mut s, law, params, at)
                    })*
                }
            };
        }
        let r = go!(
            false false false false, false false false true, false false true false,
            false false true true, false true false false, false true false true,
            false true true false, false true true true, true false false false,
            true false false true, true false true false, true false true true,
            true true false false, true true false true, true true true false,
            true true true true
        );
        if let Some(t2) = t2 {
            counters.gather.total += t2.elapsed();
            counters.gather.calls += 1;
        }
        r
    }

    /// Finds the pair index of every sibling release (after a neighbour-list rebuild).
    fn resolve_release(
        &mut self,
        p: &ParticleSet,
        pairs: &PairList,
        release: &mut [SiblingRelease],
    ) {
        let mut slot_of = vec![u32::MAX; p.next_id as usize];
        for (k, &id) in p.id.iter().enumerate() {
            slot_of[id as usize] = k as u32;
        }
        for r in release {
            let a = slot_of.get(r.id_a as usize).copied().unwrap_or(u32::MAX);
            let b = slot_of.get(r.id_b as usize).copied().unwrap_or(u32::MAX);
            r.pair = usize::MAX;
            if a != u32::MAX && b != u32::MAX {
                let key = PairKey::ordered(a as usize, b as usize);
                if let Ok(k) = pairs.keys.binary_search(&key) {
                    r.pair = k;
                }
            }
        }
        self.release_dirty = false;
    }

    /// Advances every sibling release by one step and lists the allowance of each released
    /// pair for this force evaluation (`release_pairs`, sorted by pair); releases that ended
    /// act one last time with allowance zero and are dropped.
    fn prepare_release(&mut self, s: &mut PassState<'_>, law: &Law) {
        self.release_pairs.clear();
        if s.release.is_empty() {
            return;
        }
        if self.release_dirty {
            self.resolve_release(s.particles, s.pairs, s.release);
        }
        let p = &*s.particles;
        for r in s.release.iter_mut() {
            if r.pair == usize::MAX {
                // Not listed: the siblings are farther apart than the skin, so separated.
                r.ramp = 0.0;
                r.allowance = 0.0;
                continue;
            }
            let key = s.pairs.keys[r.pair];
            let (i, j) = (key.i(), key.j());
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let delta = ri + rj - norm(sub(p.position[j], p.position[i]));
            if delta <= 0.0 {
                // The siblings have separated: their artificial overlap is gone, and a later
                // contact between them is an ordinary one. Ending here, and not when the pair
                // leaves the neighbour list, keeps the run independent of the skin.
                r.ramp = 0.0;
                r.allowance = 0.0;
                continue;
            }
            let r_eff = ri * rj / (ri + rj);
            let delta_cap = (r.force_cap / (law.hertz_k * r_eff.sqrt())).powf(2.0 / 3.0);
            r.ramp = (r.ramp - r.rate).max(0.0);
            r.allowance = r.ramp.max(delta - delta_cap).max(0.0);
            self.release_pairs.push((r.pair, r.allowance));
        }
        // A pair released twice keeps the allowance of its last release.
        self.release_pairs.reverse();
        self.release_pairs.sort_by_key(|e| e.0);
        self.release_pairs.dedup_by_key(|e| e.0);
        s.release.retain(|r| r.ramp > 0.0 || r.allowance > 0.0);
    }

    /// Recomputes the per-pair constants after a neighbour-list build or a change of the
    /// contact law.
    fn update_pair_consts(&mut self, p: &ParticleSet, pairs: &PairList, law: &Law) {
        let law = *law;
        if self.pair_k_stamp == Some((self.list_version, law)) {
            return;
        }
        self.pair_k.clear();
        self.pair_k.extend(pairs.keys.iter().map(|&key| {
            let (i, j) = (key.i(), key.j());
            law.pair_const(p.radius[i], p.radius[j], p.inv_mass[i], p.inv_mass[j])
        }));
        self.pair_k_stamp = Some((self.list_version, law));
    }

    /// Evaluates every listed pair, writes its record and history, and adds its force and
    /// torques to the accumulators of its particles.
    // Not inlined: one call per step, and profiles show the stage by name.
    #[inline(never)]
    fn pair_scatter<const FRICTION: bool, const VISCOUS: bool, const RELEASE: bool>(
        &mut self,
        s: &mut PassState<'_>,
        law: &Law,
        pair_dt: f64,
        counters: &mut Counters,
    ) {
        let n = s.particles.len();
        let n_chunks = n.div_ceil(PARTICLE_CHUNK);
        let want = self
            .segments_override
            .unwrap_or_else(rayon::current_num_threads)
            .min(n_chunks / MIN_CHUNKS_PER_TASK)
            .max(1);
        self.segments
            .plan(&s.pairs.keys, n, want, self.list_version);
        self.update_pair_consts(s.particles, s.pairs, law);
        let kern = law.step(pair_dt);
        let pair_k = &self.pair_k[..];
        let release = &self.release_pairs[..];
        let pairs = &mut *s.pairs;
        let keys = &pairs.keys[..];
        let bodies = &self.bodies[..];
        if !FRICTION {
            // No history: an empty slice stands for it in the splits below.
            pairs.shear.clear();
        } else if pairs.shear.len() != keys.len() {
            // Friction switched on since the last build (e.g. a wall's): no history yet.
            pairs.shear.clear();
            pairs.shear.resize(keys.len(), [0.0; 3]);
        }

        if self.segments.count() == 1 {
            scatter_run::<Law, FRICTION, VISCOUS, RELEASE>(
                bodies,
                &mut self.acc,
                0,
                &kern,
                release,
                0,
                keys,
                pair_k,
                &mut pairs.out,
                &mut pairs.shear,
            );
            return;
        }

        // Phase 1: the cross pairs, in equal runs whatever segment they start in (with two
        // segments every cross pair starts in the first). Their history is copied out and
        // back, so each run owns what it writes.
        let t_cross = counters.start();
        let timed = counters.enabled;
        let seg = &mut self.segments;
        if FRICTION {
            seg.cross_shear.clear();
            seg.cross_shear
                .extend(seg.cross.iter().map(|&k| pairs.shear[k as usize]));
        }
        {
            let tb = &seg.cross_tb[..];
            let tasks = tb.len() - 1;
            let cross_busy = &seg.cross_busy.0;
            let outs = split_at_bounds(&mut seg.cross_out, tb, 1);
            let shears = split_at_bounds(&mut seg.cross_shear, tb, 1);
            let cross = &seg.cross;
            let busy = outs
                .into_par_iter()
                .zip(shears)
                .enumerate()
                .map(move |(t, (out, shear))| {
                    let t0 = Instant::now();
                    let mut dummy = [0.0; 3];
                    for (e, (c, o)) in cross[tb[t]..tb[t + 1]].iter().zip(out).enumerate() {
                        let k = *c as usize;
                        let (i, j) = (keys[k].i(), keys[k].j());
                        let s = if FRICTION { &mut shear[e] } else { &mut dummy };
                        *o = eval_pair::<Law, FRICTION, VISCOUS, RELEASE>(
                            bodies, &kern, &pair_k[k], release, k, i, j, s,
                        );
                    }
                    busy_since(t0, &cross_busy[t])
                })
                .reduce(no_busy, join_busy);
            if timed {
                counters.cross_tasks.add(tasks, busy.0, busy.1);
            }
        }

        counters.add_since(t_cross, |c| &mut c.pair_cross);

        // Phase 2: the segments, each on its own particles.
        let seg = &self.segments;
        let accs = split_at_bounds(&mut self.acc, &seg.bounds, 1);
        let outs = split_at_bounds(&mut pairs.out, &seg.pair_bounds, 1);
        let shears = split_at_bounds(&mut pairs.shear, &seg.pair_bounds, 1);
        let busy = accs
            .into_par_iter()
            .zip(outs)
            .zip(shears)
            .enumerate()
            .map(move |(q, ((acc, out), shear))| {
                let t0 = Instant::now();
                let (base, end) = (seg.bounds[q], seg.bounds[q + 1]);
                let (kb, ke) = (seg.pair_bounds[q], seg.pair_bounds[q + 1]);
                let b = &bodies[base..end];
                // Cross pairs ending here: their indices precede all of this segment's pairs.
                for &c in &seg.incoming[seg.incoming_bounds[q]..seg.incoming_bounds[q + 1]] {
                    if let Some(ct) = &seg.cross_out[c as usize] {
                        let j = keys[seg.cross[c as usize] as usize].j();
                        add_to_j::<FRICTION>(&mut acc[j - base], ct);
                    }
                }
                // Own pairs in order: runs of internal pairs between the cross pairs.
                let (c0, c1) = (seg.cross_bounds[q], seg.cross_bounds[q + 1]);
                let mut k = kb;
                let cross_shear = &seg.cross_shear;
                for (c, (&ck, ct)) in seg.cross[c0..c1]
                    .iter()
                    .zip(&seg.cross_out[c0..c1])
                    .enumerate()
                {
                    let ck = ck as usize;
                    let (a, z) = (k - kb, ck - kb);
                    let s = if FRICTION {
                        &mut shear[a..z]
                    } else {
                        &mut [][..]
                    };
                    scatter_run::<Law, FRICTION, VISCOUS, RELEASE>(
                        b,
                        acc,
                        base,
                        &kern,
                        release,
                        k,
                        &keys[k..ck],
                        &pair_k[k..ck],
                        &mut out[a..z],
                        s,
                    );
                    out[z] = PairForce::default();
                    if FRICTION {
                        shear[z] = cross_shear[c0 + c];
                    }
                    if let Some(ct) = ct {
                        out[z] = record(ct);
                        let i = keys[ck].i();
                        add_to_i::<FRICTION>(&mut acc[i - base], ct);
                    }
                    k = ck + 1;
                }
                let (a, z) = (k - kb, ke - kb);
                let s = if FRICTION {
                    &mut shear[a..z]
                } else {
                    &mut [][..]
                };
                scatter_run::<Law, FRICTION, VISCOUS, RELEASE>(
                    b,
                    acc,
                    base,
                    &kern,
                    release,
                    k,
                    &keys[k..ke],
                    &pair_k[k..ke],
                    &mut out[a..z],
                    s,
                );
                busy_since(t0, &seg.seg_busy.0[q])
            })
            .reduce(no_busy, join_busy);
        if timed {
            counters.segment_tasks.add(seg.count(), busy.0, busy.1);
        }
    }
}

/// One task's busy time since `t0`, added (ns) to the task's `total` since the split, and
/// returned as (slowest, sum) for [`crate::counters::TaskBusy`].
fn busy_since(t0: Instant, total: &AtomicU64) -> (Duration, Duration) {
    let d = t0.elapsed();
    total.fetch_add(d.as_nanos() as u64, Ordering::Relaxed);
    (d, d)
}

fn no_busy() -> (Duration, Duration) {
    (Duration::ZERO, Duration::ZERO)
}

fn join_busy(a: (Duration, Duration), b: (Duration, Duration)) -> (Duration, Duration) {
    (a.0.max(b.0), a.1 + b.1)
}

/// Contacts of one wall with its candidate particles `cand` (slots) in one chunk whose first
/// slot is `base`: adds to the particles' sums `acc` (chunk slots), the chunk's load on the
/// wall `aw` and the chunk's `flag`; updates the sphere–wall history `wsh` (chunk slots ×
/// `stride`, column `fq` for a frictional wall, `usize::MAX` otherwise).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn wall_contacts<L: ContactModel, const FRICTION: bool, const VISCOUS: bool>(
    wall: &Wall,
    wi: usize,
    fq: usize,
    stride: usize,
    cand: &[u32],
    base: usize,
    law: &L,
    dt: f64,
    bodies: &[Body],
    acc: &mut [Acc],
    wsh: &mut [Vec3],
    aw: &mut WallAcc,
    flag: &mut ChunkFlag,
) {
    for &slot in cand {
        let i = slot as usize;
        let k = i - base;
        let b = &bodies[k];
        let (x, r) = (b.x, b.r);
        let Some(cw) = wall.contact(x, r) else {
            if FRICTION && fq != usize::MAX {
                wsh[k * stride + fq] = [0.0; 3];
            }
            continue;
        };
        let delta = cw.overlap;
        // Lost only when wholly beyond the wall (a half-space): a centre just past it is
        // pushed back along the inward normal.
        if delta > 2.0 * r && (flag.kind == Problem::None || i < flag.slot) {
            *flag = ChunkFlag {
                slot: i,
                kind: Problem::Escape,
                wall: wi,
            };
        }
        let shear = (FRICTION && fq != usize::MAX).then(|| &mut wsh[k * stride + fq]);
        let wf = law.wall::<FRICTION, VISCOUS>(b, &cw, wall.friction, dt, shear);
        let a = &mut acc[k];
        if FRICTION && fq != usize::MAX {
            a.t = add(a.t, wf.torque);
        }
        a.f = add(a.f, wf.force);
        let cp = axpy(x, -wf.arm, cw.normal);
        aw.force = sub(aw.force, wf.force);
        aw.moment = sub(aw.moment, cross(sub(cp, wall.reference_point()), wf.force));
        aw.contacts += 1;
        aw.stiffness += wf.stiffness;
    }
}

impl ForcePass {
    /// Walls, gravity, local damping and the second half kick, per chunk of particles, from
    /// the pair sums in `acc`; writes the particles' force, torque, velocity and spin.
    // Not inlined: one call per step, and profiles show the stage by name.
    #[inline(never)]
    fn finish_impl<
        const FRICTION: bool,
        const VISCOUS: bool,
        const DAMP: bool,
        const GRAV: bool,
    >(
        &mut self,
        s: &mut PassState<'_>,
        law: &Law,
        params: &IntegrationParameters,
        at: PassStep,
    ) -> Result<(), StepError> {
        let dt = at.dt;
        let n = s.particles.len();
        let n_walls = s.walls.len();
        let n_chunks = n.div_ceil(PARTICLE_CHUNK);
        let stride = wall_stride(s.walls);
        self.wall_acc.clear();
        let wall_chunk = n_walls.max(1);
        self.wall_acc
            .resize(n_chunks * wall_chunk, WallAcc::default());
        self.flags.clear();
        self.flags.resize(n_chunks, ChunkFlag::default());
        if s.wall_shear.len() != n * stride {
            s.wall_shear.resize(n * stride, [0.0; 3]);
        }
        assert!(n_walls <= 16, "at most 16 walls are supported");
        // Index of each wall among the frictional walls (usize::MAX if frictionless).
        let mut fric_slot = [usize::MAX; 16];
        let mut q = 0;
        for (w, wall) in s.walls.iter().enumerate() {
            if wall.friction > 0.0 {
                fric_slot[w] = q;
                q += 1;
            }
        }
        let law = *law;
        let pair_dt = at.pair_dt;
        let alpha = params.local_damping;
        let g = params.gravity.unwrap_or([0.0; 3]);
        let h = 0.5 * dt;
        let walls = &*s.walls;
        let (cand, cand_start) = (&self.wall_cand, &self.wall_cand_start);
        let bodies = &self.bodies;
        let p = &mut *s.particles;
        let (mass, inv_mass, inv_inertia) = (&p.mass, &p.inv_mass, &p.inv_inertia);
        p.force
            .par_chunks_mut(PARTICLE_CHUNK)
            .zip(p.torque.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.velocity.par_chunks_mut(PARTICLE_CHUNK))
            .zip(p.omega.par_chunks_mut(PARTICLE_CHUNK))
            .zip(self.acc.par_chunks_mut(PARTICLE_CHUNK))
            .zip(s.wall_shear.par_chunks_mut(PARTICLE_CHUNK * stride))
            .zip(self.wall_acc.par_chunks_mut(wall_chunk))
            .zip(self.flags.par_iter_mut())
            .with_min_len(MIN_CHUNKS_PER_TASK)
            .enumerate()
            .for_each(
                move |(c, (((((((fs, ts), vs), ws), accs), wsh), wacc), flag))| {
                    let base = c * PARTICLE_CHUNK;
                    let m = fs.len();
                    let bs = &bodies[base..base + m];
                    for (wi, (wall, aw)) in walls.iter().zip(wacc.iter_mut()).enumerate() {
                        let e = c * n_walls + wi;
                        let list = &cand[cand_start[e] as usize..cand_start[e + 1] as usize];
                        wall_contacts::<Law, FRICTION, VISCOUS>(
                            wall,
                            wi,
                            fric_slot[wi],
                            stride,
                            list,
                            base,
                            &law,
                            pair_dt,
                            bs,
                            accs,
                            wsh,
                            aw,
                            flag,
                        );
                    }
                    let range = base..base + m;
                    let (mass, inv_mass, inv_inertia) = (
                        &mass[range.clone()],
                        &inv_mass[range.clone()],
                        &inv_inertia[range],
                    );
                    let (ts, vs, ws, accs) = (&mut ts[..m], &mut vs[..m], &mut ws[..m], &accs[..m]);
                    for k in 0..m {
                        let mut f = accs[k].f;
                        let mut t = accs[k].t;
                        let v = bs[k].v;
                        let w = bs[k].w;
                        if GRAV {
                            f = axpy(f, mass[k], g);
                        }
                        if DAMP {
                            for d in 0..3 {
                                f[d] -= alpha * f[d].abs() * sign(v[d]);
                                t[d] -= alpha * t[d].abs() * sign(w[d]);
                            }
                        }
                        fs[k] = f;
                        ts[k] = t;
                        let vn = axpy(v, h * inv_mass[k], f);
                        let wn = axpy(w, h * inv_inertia[k], t);
                        vs[k] = vn;
                        ws[k] = wn;
                        // A non-finite force or torque makes the new velocity or spin non-finite
                        // (v + (h/m) F with finite h/m, also for h = 0), and a sum of finite
                        // values of physical size stays finite: one test covers all five vectors.
                        let x = bs[k].x;
                        let probe = (vn[0] + vn[1] + vn[2])
                            + (wn[0] + wn[1] + wn[2])
                            + (x[0] + x[1] + x[2]);
                        let i = base + k;
                        if !probe.is_finite() {
                            // A grain whose own position, velocity or spin was already
                            // non-finite before its forces (the source) is reported before
                            // the grains it made non-finite through their contacts.
                            let own = !(is_finite(x) && is_finite(v) && is_finite(w));
                            let kind = if own {
                                Problem::NonFiniteState
                            } else {
                                Problem::NonFiniteLoad
                            };
                            let replace = match (kind, flag.kind) {
                                (_, Problem::None) => true,
                                (Problem::NonFiniteState, Problem::NonFiniteState)
                                | (
                                    Problem::NonFiniteLoad,
                                    Problem::NonFiniteLoad | Problem::Escape,
                                ) => i < flag.slot,
                                (Problem::NonFiniteState, _) => true,
                                _ => false,
                            };
                            if replace {
                                *flag = ChunkFlag {
                                    slot: i,
                                    kind,
                                    wall: 0,
                                };
                            }
                        }
                    }
                },
            );
        for (wi, wall) in s.walls.iter_mut().enumerate() {
            let mut f = [0.0; 3];
            let mut m = [0.0; 3];
            let mut cnt = 0;
            let mut k = 0.0;
            for c in 0..n_chunks {
                let a = &self.wall_acc[c * n_walls + wi];
                f = add(f, a.force);
                m = add(m, a.moment);
                cnt += a.contacts;
                k += a.stiffness;
            }
            wall.stiffness = k;
            wall.force = f;
            wall.moment = m;
            wall.n_contacts = cnt;
        }
        let source = self
            .flags
            .iter()
            .find(|f| f.kind == Problem::NonFiniteState);
        if let Some(fl) = source.or_else(|| self.flags.iter().find(|f| f.kind != Problem::None)) {
            let id = s.particles.id[fl.slot];
            return Err(match fl.kind {
                Problem::NonFiniteLoad => StepError::NonFinite {
                    id,
                    step: at.step,
                    what: "force or torque",
                },
                Problem::NonFiniteState => StepError::NonFinite {
                    id,
                    step: at.step,
                    what: "position, velocity or spin",
                },
                Problem::Escape | Problem::None => StepError::Escaped {
                    id,
                    step: at.step,
                    wall: fl.wall,
                },
            });
        }
        Ok(())
    }
}

#[inline(always)]
pub(super) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::particles::NewParticle;
    use crate::dynamics::Material;
    use crate::pipeline::World;
    use rand::{Rng, SeedableRng};

    /// Lattice spacing of the test packing, m.
    const H: f64 = 1.97e-3;

    /// 16 × 16 × 20 = 5120 polydisperse frictional, damped spheres (radius 0.975 to 1 mm) on a
    /// jittered cubic lattice of spacing `H`, so that about half the neighbours overlap (by up
    /// to 30 um), with random velocities and spins; gravity if asked. With `scrambled` the
    /// spheres take their slots in random order (as fragments do after much crushing), so
    /// that about half the pairs of a two-way split are cross pairs.
    fn packed_world(walls: Vec<Wall>, gravity: bool, scrambled: bool) -> World {
        let material = Material {
            friction: 0.5,
            restitution: Some(0.5),
            ..Material::default()
        };
        let params = IntegrationParameters {
            gravity: gravity.then_some([0.0, 0.0, -9.81]),
            ..IntegrationParameters::default()
        };
        let mut w = World::new(material, params, walls).unwrap();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut ps = Vec::new();
        for a in 0..16 {
            for b in 0..16 {
                for c in 0..20 {
                    let jitter = [0, 1, 2].map(|_| rng.gen_range(-1e-5..1e-5));
                    let x = add([a as f64, b as f64, c as f64 + 0.6].map(|q| H * q), jitter);
                    let mut p = NewParticle::at_rest(x, 1e-3 * rng.gen_range(0.975..1.0));
                    p.velocity = [0, 1, 2].map(|_| rng.gen_range(-0.05..0.05));
                    p.omega = [0, 1, 2].map(|_| rng.gen_range(-50.0..50.0));
                    ps.push(p);
                }
            }
        }
        if scrambled {
            for k in (1..ps.len()).rev() {
                ps.swap(k, rng.gen_range(0..=k));
            }
        }
        w.add_particles(&ps);
        w.compute_forces().unwrap();
        w
    }

    fn in_pool(w: &mut World, threads: usize, steps: u64) {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| w.run(steps)).unwrap();
    }

    fn bits(v: &[Vec3]) -> Vec<[u64; 3]> {
        v.iter().map(|x| x.map(f64::to_bits)).collect()
    }

    /// The scatter sums equal, bit for bit, the per-particle sums of the pair records taken in
    /// ascending pair order through the incidence lists (no walls, no body forces, `dt` = 0),
    /// whether the pass ran on one segment or on several.
    #[test]
    fn scatter_equals_ordered_sum_of_records() {
        for threads in [1, 4] {
            let mut w = packed_world(Vec::new(), false, false);
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| w.compute_forces()).unwrap();
            assert_eq!(
                w.pass.segments.count(),
                threads,
                "segments for {threads} threads"
            );
            if threads > 1 {
                assert!(!w.pass.segments.cross.is_empty(), "no cross pair to test");
            }
            let touching = w.pairs.n_touching();
            assert!(touching > w.particles.len(), "only {touching} contacts");
            let pr = &w.pairs;
            for i in 0..w.particles.len() {
                let (mut f, mut t) = ([0.0; 3], [0.0; 3]);
                let r = w.particles.radius[i];
                let e = &pr.incidence
                    [pr.incidence_start[i] as usize..pr.incidence_start[i + 1] as usize];
                for &e in e {
                    let o = &pr.out[(e >> 1) as usize];
                    if e & 1 == 0 {
                        f = add(f, o.force);
                    } else {
                        f = sub(f, o.force);
                    }
                    t = axpy(t, o.arm(r), o.torque_dir);
                }
                assert_eq!(
                    bits(&[f, t]),
                    bits(&[w.particles.force[i], w.particles.torque[i]])
                );
            }
        }
    }

    /// With walls (one frictional) and gravity, 1, 3 and 4 threads give bitwise identical
    /// trajectories over 100 steps, in spatial slot order and in random slot order.
    #[test]
    fn segments_do_not_change_results() {
        for scrambled in [false, true] {
            segments_do_not_change_results_in(scrambled);
        }
    }

    /// In random slot order about half the pairs of a two-way split are cross pairs; the
    /// first phase gives each task an equal run of them, and the split is counted.
    #[test]
    fn cross_pairs_of_a_scrambled_packing_are_shared_equally_between_tasks() {
        let mut w = packed_world(Vec::new(), false, true);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        w.counters = Counters::default();
        pool.install(|| {
            w.rebuild_neighbours();
            w.compute_forces()
        })
        .unwrap();
        let sp = w.counters.pair_split;
        assert_eq!((sp.splits, sp.tasks), (1, 2), "{sp:?}");
        assert_eq!(sp.pairs, w.pairs.keys.len() as u64);
        let cf = sp.cross_fraction().unwrap();
        assert!((0.4..0.6).contains(&cf), "cross fraction {cf}");
        // A first split (no time measured yet) gives equal runs; later ones follow the
        // measured time (`cross_runs_give_each_task_an_equal_share_of_the_measured_time`).
        let mut seg = Segments::default();
        seg.plan(&w.pairs.keys, w.particles.len(), 2, 1);
        let tb = &seg.cross_tb;
        let (a, b) = (tb[1] - tb[0], tb[2] - tb[1]);
        assert!(a.abs_diff(b) <= 1, "runs of {a} and {b} cross pairs");
        // With two segments every cross pair starts in the first.
        assert_eq!(seg.cross_bounds[1], seg.cross.len());
    }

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

    /// Two segments forced in a one-thread pool (the benchmark's `--segments 2`) run the
    /// two-phase scheme one task after the other, with the results of the single loop.
    #[test]
    fn forced_segments_on_one_thread_give_the_single_loops_results() {
        let base = packed_world(Vec::new(), false, true);
        let mut plain = base.clone();
        in_pool(&mut plain, 1, 50);
        assert_eq!(plain.pass.segments.count(), 1);
        let mut forced = base.clone();
        forced.set_pair_segments(Some(2));
        in_pool(&mut forced, 1, 50);
        assert_eq!(forced.pass.segments.count(), 2);
        assert!(bits(&plain.particles.position) == bits(&forced.particles.position));
        assert!(bits(&plain.particles.force) == bits(&forced.particles.force));
        assert!(bits(&plain.pairs.shear) == bits(&forced.pairs.shear));
        assert!(plain.pairs.out == forced.pairs.out);
    }

    fn segments_do_not_change_results_in(scrambled: bool) {
        // Each wall slightly overlaps the outermost spheres: bottom, top, a side plane and a
        // cylinder around the lattice (corner column at 15/sqrt(2) H from the axis).
        let c = 7.5 * H;
        let walls = vec![
            Wall::plane([0.0, 0.0, 0.6 * H - 0.98e-3], [0.0, 0.0, 1.0]).with_friction(0.3),
            Wall::plane([0.0, 0.0, 19.6 * H + 0.98e-3], [0.0, 0.0, -1.0]),
            Wall::plane([-0.98e-3, 0.0, 0.0], [1.0, 0.0, 0.0]),
            Wall::cylinder(c, c, c * 2f64.sqrt() + 0.99e-3),
        ];
        let base = packed_world(walls, true, scrambled);
        let mut runs = Vec::new();
        for threads in [1, 3, 4] {
            let mut w = base.clone();
            in_pool(&mut w, threads, 100);
            assert_eq!(w.pass.segments.count(), threads);
            runs.push(w);
        }
        let a = &runs[0];
        assert!(
            a.walls.iter().all(|w| w.n_contacts > 0),
            "a wall has no contact"
        );
        for b in &runs[1..] {
            let (pa, pb) = (&a.particles, &b.particles);
            assert!(bits(&pa.position) == bits(&pb.position));
            assert!(bits(&pa.velocity) == bits(&pb.velocity));
            assert!(bits(&pa.omega) == bits(&pb.omega));
            assert!(bits(&pa.force) == bits(&pb.force));
            assert!(bits(&pa.torque) == bits(&pb.torque));
            assert!(bits(&a.pairs.shear) == bits(&b.pairs.shear));
            assert!(bits(&a.wall_shear) == bits(&b.wall_shear));
            assert!(a.pairs.out == b.pairs.out);
            for (wa, wb) in a.walls.iter().zip(&b.walls) {
                assert!(bits(&[wa.force, wa.moment]) == bits(&[wb.force, wb.moment]));
            }
        }
    }
}
