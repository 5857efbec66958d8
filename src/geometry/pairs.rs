//! The Verlet list of sphere–sphere pairs with their tangential history, and the per-particle
//! incidence lists used to gather pair forces deterministically.

use crate::math::Vec3;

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
    /// Sorted keys `(i << 32) | j`.
    pub keys: Vec<u64>,
    /// Accumulated tangential displacement of j relative to i at the contact, m; zero for
    /// pairs not in contact. Empty when the scene has no friction.
    pub shear: Vec<Vec3>,
    /// Outputs of the last force evaluation, one per pair.
    pub out: Vec<PairForce>,
    /// incidence_start[p]..incidence_start[p+1] indexes `incidence` for particle p.
    pub incidence_start: Vec<u32>,
    /// 2 × pair index + (1 if p is the pair's j): in ascending pair order for each particle.
    pub incidence: Vec<u32>,
    scratch_keys: Vec<u64>,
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
        (self.keys[k] >> 32) as usize
    }

    /// Second slot of pair `k`.
    #[inline(always)]
    pub fn j(&self, k: usize) -> usize {
        (self.keys[k] & 0xffff_ffff) as usize
    }

    /// Number of pairs in contact in the last force evaluation.
    pub fn n_touching(&self) -> usize {
        self.out.iter().filter(|o| o.is_touching()).count()
    }

    /// Replaces the list by `new_keys` (sorted), carrying the shear history of pairs present in
    /// both lists when `keep_shear` (a linear merge: both lists are sorted in the same slots).
    pub fn replace(&mut self, new_keys: &mut Vec<u64>, n_particles: usize, keep_shear: bool) {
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
            self.incidence_start[(k >> 32) as usize + 1] += 1;
            self.incidence_start[(k & 0xffff_ffff) as usize + 1] += 1;
        }
        for p in 1..=n {
            self.incidence_start[p] += self.incidence_start[p - 1];
        }
        self.incidence.clear();
        self.incidence.resize(2 * self.keys.len(), 0);
        let mut fill = self.incidence_start[..n].to_vec();
        for (idx, &k) in self.keys.iter().enumerate() {
            let i = (k >> 32) as usize;
            let j = (k & 0xffff_ffff) as usize;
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
        let mut entries: Vec<(u64, Vec3)> = Vec::with_capacity(self.keys.len());
        for (idx, &k) in self.keys.iter().enumerate() {
            let a = map[(k >> 32) as usize];
            let b = map[(k & 0xffff_ffff) as usize];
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
            entries.push((((p as u64) << 32) | q as u64, s));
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
