//! The HDF5 output records of a simulation: [`io::SeriesRow`] of a stage and [`io::Snapshot`]
//! of the current state (particles, contacts, size classes), as laid out in
//! `docs/hdf5-layout.md`.
//!
//! Everything here reads the state left by the last step (positions, velocities and the pair
//! forces of the last force evaluation), so a snapshot taken right after
//! [`Simulation::run_stage`] describes the equilibrium of that stage.

use super::sample::platen_gap;
use super::simulation::{Simulation, StageRecord};
use crate::breakage::principal_stresses;
use crate::io::{
    wall_contact_id, ContactSnapshot, ParticleSnapshot, SeriesRow, SizeClasses, Snapshot,
};
use crate::math::scale;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// The series row of a recorded stage (the fields the HDF5 `/series` group holds).
pub fn series_row(r: &StageRecord) -> SeriesRow {
    SeriesRow {
        sigma_v: r.sigma_v,
        void_ratio: r.void_ratio,
        void_ratio_nominal: r.void_ratio_nominal,
        equilibrium: r.equilibrium,
        axial_strain: r.axial_strain,
        n_particles: r.n_particles,
        n_broken: r.n_broken,
        mean_coordination: r.mean_coordination,
        work_per_solid_volume: r.work_per_solid_volume,
        surface_area: r.surface_area,
        time: r.time,
        steps: r.steps,
        wall_s: r.wall_s,
    }
}

/// Index of the size class of a particle of diameter `d` for original diameter `d0`:
/// k = round(3 log2(d0 / d)), so that class k has diameter d0 2^(-k/3) (a fragment of a
/// two-way split has d 2^(-1/3), so k is the generation for equal splits). Clamped at 0 for
/// particles larger than `d0`.
pub fn size_class(d0: f64, d: f64) -> u32 {
    let k = (3.0 * (d0 / d).log2()).round();
    if k > 0.0 {
        k as u32
    } else {
        0
    }
}

/// Representative diameter of size class `k`, d0 2^(-k/3), m.
pub fn class_diameter(d0: f64, k: u32) -> f64 {
    d0 * (-(k as f64) / 3.0).exp2()
}

/// Per-particle arrays of the current state, in slot order: ids, kinematics, strength, the
/// average stress tensor of [`crate::pipeline::World::particle_loads`] (Pa, compression
/// positive), the characteristic stress of the scene's criterion (computed from the principal
/// stresses and the largest normal contact force), coordination (walls included), parent and
/// generation.
pub fn particle_snapshot(sim: &Simulation) -> ParticleSnapshot {
    let w = &sim.world;
    let p = &w.particles;
    let loads = w.particle_loads();
    let crit = sim.config.breakage.criterion;
    let char_stress: Vec<f64> = (0..p.len())
        .into_par_iter()
        .map(|i| {
            let pr = principal_stresses(loads.stress[i]);
            crit.characteristic_stress(&pr.values, loads.fmax[i], 2.0 * p.radius[i])
        })
        .collect();
    ParticleSnapshot {
        id: p.id.clone(),
        position: p.position.clone(),
        radius: p.radius.clone(),
        velocity: p.velocity.clone(),
        strength: p.strength.clone(),
        stress: loads.stress,
        char_stress,
        coordination: loads.coordination,
        parent: p.parent.clone(),
        generation: p.generation.clone(),
    }
}

/// The contacts of the current state: every touching listed sphere pair (overlap > 0 in the
/// last force evaluation), then every sphere–wall contact.
///
/// A sphere pair is `[id_i, id_j]` with the total force on i (normal plus tangential,
/// damping included) and the magnitude of the normal force. A sphere–wall contact is
/// `[id, -1 - wall_index]`, with the overlap from [`crate::geometry::Wall::contact`] and the
/// elastic Hertz force F = (4/3) E* sqrt(R) delta^(3/2) along the wall normal (the wall
/// friction force is not included; the paper's walls are frictionless).
pub fn contact_snapshot(sim: &Simulation) -> ContactSnapshot {
    let w = &sim.world;
    let p = &w.particles;
    let pairs = &w.pairs;
    let mut c = ContactSnapshot::default();
    for (k, o) in pairs.out.iter().enumerate() {
        if o.overlap > 0.0 {
            let (i, j) = (pairs.i(k), pairs.j(k));
            c.pair.push([p.id[i] as i64, p.id[j] as i64]);
            c.normal_force.push(o.normal_force);
            c.force.push(o.force);
            c.overlap.push(o.overlap);
        }
    }
    for i in 0..p.len() {
        for (wi, wall) in w.walls.iter().enumerate() {
            if let Some(wc) = wall.contact(p.position[i], p.radius[i]) {
                let f = w.law.hertz_force(p.radius[i], wc.overlap);
                c.pair.push([p.id[i] as i64, wall_contact_id(wi)]);
                c.normal_force.push(f);
                c.force.push(scale(wc.normal, f));
                c.overlap.push(wc.overlap);
            }
        }
    }
    c
}

/// Size-class statistics of particle arrays (see [`size_class`]), classes in ascending k
/// (descending diameter), only the classes that hold particles:
/// count; mass fraction (sum of r^3 of the class over the total, one density); mean
/// coordination; mean characteristic stress of the load-carrying particles (more than one
/// contact), NaN when the class has none; mean of the finite strengths, `inf` when every
/// particle of the class is unbreakable.
pub fn size_classes(d0: f64, p: &ParticleSnapshot) -> SizeClasses {
    #[derive(Default)]
    struct Acc {
        count: u64,
        r3: f64,
        coord: f64,
        cs_sum: f64,
        cs_n: u64,
        st_sum: f64,
        st_n: u64,
    }
    let mut classes: BTreeMap<u32, Acc> = BTreeMap::new();
    let mut r3_total = 0.0;
    for i in 0..p.len() {
        let r = p.radius[i];
        let a = classes.entry(size_class(d0, 2.0 * r)).or_default();
        a.count += 1;
        a.r3 += r * r * r;
        r3_total += r * r * r;
        a.coord += p.coordination[i] as f64;
        if p.coordination[i] > 1 {
            a.cs_sum += p.char_stress[i];
            a.cs_n += 1;
        }
        if p.strength[i].is_finite() {
            a.st_sum += p.strength[i];
            a.st_n += 1;
        }
    }
    let mut z = SizeClasses::default();
    for (k, a) in classes {
        z.diameter.push(class_diameter(d0, k));
        z.count.push(a.count);
        z.mass_fraction.push(a.r3 / r3_total);
        z.mean_coordination.push(a.coord / a.count as f64);
        z.mean_char_stress.push(if a.cs_n > 0 {
            a.cs_sum / a.cs_n as f64
        } else {
            f64::NAN
        });
        z.mean_strength.push(if a.st_n > 0 {
            a.st_sum / a.st_n as f64
        } else {
            f64::INFINITY
        });
    }
    z
}

/// The snapshot `index` of the current state. `particles` / `contacts` false leave those
/// arrays empty (zero rows); the size classes are always computed from all particles.
pub fn snapshot(sim: &Simulation, index: u32, particles: bool, contacts: bool) -> Snapshot {
    let ps = particle_snapshot(sim);
    let sizes = size_classes(sim.config.sample.diameter, &ps);
    Snapshot {
        index,
        sigma_v: sim.sigma_v(),
        void_ratio: sim.void_ratio(),
        void_ratio_nominal: sim.void_ratio_nominal(),
        height: platen_gap(&sim.world),
        cylinder_radius: 0.5 * sim.config.sample.cylinder_diameter,
        step: sim.world.steps,
        time: sim.world.time,
        particles: if particles {
            ps
        } else {
            ParticleSnapshot::default()
        },
        contacts: if contacts {
            contact_snapshot(sim)
        } else {
            ContactSnapshot::default()
        },
        sizes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn size_classes_follow_the_two_way_split() {
        let d0 = 0.002;
        for k in 0..12 {
            let d = class_diameter(d0, k);
            assert_eq!(size_class(d0, d), k);
            // A fragment of a two-way split has the volume of half its parent.
            let df = d * 0.5f64.cbrt();
            assert_eq!(size_class(d0, df), k + 1);
        }
        assert_eq!(size_class(d0, 0.003), 0);
    }
}
