//! Structure-of-arrays storage of the spheres.
//!
//! Every per-particle quantity lives in its own `Vec`, indexed by the particle's current
//! slot. Slots change when particles are removed or added (breakage) or reordered for
//! cache locality; the stable identity of a grain is its `id`, which is never reused.

use crate::dynamics::integration::fines_inertia_factor;
use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// `parent` value of a grain that is not a fragment of another.
pub const NO_PARENT: u64 = u64::MAX;

/// A particle to be inserted (used by sample generation and breakage).
#[derive(Clone, Debug, PartialEq)]
pub struct NewParticle {
    /// Centre, m.
    pub position: Vec3,
    /// Velocity, m/s.
    pub velocity: Vec3,
    /// Angular velocity, rad/s.
    pub omega: Vec3,
    /// Radius, m.
    pub radius: f64,
    /// Characteristic strength drawn for the breakage criterion, Pa (`f64::INFINITY` if unbreakable).
    pub strength: f64,
    /// Stable id of the parent grain, or [`NO_PARENT`].
    pub parent: u64,
    /// Number of breakage events in the lineage (0 for an original grain).
    pub generation: u32,
}

impl NewParticle {
    /// An unbreakable grain at rest.
    pub fn at_rest(position: Vec3, radius: f64) -> Self {
        Self {
            position,
            velocity: [0.0; 3],
            omega: [0.0; 3],
            radius,
            strength: f64::INFINITY,
            parent: NO_PARENT,
            generation: 0,
        }
    }
}

/// The spheres of a scene, structure-of-arrays.
///
/// Masses are true masses (rho V); `inv_mass` and `inv_inertia` are the inverses used by the
/// integrator and include the density-scaling factor of
/// [`crate::dynamics::IntegrationParameters::density_scale`] and, for particles smaller than
/// the reference of [`crate::dynamics::IntegrationParameters::fines_inertia_diameter`], the
/// fines inertia factor [`fines_inertia_factor`] (exactly 1 when that option is off, so the
/// inverses are then bitwise those without it).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ParticleSet {
    /// Centre positions, m.
    pub position: Vec<Vec3>,
    /// Velocities, m/s.
    pub velocity: Vec<Vec3>,
    /// Angular velocities, rad/s.
    pub omega: Vec<Vec3>,
    /// Resultant force of the last force evaluation (including damping and body forces), N.
    pub force: Vec<Vec3>,
    /// Resultant torque about the centre of the last force evaluation, N m.
    pub torque: Vec<Vec3>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// True masses m = rho (4/3) pi r^3, kg.
    pub mass: Vec<f64>,
    /// Inverse of the integration mass (mass times density scale times fines factor), 1/kg.
    pub inv_mass: Vec<f64>,
    /// Inverse of the integration moment of inertia (2/5) m r^2 times density scale times
    /// fines factor, 1/(kg m2).
    pub inv_inertia: Vec<f64>,
    /// Stable ids, never reused.
    pub id: Vec<u64>,
    /// Id of the parent grain, or [`NO_PARENT`].
    pub parent: Vec<u64>,
    /// Generation in the breakage lineage (0 = original grain).
    pub generation: Vec<u32>,
    /// Strength against the breakage criterion, Pa.
    pub strength: Vec<f64>,
    /// Next id to hand out.
    pub next_id: u64,
    /// Density of the grains, kg/m3.
    pub density: f64,
    /// Density (mass) scaling factor applied to inertia, >= 1.
    pub density_scale: f64,
    /// Radius below which the integration inertia is scaled by [`fines_inertia_factor`], m
    /// (0: off).
    #[serde(default)]
    pub fines_inertia_radius: f64,
}

impl ParticleSet {
    /// An empty set of grains of density `density` (kg/m3) integrated with inertia scaled by
    /// `density_scale`.
    pub fn new(density: f64, density_scale: f64) -> Self {
        Self {
            density,
            density_scale,
            ..Default::default()
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.radius.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.radius.is_empty()
    }

    /// Mass of a sphere of radius `r` of this set's density, kg.
    pub fn sphere_mass(&self, r: f64) -> f64 {
        self.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r
    }

    /// Integration inertia factor of a particle of radius `r`: density scale times the fines
    /// factor (the density scale alone when fines scaling is off or r is not a fine).
    fn inertia_scale(&self, r: f64) -> f64 {
        self.density_scale * fines_inertia_factor(r, self.fines_inertia_radius)
    }

    /// Appends a particle and returns its slot. A fresh id is assigned.
    pub fn push(&mut self, p: NewParticle) -> usize {
        let m = self.sphere_mass(p.radius);
        let inertia = 0.4 * m * p.radius * p.radius;
        let s = self.inertia_scale(p.radius);
        self.position.push(p.position);
        self.velocity.push(p.velocity);
        self.omega.push(p.omega);
        self.force.push([0.0; 3]);
        self.torque.push([0.0; 3]);
        self.radius.push(p.radius);
        self.mass.push(m);
        self.inv_mass.push(1.0 / (m * s));
        self.inv_inertia.push(1.0 / (inertia * s));
        self.id.push(self.next_id);
        self.next_id += 1;
        self.parent.push(p.parent);
        self.generation.push(p.generation);
        self.strength.push(p.strength);
        self.len() - 1
    }

    /// Bounds the fines inertia factor of every fine by `cap` (>= 1; infinite: no bound),
    /// recomputing the integration inverses of the particles below the reference radius with
    /// the factor min((r_ref / r)^2, cap); the others keep theirs. A fine whose factor grows
    /// keeps its momentum and angular momentum (its velocities shrink by the ratio of the
    /// factors), one whose factor falls keeps its velocities: either way its kinetic energy
    /// does not grow, so a change of the bound never pushes a fine deeper into a contact.
    /// With a cap at or above every fine's factor the inverses are bitwise those of
    /// [`ParticleSet::push`]. Returns whether the cap binds for some fine. Does nothing (and
    /// returns false) when fines scaling is off.
    pub fn bound_fines_inertia(&mut self, cap: f64) -> bool {
        let r_ref = self.fines_inertia_radius;
        let mut binds = false;
        if r_ref <= 0.0 {
            return false;
        }
        for k in 0..self.len() {
            let r = self.radius[k];
            if r >= r_ref {
                continue;
            }
            let f = fines_inertia_factor(r, r_ref);
            binds |= f > cap;
            let s = self.density_scale * f.min(cap);
            let m = self.mass[k];
            let inv_mass = 1.0 / (m * s);
            let inv_inertia = 1.0 / (0.4 * m * r * r * s);
            if inv_mass < self.inv_mass[k] {
                let (a, b) = (
                    inv_mass / self.inv_mass[k],
                    inv_inertia / self.inv_inertia[k],
                );
                for c in 0..3 {
                    self.velocity[k][c] *= a;
                    self.omega[k][c] *= b;
                }
            }
            self.inv_mass[k] = inv_mass;
            self.inv_inertia[k] = inv_inertia;
        }
        binds
    }

    /// Largest speed of any particle, m/s (0 when empty).
    pub fn max_speed(&self) -> f64 {
        self.velocity
            .iter()
            .map(|v| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
            .fold(0.0, f64::max)
            .sqrt()
    }

    /// Changes the density scaling factor, updating the integration inertia of every grain.
    pub fn set_density_scale(&mut self, s: f64) {
        self.set_inertia_scaling(s, self.fines_inertia_radius);
    }

    /// Changes the density scaling factor and the fines reference radius (m, 0 = off),
    /// updating the integration inertia of every grain.
    pub fn set_inertia_scaling(&mut self, density_scale: f64, fines_inertia_radius: f64) {
        self.density_scale = density_scale;
        self.fines_inertia_radius = fines_inertia_radius;
        for k in 0..self.len() {
            let m = self.mass[k];
            let r = self.radius[k];
            let s = self.inertia_scale(r);
            self.inv_mass[k] = 1.0 / (m * s);
            self.inv_inertia[k] = 1.0 / (0.4 * m * r * r * s);
        }
    }

    /// Keeps the particles whose `keep` flag is true, preserving their order, and returns the
    /// map from old slot to new slot (`u32::MAX` for removed particles).
    pub fn retain(&mut self, keep: &[bool]) -> Vec<u32> {
        assert_eq!(keep.len(), self.len());
        let mut map = vec![u32::MAX; keep.len()];
        let mut n = 0usize;
        for (old, &k) in keep.iter().enumerate() {
            if k {
                map[old] = n as u32;
                n += 1;
            }
        }
        fn filter<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut w = 0;
            for r in 0..v.len() {
                if keep[r] {
                    v[w] = v[r];
                    w += 1;
                }
            }
            v.truncate(w);
        }
        filter(&mut self.position, keep);
        filter(&mut self.velocity, keep);
        filter(&mut self.omega, keep);
        filter(&mut self.force, keep);
        filter(&mut self.torque, keep);
        filter(&mut self.radius, keep);
        filter(&mut self.mass, keep);
        filter(&mut self.inv_mass, keep);
        filter(&mut self.inv_inertia, keep);
        filter(&mut self.id, keep);
        filter(&mut self.parent, keep);
        filter(&mut self.generation, keep);
        filter(&mut self.strength, keep);
        map
    }

    /// Reorders the particles: new slot `k` takes old slot `order[k]`. Returns the map from
    /// old slot to new slot.
    pub fn permute(&mut self, order: &[u32]) -> Vec<u32> {
        assert_eq!(order.len(), self.len());
        fn apply<T: Copy>(v: &mut Vec<T>, order: &[u32]) {
            let nv: Vec<T> = order.iter().map(|&o| v[o as usize]).collect();
            *v = nv;
        }
        apply(&mut self.position, order);
        apply(&mut self.velocity, order);
        apply(&mut self.omega, order);
        apply(&mut self.force, order);
        apply(&mut self.torque, order);
        apply(&mut self.radius, order);
        apply(&mut self.mass, order);
        apply(&mut self.inv_mass, order);
        apply(&mut self.inv_inertia, order);
        apply(&mut self.id, order);
        apply(&mut self.parent, order);
        apply(&mut self.generation, order);
        apply(&mut self.strength, order);
        let mut map = vec![0u32; order.len()];
        for (new, &old) in order.iter().enumerate() {
            map[old as usize] = new as u32;
        }
        map
    }

    /// Smallest radius present, m (infinity when empty).
    pub fn min_radius(&self) -> f64 {
        self.radius.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Largest radius present, m (0 when empty).
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }

    /// Total true mass, kg, summed in slot order.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }

    /// Total solid volume, m3, summed in slot order.
    pub fn solid_volume(&self) -> f64 {
        self.radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r * r * r)
            .sum()
    }

    /// Kinetic energy of the integrated dynamics, J: with the masses and moments of inertia
    /// the integration uses (1 / `inv_mass`, 1 / `inv_inertia`: density scaling included),
    /// the energy that the integrated equations of motion conserve or dissipate. With
    /// density scaling s it is s times [`ParticleSet::kinetic_energy`].
    pub fn kinetic_energy_integrated(&self) -> f64 {
        let mut e = 0.0;
        for k in 0..self.len() {
            let v2 = crate::math::norm2(self.velocity[k]);
            let w2 = crate::math::norm2(self.omega[k]);
            e += 0.5 * v2 / self.inv_mass[k] + 0.5 * w2 / self.inv_inertia[k];
        }
        e
    }

    /// Translational plus rotational kinetic energy with true masses, J.
    pub fn kinetic_energy(&self) -> f64 {
        let mut e = 0.0;
        for k in 0..self.len() {
            let v = self.velocity[k];
            let w = self.omega[k];
            let m = self.mass[k];
            let r = self.radius[k];
            e += 0.5 * m * crate::math::norm2(v) + 0.5 * 0.4 * m * r * r * crate::math::norm2(w);
        }
        e
    }
}
