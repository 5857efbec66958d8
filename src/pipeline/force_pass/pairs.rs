//! The pair stage of the force pass (see the module documentation of [`super`]): the sibling
//! releases of the step, the per-pair constants, and every listed pair evaluated by the
//! contact law's kernel and scattered onto its two particles, on one thread in a single loop
//! or on several in the two phases of the split ([`super::segments`]).
//!
//! Invariants: every particle's pair sums (its [`Acc`]) take their terms in ascending pair
//! order, whatever the number of threads or segments, so results are bitwise identical for
//! any split; every listed pair leaves its record (zero when not touching) and its
//! tangential history; a released sibling pair is frictionless with its allowance and its
//! history cleared.

use super::segments::{busy_since, join_busy, no_busy, split_at_bounds};
use super::{Acc, ForcePass, Law, PassState, MIN_CHUNKS_PER_TASK, PARTICLE_CHUNK};
use crate::counters::Counters;
use crate::dynamics::contact_model::{Body, Contact, ContactModel};
use crate::dynamics::ParticleSet;
use crate::geometry::pairs::{PairForce, PairKey};
use crate::geometry::PairList;
use crate::math::*;
use crate::pipeline::release::SiblingRelease;
use rayon::prelude::*;
use std::time::Instant;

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
    pub(super) fn prepare_release(&mut self, s: &mut PassState<'_>, law: &Law) {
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
    pub(super) fn pair_scatter<const FRICTION: bool, const VISCOUS: bool, const RELEASE: bool>(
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
