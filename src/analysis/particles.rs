//! Per-particle measures of one snapshot that the file does not store: the characteristic
//! stress of every particle under each of the four criteria, each criterion's nominal
//! strength at the particle's size, and the vertical component of its minor principal stress
//! axis. `dembreak particles FILE [--snapshot K]` prints them as JSON
//! (`docs/analysis.md`, "Per-particle measures"); `scripts/criteria_compare.py` and
//! `scripts/avalanches.py` read them.
//!
//! The formulas are the breakage model's own: [`principal_stresses`],
//! [`Criterion::characteristic_stress`] and [`WeibullStrength::sigma0`], so the run's own
//! criterion gives back the stored `particles/char_stress`.

use crate::breakage::stress::DEGENERACY_TOLERANCE;
use crate::breakage::{principal_stresses, Criterion, Principal, WeibullStrength};
use crate::error::Error;
use crate::io::{read_header, read_snapshot, Snapshot};
use crate::oedometer::config::BreakageConfig;
use serde::Serialize;
use std::collections::{BTreeMap, HashMap};
use std::path::Path;

/// The per-particle measures of one snapshot; every array has one entry per particle, in the
/// order of the snapshot's `particles/` arrays.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ParticleMeasures {
    /// The simulation file.
    pub file: String,
    /// Snapshot number.
    pub snapshot: u32,
    /// Its vertical stress, Pa.
    pub sigma_v_pa: f64,
    /// The criterion the run broke its grains by (`particles/char_stress` is its
    /// characteristic stress).
    pub criterion: String,
    /// Particle ids (`particles/id`).
    pub id: Vec<u64>,
    /// Diameters, m.
    pub diameter_m: Vec<f64>,
    /// Largest normal force of the particle's contacts in `contacts/` (walls included), N;
    /// 0 without a contact.
    pub fmax_n: Vec<f64>,
    /// Characteristic stress under each criterion, by name (q, p, sigma1, fmax), Pa:
    /// q, p and sigma1 of the principal values of `particles/stress`, Fmax/d^2 of `fmax_n`.
    pub char_stress_pa: BTreeMap<String, Vec<f64>>,
    /// Nominal strength under each criterion at the particle's diameter d, Pa: the
    /// characteristic Weibull strength sigma0(d) = k fmax_strength (d / d_ref)^e of the run's
    /// fmax_strength, d_ref, m and size effect (e = -3/m, -2/m or 0), k the criterion's
    /// diametric factor; no Weibull scatter.
    pub nominal_strength_pa: BTreeMap<String, Vec<f64>>,
    /// |z component| of the minor principal axis of `particles/stress`
    /// ([`crate::breakage::Principal::directions`]`[2]`, the axis a breaking grain's fragments
    /// are placed on), dimensionless in [0, 1]: 0 horizontal, 1 vertical. NaN (null) where
    /// the tensor has no minor axis: an isotropic or zero tensor (all three principal values
    /// equal within [`DEGENERACY_TOLERANCE`] of the largest), e.g. a grain without contacts.
    /// Two equal values keep the breakage model's fixed choice of axes.
    pub minor_axis_nz: Vec<f64>,
}

/// The largest normal force (N) of every particle's contacts: for each id of `ids`, the
/// maximum of `normal_force` over the contacts of `pair` that name it (either member; walls,
/// negative ids, have none); 0 for a particle without a contact. Ids of `pair` that are not in
/// `ids` are ignored.
pub fn contact_fmax(ids: &[u64], pair: &[[i64; 2]], normal_force: &[f64]) -> Vec<f64> {
    let row: HashMap<u64, usize> = ids.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mut fmax = vec![0.0f64; ids.len()];
    for (p, &f) in pair.iter().zip(normal_force) {
        for &member in p {
            if let Some(&i) = u64::try_from(member).ok().and_then(|id| row.get(&id)) {
                fmax[i] = fmax[i].max(f);
            }
        }
    }
    fmax
}

/// |z| of the minor principal axis of `pr` (dimensionless), NaN when all three principal
/// values are equal (within [`DEGENERACY_TOLERANCE`] of the largest |value|) or not finite.
pub fn minor_axis_nz(pr: &Principal) -> f64 {
    let [s1, s2, s3] = pr.values;
    let tol = DEGENERACY_TOLERANCE * s1.abs().max(s2.abs()).max(s3.abs());
    if !(s1 - s2 > tol || s2 - s3 > tol) {
        return f64::NAN;
    }
    pr.directions[2][2].abs()
}

/// The per-particle measures of `snap` for a run of breakage settings `b` (its criterion,
/// fmax_strength, reference diameter, Weibull modulus and size effect). A snapshot without
/// particle arrays gives empty arrays.
pub fn particle_measures(snap: &Snapshot, b: &BreakageConfig) -> ParticleMeasures {
    let p = &snap.particles;
    let diameter: Vec<f64> = p.radius.iter().map(|r| 2.0 * r).collect();
    let fmax = contact_fmax(&p.id, &snap.contacts.pair, &snap.contacts.normal_force);
    let principal: Vec<_> = p.stress.iter().map(|s| principal_stresses(*s)).collect();
    let mut char_stress = BTreeMap::new();
    let mut nominal = BTreeMap::new();
    for c in Criterion::ALL {
        let cs = principal
            .iter()
            .zip(&fmax)
            .zip(&diameter)
            .map(|((pr, &f), &d)| c.characteristic_stress(&pr.values, f, d))
            .collect();
        char_stress.insert(c.name().to_string(), cs);
        let w = WeibullStrength::for_criterion(
            c,
            b.fmax_strength,
            b.reference_diameter,
            b.weibull_modulus,
            b.size_effect,
        )
        .ok();
        let strengths = diameter
            .iter()
            .map(|&d| w.map_or(f64::NAN, |w| w.sigma0(d)))
            .collect();
        nominal.insert(c.name().to_string(), strengths);
    }
    ParticleMeasures {
        file: String::new(),
        snapshot: snap.index,
        sigma_v_pa: snap.sigma_v,
        criterion: b.criterion.name().to_string(),
        id: p.id.clone(),
        minor_axis_nz: principal.iter().map(minor_axis_nz).collect(),
        diameter_m: diameter,
        fmax_n: fmax,
        char_stress_pa: char_stress,
        nominal_strength_pa: nominal,
    }
}

/// The per-particle measures of snapshot `index` of the simulation file `path` (its last
/// snapshot when `None`), with the breakage settings of the file's configuration (the
/// defaults with the file's criterion and modulus when it does not parse).
pub fn file_particle_measures(path: &Path, index: Option<u32>) -> Result<ParticleMeasures, Error> {
    let header = read_header(path)?;
    let index =
        match index {
            Some(k) => k,
            None => *header.snapshots.iter().max().ok_or_else(|| {
                Error::input(format!("{}: the file has no snapshot", path.display()))
            })?,
        };
    if !header.snapshots.contains(&index) {
        return Err(Error::input(format!(
            "{}: no snapshot {index} (the file has {:?})",
            path.display(),
            header.snapshots
        )));
    }
    let info = &header.info;
    let (cfg, _) = super::summary::scene_config(
        &info.config_yaml,
        &info.criterion,
        info.weibull_modulus,
        &mut Vec::new(),
    );
    let snap = read_snapshot(path, index)?;
    Ok(ParticleMeasures {
        file: path.display().to_string(),
        ..particle_measures(&snap, &cfg.breakage)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::{ContactSnapshot, ParticleSnapshot};

    /// A snapshot of the particles of diameters `d` (ids 10, 11, ...) with stress tensors
    /// `stress` and the contacts `pair` with their normal forces.
    fn snapshot(d: &[f64], stress: &[[f64; 6]], pair: &[[i64; 2]], fnorm: &[f64]) -> Snapshot {
        let n = d.len();
        Snapshot {
            index: 3,
            sigma_v: 1e6,
            particles: ParticleSnapshot {
                id: (10..10 + n as u64).collect(),
                radius: d.iter().map(|d| 0.5 * d).collect(),
                stress: stress.to_vec(),
                ..Default::default()
            },
            contacts: ContactSnapshot {
                pair: pair.to_vec(),
                normal_force: fnorm.to_vec(),
                ..Default::default()
            },
            ..Default::default()
        }
    }

    #[test]
    fn a_diametrically_loaded_sphere_has_each_criterion_s_diametric_factor_times_f_over_d2() {
        // A sphere of 2 mm squeezed along z by a wall and another grain with F = 100 N: by
        // eq. 4 its only principal stress is (6/pi) F / d^2, along z.
        let (d, f) = (2e-3, 100.0);
        let s1 = 6.0 / std::f64::consts::PI * f / (d * d);
        let snap = snapshot(
            &[d, 1e-3],
            &[[0.0, 0.0, 0.0, 0.0, 0.0, s1], [0.0; 6]],
            &[[10, -1], [11, 10], [11, -2]],
            &[f, f, 30.0],
        );
        let b = BreakageConfig::default();
        let m = particle_measures(&snap, &b);
        assert_eq!(m.snapshot, 3);
        assert_eq!(m.id, vec![10, 11]);
        assert_eq!(m.fmax_n, vec![f, f]);
        for c in Criterion::ALL {
            let cs = m.char_stress_pa[c.name()][0];
            let want = c.diametric_factor() * f / (d * d);
            assert!((cs - want).abs() <= 1e-9 * want, "{c}: {cs} against {want}");
            // At the reference diameter the nominal strength is k fmax_strength.
            let s = m.nominal_strength_pa[c.name()][0];
            let want = c.reference_strength(b.fmax_strength);
            assert!((s - want).abs() <= 1e-12 * want, "{c}: {s} against {want}");
            // Half the diameter: stronger by 2^(3/m) (the volume size effect).
            let s = m.nominal_strength_pa[c.name()][1];
            let want = want * 2f64.powf(3.0 / b.weibull_modulus);
            assert!((s - want).abs() <= 1e-12 * want, "{c}: {s} against {want}");
        }
        // The unstressed grain: zero stresses, but its Fmax/d^2 from its contacts.
        assert_eq!(m.char_stress_pa["q"][1], 0.0);
        assert_eq!(m.char_stress_pa["fmax"][1], f / (1e-3 * 1e-3));
        // The loaded sphere's minor axis is horizontal (its two zero values keep the model's
        // fixed axes); a zero tensor has none.
        assert!(m.minor_axis_nz[0] < 1e-12, "{:?}", m.minor_axis_nz);
        assert!(m.minor_axis_nz[1].is_nan());
    }

    #[test]
    fn the_minor_axis_is_that_of_the_smallest_principal_stress() {
        // Principal values 3, 2, 1 along x, y, z; then 1, 2, 3: minor axis z, then x; then a
        // tensor rotated by 45 degrees about x with its smallest value in the y-z plane.
        // An isotropic tensor has no minor axis.
        let (a, b) = (2.0, 1.0);
        let snap = snapshot(
            &[1e-3; 4],
            &[
                [3.0, 0.0, 0.0, 2.0, 0.0, 1.0],
                [1.0, 0.0, 0.0, 2.0, 0.0, 3.0],
                [5.0, 0.0, 0.0, a, b, a],
                [4.0, 0.0, 0.0, 4.0, 0.0, 4.0],
            ],
            &[],
            &[],
        );
        let m = particle_measures(&snap, &BreakageConfig::default());
        let nz = &m.minor_axis_nz;
        assert!((nz[0] - 1.0).abs() < 1e-12, "{nz:?}");
        assert!(nz[1] < 1e-12, "{nz:?}");
        // Values a + b along (0, 1, 1)/sqrt 2 and a - b along (0, 1, -1)/sqrt 2.
        assert!((nz[2] - 0.5f64.sqrt()).abs() < 1e-12, "{nz:?}");
        assert!((m.char_stress_pa["sigma1"][2] - 5.0).abs() < 1e-12);
        assert!((m.char_stress_pa["p"][2] - 3.0).abs() < 1e-12);
        assert!(nz[3].is_nan(), "{nz:?}");
        assert!((m.char_stress_pa["p"][3] - 4.0).abs() < 1e-12);
        assert!(m.char_stress_pa["q"][3].abs() < 1e-12);
        // No contacts: Fmax/d^2 is 0.
        assert_eq!(m.fmax_n, vec![0.0; 4]);
    }

    #[test]
    fn a_snapshot_without_particles_gives_empty_arrays() {
        let m = particle_measures(&snapshot(&[], &[], &[], &[]), &BreakageConfig::default());
        assert!(m.id.is_empty() && m.minor_axis_nz.is_empty() && m.fmax_n.is_empty());
        for c in Criterion::ALL {
            assert!(m.char_stress_pa[c.name()].is_empty());
            assert!(m.nominal_strength_pa[c.name()].is_empty());
        }
        // Contacts naming no listed particle change nothing.
        assert_eq!(
            contact_fmax(&[4], &[[5, -1], [6, 7]], &[1.0, 2.0]),
            vec![0.0]
        );
    }
}
