//! The critical time step of the stiffest contact now, for scenes whose contacts can be far
//! stiffer than those the Rayleigh step of the smallest grain assumes: sibling fragments
//! released with the full force of their overlap (`breakage.release.mode: paper`) overlap by
//! up to 1.175 parent radii, a Hertz tangent stiffness about ten times that of a contact at
//! 10 MPa.
//!
//! Invariant: the value depends only on the positions, radii and integrated masses (and the
//! walls), never on when the neighbour list was built or on forces of earlier steps, so a run
//! resumed from a checkpoint gets the same steps as one that never stopped.

use super::world::World;
use crate::math::*;

impl World {
    /// Smallest critical step of the touching contacts, s: min over sphere pairs and
    /// sphere–wall contacts of 2 sqrt(m* / k), with k = dFn/d delta = (3/2) hertz_k
    /// sqrt(R* delta) the Hertz tangent stiffness at the current overlap delta and m* the
    /// effective integrated mass (density scaling included; a wall counts as infinitely
    /// heavy, R* = r for a sphere on a wall). Infinity without contacts. The neighbour list
    /// is rebuilt first if it is stale (as the next step would).
    pub fn contact_critical_step(&mut self) -> f64 {
        if self.list_is_stale() {
            self.rebuild_neighbours();
        }
        let p = &self.particles;
        let law = self.law;
        let step = |m_inv: f64, r_eff: f64, delta: f64| {
            let k = 1.5 * law.hertz_k * (r_eff * delta).sqrt();
            2.0 * (1.0 / (m_inv * k)).sqrt()
        };
        let mut dt = f64::INFINITY;
        for k in 0..self.pairs.keys.len() {
            let (i, j) = (self.pairs.i(k), self.pairs.j(k));
            let (ri, rj) = (p.radius[i], p.radius[j]);
            let delta = ri + rj - norm(sub(p.position[j], p.position[i]));
            if delta > 0.0 {
                let r_eff = ri * rj / (ri + rj);
                dt = dt.min(step(p.inv_mass[i] + p.inv_mass[j], r_eff, delta));
            }
        }
        for i in 0..p.len() {
            for w in &self.walls {
                if let Some(c) = w.contact(p.position[i], p.radius[i]) {
                    dt = dt.min(step(p.inv_mass[i], p.radius[i], c.overlap));
                }
            }
        }
        dt
    }
}
