//! The Verlet list of sphere–sphere pairs with their tangential history, and the per-particle
//! incidence lists used to gather pair forces deterministically.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// The packed key of a listed pair of particle slots (i, j), i < j: `(i << 32) | j`.
///
/// Invariant: keys order like (i, j) lexicographically, so a list sorted by key is sorted
/// by first slot, then second slot (the force pass's summation order rests on it). Slots
/// are below 2^32. Serialized as the bare `u64` (checkpoints hold the packed value).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize,
)]
#[serde(transparent)]
#[repr(transparent)]
pub struct PairKey(u64);

impl PairKey {
    /// The key of slots `i` < `j` (both below 2^32; checked in debug builds).
    #[inline(always)]
    pub fn new(i: usize, j: usize) -> Self {
        debug_assert!(i < j && j <= u32::MAX as usize, "pair ({i}, {j})");
        Self(((i as u64) << 32) | j as u64)
    }

    /// The key of slots `a` and `b` in either order (`a` != `b`).
    #[inline(always)]
    pub fn ordered(a: usize, b: usize) -> Self {
        if a < b {
            Self::new(a, b)
        } else {
            Self::new(b, a)
        }
    }

    /// First (lower) slot.
    #[inline(always)]
    pub fn i(self) -> usize {
        (self.0 >> 32) as usize
    }

    /// Second (higher) slot.
    #[inline(always)]
    pub fn j(self) -> usize {
        (self.0 & 0xffff_ffff) as usize
    }

    /// The packed value `(i << 32) | j`.
    #[inline(always)]
    pub fn bits(self) -> u64 {
        self.0
    }

    /// The key of a packed value `(i << 32) | j` (as stored in checkpoints).
    #[inline(always)]
    pub fn from_bits(bits: u64) -> Self {
        Self(bits)
    }
}

/// Result of the force evaluation of one listed pair (all zero when the spheres do not touch).
///
/// One cache line (64 bytes): the lever arms are not stored, they follow from the overlap,
/// arm = r - delta/2 for either sphere ([`PairForce::arm`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C, align(64))]
pub struct PairForce {
    /// Total contact force on the first sphere `i`, N (the second gets its opposite).
    pub force: Vec3,
    /// n × Ft_i, N (n the unit normal from i to j, Ft_i the tangential force on i): the torque
    /// on i is `arm(r_i)` times it and the torque on j is `arm(r_j)` times it.
    pub torque_dir: Vec3,
    /// Magnitude of the normal force (elastic plus damping, >= 0), N.
    pub normal_force: f64,
    /// Overlap delta, m (0 when not touching).
    pub overlap: f64,
}

impl PairForce {
    /// True when the spheres touched in this evaluation (delta > 0).
    #[inline(always)]
    pub fn is_touching(&self) -> bool {
        self.overlap > 0.0
    }

    /// Distance from the centre of a member of radius `r` (m) to the contact point,
    /// r - delta/2, m (the same arithmetic as the force evaluation).
    #[inline(always)]
    pub fn arm(&self, r: f64) -> f64 {
        r - 0.5 * self.overlap
    }
}

/// The listed pairs, sorted by (i, j) with i < j, in the current particle slots.
#[derive(Clone, Debug, Default)]
pub struct PairList {
    /// Sorted pair keys (i, j), i < j.
    pub keys: Vec<PairKey>,
    /// Accumulated tangential displacement of j relative to i at the contact, m; zero for
    /// pairs not in contact. Empty when the scene has no friction.
    pub shear: Vec<Vec3>,
    /// Outputs of the last force evaluation, one per pair.
    pub out: Vec<PairForce>,
    /// incidence_start[p]..incidence_start[p+1] indexes `incidence` for particle p.
    pub incidence_start: Vec<u32>,
    /// 2 × pair index + (1 if p is the pair's j): in ascending pair order for each particle.
    pub incidence: Vec<u32>,
    scratch_keys: Vec<PairKey>,
    scratch_shear: Vec<Vec3>,
}

impl PairList {
    /// Number of listed pairs.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// True when no pair is listed.
    pub fn is_empty(&self) -> bool {
        self.keys.is_empty()
    }

    /// First slot of pair `k`.
    #[inline(always)]
    pub fn i(&self, k: usize) -> usize {
        self.keys[k].i()
    }

    /// Second slot of pair `k`.
    #[inline(always)]
    pub fn j(&self, k: usize) -> usize {
        self.keys[k].j()
    }

    /// Number of pairs in contact in the last force evaluation.
    pub fn n_touching(&self) -> usize {
        self.out.iter().filter(|o| o.is_touching()).count()
    }

    /// Replaces the list by `new_keys` (sorted), carrying the shear history of pairs present in
    /// both lists when `keep_shear` (a linear merge: both lists are sorted in the same slots).
    pub fn replace(&mut self, new_keys: &mut Vec<PairKey>, n_particles: usize, keep_shear: bool) {
        std::mem::swap(&mut self.scratch_keys, &mut self.keys);
        std::mem::swap(&mut self.keys, new_keys);
        if keep_shear {
            std::mem::swap(&mut self.scratch_shear, &mut self.shear);
            self.shear.clear();
            self.shear.resize(self.keys.len(), [0.0; 3]);
            let (old_k, old_s) = (&self.scratch_keys, &self.scratch_shear);
            // A previous list without history (friction just switched on) carries nothing.
            let old_k = if old_s.len() == old_k.len() {
                &old_k[..]
            } else {
                &[]
            };
            let mut a = 0usize;
            for (b, &k) in self.keys.iter().enumerate() {
                while a < old_k.len() && old_k[a] < k {
                    a += 1;
                }
                if a < old_k.len() && old_k[a] == k {
                    self.shear[b] = old_s[a];
                }
            }
        } else {
            self.shear.clear();
        }
        self.out.clear();
        self.out.resize(self.keys.len(), PairForce::default());
        self.build_incidence(n_particles);
    }

    fn build_incidence(&mut self, n: usize) {
        self.incidence_start.clear();
        self.incidence_start.resize(n + 1, 0);
        for &k in &self.keys {
            self.incidence_start[k.i() + 1] += 1;
            self.incidence_start[k.j() + 1] += 1;
        }
        for p in 1..=n {
            self.incidence_start[p] += self.incidence_start[p - 1];
        }
        self.incidence.clear();
        self.incidence.resize(2 * self.keys.len(), 0);
        let mut fill = self.incidence_start[..n].to_vec();
        for (idx, &k) in self.keys.iter().enumerate() {
            let (i, j) = (k.i(), k.j());
            self.incidence[fill[i] as usize] = 2 * idx as u32;
            fill[i] += 1;
            self.incidence[fill[j] as usize] = 2 * idx as u32 + 1;
            fill[j] += 1;
        }
    }

    /// Re-expresses the list after the particles were renumbered: `map[old] = new` slot, or
    /// `u32::MAX` for a removed particle (its pairs are dropped). The list is re-sorted; the
    /// incidence lists and outputs are invalid until the next [`PairList::replace`].
    pub fn remap(&mut self, map: &[u32]) {
        let has_shear = !self.shear.is_empty();
        let mut entries: Vec<(PairKey, Vec3)> = Vec::with_capacity(self.keys.len());
        for (idx, &k) in self.keys.iter().enumerate() {
            let a = map[k.i()];
            let b = map[k.j()];
            if a == u32::MAX || b == u32::MAX {
                continue;
            }
            let s = if has_shear { self.shear[idx] } else { [0.0; 3] };
            // The history is the displacement of j relative to i: it changes sign if the
            // renumbering swaps the pair's order.
            let (p, q, s) = if a < b {
                (a, b, s)
            } else {
                (b, a, crate::math::scale(s, -1.0))
            };
            entries.push((PairKey::new(p as usize, q as usize), s));
        }
        entries.sort_unstable_by_key(|e| e.0);
        self.keys = entries.iter().map(|e| e.0).collect();
        if has_shear {
            self.shear = entries.iter().map(|e| e.1).collect();
        }
        self.out.clear();
        self.out.resize(self.keys.len(), PairForce::default());
        self.incidence_start.clear();
        self.incidence.clear();
    }
}
