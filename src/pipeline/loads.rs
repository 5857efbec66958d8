//! Per-particle loads from the last force evaluation: the average stress tensor, the largest
//! normal contact force and the number of contacts. The tensor is the sum of
//! [`crate::breakage::stress_from_contacts`], taken with the same [`StressSum`] from the
//! contact arms (tests/it/core_stress.rs checks the two against each other on a loaded packing).

use super::world::World;
use crate::breakage::StressSum;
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
        let p = &self.particles;
        let pairs = &self.pairs;
        let walls = &self.walls;
        let law = self.law;
        let n = p.len();
        let valid = pairs.incidence_start.len() == n + 1;
        // Layout of the sphere–wall tangential history (see `World::wall_shear`).
        let stride = walls.iter().filter(|w| w.friction > 0.0).count().max(1);
        let has_wall_shear = self.wall_shear.len() == n * stride;
        let per: Vec<([f64; 6], f64, u32)> = (0..n)
            .into_par_iter()
            .map(|i| {
                let mut s = StressSum::default();
                let mut fmax = 0.0f64;
                let mut nc = 0u32;
                let mut add_contact = |b: Vec3, f: Vec3, fnorm: f64| {
                    s.add(b, f);
                    fmax = fmax.max(fnorm);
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
                        let d = sub(p.position[pj], p.position[pi]);
                        let nrm = scale(d, 1.0 / norm(d));
                        if e & 1 == 0 {
                            add_contact(scale(nrm, o.arm(p.radius[pi])), o.force, o.normal_force);
                        } else {
                            let f = scale(o.force, -1.0);
                            add_contact(scale(nrm, -o.arm(p.radius[pj])), f, o.normal_force);
                        }
                    }
                }
                let x = p.position[i];
                let r = p.radius[i];
                let mut n_fric = 0usize;
                for w in walls {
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
                        add_contact(scale(c.normal, -arm), f, fel);
                    }
                }
                (s.tensor(r), fmax, nc)
            })
            .collect();
        ParticleLoads {
            stress: per.iter().map(|e| e.0).collect(),
            fmax: per.iter().map(|e| e.1).collect(),
            coordination: per.iter().map(|e| e.2).collect(),
        }
    }
}
