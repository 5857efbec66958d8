//! Per-particle loads from the last force evaluation: the average stress tensor, the largest
//! normal contact force and the number of contacts. The tensor is the sum of
//! [`crate::breakage::stress_from_contacts`], taken with the same [`StressSum`] from the
//! contact arms (tests/it/core_stress.rs checks the two against each other on a loaded packing).

use super::world::World;
use crate::breakage::StressSum;
use crate::dynamics::particles::NO_PARENT;
use crate::math::*;
use rayon::prelude::*;

/// Loads of every particle, in slot order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleLoads {
    /// Average stress tensor of each particle, Pa, compression positive, symmetrised, as the
    /// upper triangle `[xx, xy, xz, yy, yz, zz]`:
    /// sigma_ab = -(1/V) sum_c (x_c - x_p)_a F_b^c, V = (4/3) pi r^3, over every contact c
    /// (walls included), x_c the contact point and F^c the force on the particle.
    pub stress: Vec<[f64; 6]>,
    /// Largest normal contact force on each particle, N.
    pub fmax: Vec<f64>,
    /// Number of contacts (other particles and walls).
    pub coordination: Vec<u32>,
    /// What carries each particle's largest normal contact force.
    pub fmax_partner: Vec<Partner>,
}

/// The body on the other side of a contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Partner {
    /// No contact.
    #[default]
    None,
    /// The particle in this slot.
    Grain(usize),
    /// The wall of this index.
    Wall(usize),
}

/// Which contacts enter [`ParticleLoads`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LoadOptions {
    /// Leave out the contact of two fragments of the same parent (siblings): their stress,
    /// largest force and contact count are then those of the other contacts alone.
    pub exclude_siblings: bool,
}

impl World {
    /// Computes [`ParticleLoads`] from the contact forces of the last step (in parallel,
    /// deterministic: each particle sums its own contacts in a fixed order).
    ///
    /// Grain–grain contacts enter with their full force of the step. Wall contacts enter with
    /// their elastic normal force plus, on frictional walls, the tangential force -kt s of the
    /// stored history s; their viscous normal damping (which needs the mid-step velocity) is
    /// left out.
    pub fn particle_loads(&self) -> ParticleLoads {
        self.particle_loads_with(LoadOptions::default())
    }

    /// [`World::particle_loads`] over the contacts that `opt` keeps.
    pub fn particle_loads_with(&self, opt: LoadOptions) -> ParticleLoads {
        let p = &self.particles;
        let pairs = &self.pairs;
        let walls = &self.walls;
        let law = self.law;
        let n = p.len();
        let valid = pairs.incidence_start.len() == n + 1;
        // Layout of the sphere–wall tangential history (see `World::wall_shear`).
        let stride = walls.iter().filter(|w| w.friction > 0.0).count().max(1);
        let has_wall_shear = self.wall_shear.len() == n * stride;
        let per: Vec<([f64; 6], f64, u32, Partner)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut s = StressSum::default();
                let mut fmax = 0.0f64;
                let mut nc = 0u32;
                let mut partner = Partner::None;
                let mut add_contact = |b: Vec3, f: Vec3, fnorm: f64, with: Partner| {
                    s.add(b, f);
                    if fnorm > fmax || partner == Partner::None {
                        fmax = fmax.max(fnorm);
                        partner = with;
                    }
                    nc += 1;
                };
                if valid {
                    let a = pairs.incidence_start[i] as usize;
                    let b = pairs.incidence_start[i + 1] as usize;
                    for &e in &pairs.incidence[a..b] {
                        let k = (e >> 1) as usize;
                        let o = &pairs.out[k];
                        if !o.is_touching() {
                            continue;
                        }
                        let (pi, pj) = (pairs.i(k), pairs.j(k));
                        if opt.exclude_siblings
                            && p.parent[pi] != NO_PARENT
                            && p.parent[pi] == p.parent[pj]
                        {
                            continue;
                        }
                        let d = sub(p.position[pj], p.position[pi]);
                        let nrm = scale(d, 1.0 / norm(d));
                        if e & 1 == 0 {
                            let b = scale(nrm, o.arm(p.radius[pi]));
                            add_contact(b, o.force, o.normal_force, Partner::Grain(pj));
                        } else {
                            let f = scale(o.force, -1.0);
                            let b = scale(nrm, -o.arm(p.radius[pj]));
                            add_contact(b, f, o.normal_force, Partner::Grain(pi));
                        }
                    }
                }
                let x = p.position[i];
                let r = p.radius[i];
                let mut n_fric = 0usize;
                for (wi, w) in walls.iter().enumerate() {
                    let fq = n_fric;
                    if w.friction > 0.0 {
                        n_fric += 1;
                    }
                    if let Some(c) = w.contact(x, r) {
                        let fel = law.hertz_force(r, c.overlap);
                        let arm = r - 0.5 * c.overlap;
                        let mut f = scale(c.normal, fel);
                        if w.friction > 0.0 && has_wall_shear {
                            // Tangential force of the step: -kt s with the (capped) history s.
                            let kt = 8.0 * law.g_star * (r * c.overlap).sqrt();
                            f = axpy(f, -kt, self.wall_shear[i * stride + fq]);
                        }
                        add_contact(scale(c.normal, -arm), f, fel, Partner::Wall(wi));
                    }
                }
                (s.tensor(r), fmax, nc, partner)
            })
            .collect();
        ParticleLoads {
            stress: per.iter().map(|e| e.0).collect(),
            fmax: per.iter().map(|e| e.1).collect(),
            coordination: per.iter().map(|e| e.2).collect(),
            fmax_partner: per.iter().map(|e| e.3).collect(),
        }
    }

    /// Normal force of the contact of particle `i` with its sibling (the particle of the
    /// same parent), N; 0 for an original grain or when the two do not touch.
    pub fn sibling_contact_force(&self, i: usize) -> f64 {
        let p = &self.particles;
        let pairs = &self.pairs;
        if p.parent[i] == NO_PARENT || pairs.incidence_start.len() != p.len() + 1 {
            return 0.0;
        }
        let a = pairs.incidence_start[i] as usize;
        let b = pairs.incidence_start[i + 1] as usize;
        pairs.incidence[a..b]
            .iter()
            .map(|&e| (e >> 1) as usize)
            .filter(|&k| pairs.out[k].is_touching())
            .filter(|&k| {
                let other = if pairs.i(k) == i {
                    pairs.j(k)
                } else {
                    pairs.i(k)
                };
                p.parent[other] == p.parent[i]
            })
            .map(|k| pairs.out[k].normal_force)
            .sum()
    }
}
