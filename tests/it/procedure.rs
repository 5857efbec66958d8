//! The breakage loop's settings (`procedure:`) and the breakage record (`Simulation::breakage`,
//! `/breakage` in the HDF5 file): the defaults run the loop as before the settings existed,
//! each setting does what its documentation says, and the record describes every breakage.

use dembreak::io::{PartnerKind, NO_PARENT};
use dembreak::oedometer::procedure::{RoundCheck, RoundPlaten, SiblingContact};
use dembreak::oedometer::sample::WALL_TOP;
use dembreak::oedometer::{SceneConfig, Simulation};

use crate::common::small_sample;

/// 150 weak grains (F/d^2 strength 6 MPa) in 0.5 MPa stages: 19 breakages to 1.5 MPa, in
/// stages of several rounds (about a second).
fn weak(max_stress: f64) -> SceneConfig {
    let mut c = small_sample();
    c.breakage.separation_steps = 400;
    c.breakage.release.steps = 200;
    c.breakage.fmax_strength = 6e6;
    c.loading.stress_increment = 0.5e6;
    c.stop.max_stress = max_stress;
    c.stop.max_particles = 600;
    c
}

/// Per stage: breakages so far, steps so far, and the bits of the vertical stress.
fn fingerprint(sim: &mut Simulation) -> Vec<(u64, u64, u64)> {
    let mut out = Vec::new();
    while !sim.is_done() {
        let r = sim.run_stage().expect("no failure");
        out.push((r.n_broken, r.steps, r.sigma_v.to_bits()));
    }
    out
}

/// The stages of `weak(1.5 MPa)` as the binaries before `procedure:` existed ran them (commit
/// a63777b, this test's fingerprint printed there): the defaults must give them bit for bit.
const BEFORE_PROCEDURE: [(u64, u64, u64); 3] = [
    (1, 16000, 4692276456825051571),
    (11, 21200, 4696807043622472718),
    (19, 29900, 4699171006481771884),
];

#[test]
fn the_default_procedure_runs_the_loop_the_binaries_before_it_ran_bit_for_bit() {
    let c = weak(1.5e6);
    assert!(c.procedure.is_default());
    let mut sim = Simulation::new(c).unwrap();
    let got = fingerprint(&mut sim);
    println!("{got:?}");
    assert!(sim.n_broken > 0, "no breakage: the test sees no round");
    assert_eq!(got, BEFORE_PROCEDURE);
}

#[test]
fn the_record_has_one_row_per_broken_grain_naming_its_fragments_and_what_loaded_it() {
    let mut sim = Simulation::new(weak(1.5e6)).unwrap();
    let stages = fingerprint(&mut sim);
    let rec = &sim.breakage;
    assert_eq!(rec.len() as u64, sim.n_broken);
    assert!(rec.len() >= 10, "only {} breakages", rec.len());
    assert!(
        rec.iter().any(|r| r.round > 0),
        "no stage with a second round"
    );
    let p = &sim.world.particles;
    let mut made: std::collections::BTreeMap<u64, (u64, f64)> = Default::default();
    for (k, r) in rec.iter().enumerate() {
        // The grain and its stress at the check.
        assert!(r.char_stress >= r.strength, "row {k}: {r:?}");
        assert!(r.fmax > 0.0 && r.coordination > 0, "row {k}: {r:?}");
        assert!((r.stage as usize) < stages.len(), "row {k}: {r:?}");
        assert!(k == 0 || rec[k - 1].step <= r.step, "row {k}: out of order");
        if r.generation == 0 {
            assert_eq!(r.parent, NO_PARENT, "row {k}");
        } else {
            // A fragment that breaks was made by an earlier row, with its diameter.
            let (parent, d) = made[&r.id];
            assert_eq!(parent, r.parent, "row {k}");
            assert!((d - r.diameter).abs() <= 1e-12 * d, "row {k}");
        }
        // Two equal fragments of half its volume each.
        for f in r.fragments {
            made.insert(f, (r.id, r.diameter / 2f64.cbrt()));
        }
        // What carried its largest force is consistent with the kind recorded.
        match r.fmax_partner_kind {
            PartnerKind::Wall => {
                assert!(
                    r.fmax_partner < 0 && r.fmax_partner_diameter.is_nan(),
                    "row {k}"
                )
            }
            PartnerKind::Grain | PartnerKind::Sibling => {
                assert!(
                    r.fmax_partner >= 0 && r.fmax_partner_diameter > 0.0,
                    "row {k}"
                )
            }
            PartnerKind::None => panic!("row {k}: a broken grain with no contact"),
        }
        if r.fmax_partner_kind == PartnerKind::Sibling {
            assert!(
                r.generation > 0 && r.sibling_force == r.fmax,
                "row {k}: {r:?}"
            );
        }
        assert!(r.target > 0.0 && r.sigma_v > 0.0, "row {k}");
    }
    // Every fragment alive now was made by a row, with the diameter it has.
    for s in 0..p.len() {
        if p.generation[s] > 0 {
            let (parent, d) = made[&p.id[s]];
            assert_eq!(parent, p.parent[s]);
            assert!((2.0 * p.radius[s] - d).abs() <= 1e-12 * d);
        }
    }
}

/// Breaks the grain in the slot with the largest radius and runs one step, so that the pair
/// list holds the two fragments' contact.
fn with_a_fresh_pair(c: SceneConfig) -> (Simulation, [usize; 2]) {
    let mut sim = Simulation::new(c).unwrap();
    let p = &sim.world.particles;
    let slot = (0..p.len())
        .max_by(|&a, &b| p.radius[a].total_cmp(&p.radius[b]))
        .unwrap();
    let id = p.id[slot];
    sim.break_particles(&[(slot, [1.0, 0.0, 0.0], 1.0)]);
    sim.platen_steps(1, RoundPlaten::Hold).unwrap();
    let p = &sim.world.particles;
    let frags: Vec<usize> = (0..p.len()).filter(|&s| p.parent[s] == id).collect();
    assert_eq!(frags.len(), 2);
    (sim, [frags[0], frags[1]])
}

#[test]
fn excluding_the_sibling_contact_removes_the_artificial_overlap_from_a_fresh_fragment() {
    let mut c = weak(1.5e6);
    c.breakage.release.mode = dembreak::oedometer::config::ReleaseMode::Paper;
    let (mut sim, frags) = with_a_fresh_pair(c);
    for &s in &frags {
        let sib = sim.world.sibling_contact_force(s);
        assert!(sib > 0.0, "the fresh fragments do not touch");
        let with = sim.check_loads();
        sim.config.procedure.sibling_contact = SiblingContact::Exclude;
        let without = sim.check_loads();
        sim.config.procedure.sibling_contact = SiblingContact::Include;
        // Counted, the sibling is the largest contact at birth (full overlap: F/d^2 of
        // about 15.8 GPa, far above the few-MPa forces of the packing).
        assert_eq!(with.fmax[s], sib);
        assert!(without.fmax[s] < sib, "{} vs {sib}", without.fmax[s]);
        assert_eq!(with.coordination[s], without.coordination[s] + 1);
        let d = 2.0 * sim.world.particles.radius[s];
        assert!(sib / (d * d) > 1e9, "F/d^2 = {} Pa", sib / (d * d));
        // The trace of the stress tensor falls by the sibling's part.
        let tr = |m: [f64; 6]| m[0] + m[3] + m[5];
        assert!(tr(without.stress[s]).abs() < tr(with.stress[s]).abs());
    }
    // The others' loads are those of the full pass.
    let with = sim.check_loads();
    sim.config.procedure.sibling_contact = SiblingContact::Exclude;
    let without = sim.check_loads();
    for s in 0..sim.world.particles.len() {
        if !frags.contains(&s) && sim.world.particles.parent[s] == NO_PARENT {
            assert_eq!(with.fmax[s], without.fmax[s]);
        }
    }
}

#[test]
fn a_held_platen_stands_still_and_a_retracting_one_never_advances() {
    let (mut sim, _) = with_a_fresh_pair(weak(1.5e6));
    let top = |s: &Simulation| s.world.walls[WALL_TOP].offset();
    let z0 = top(&sim);
    sim.platen_steps(200, RoundPlaten::Hold).unwrap();
    assert_eq!(top(&sim), z0, "held platen moved");
    // Far above the stress: the servo would advance; retract does not.
    sim.target = 50.0 * sim.sigma_v().max(1e4);
    let mut servo = sim.clone();
    servo.platen_steps(200, RoundPlaten::Servo).unwrap();
    assert_ne!(top(&servo), z0, "the servo did not move");
    for _ in 0..10 {
        let before = top(&sim);
        sim.platen_steps(20, RoundPlaten::Retract).unwrap();
        assert_eq!(top(&sim), before, "retract advanced toward the sample");
    }
    // Below the stress it lets the cell out as the servo does.
    sim.target = 1e-3 * sim.sigma_v().max(1e4);
    let mut servo = sim.clone();
    sim.platen_steps(100, RoundPlaten::Retract).unwrap();
    servo.platen_steps(100, RoundPlaten::Servo).unwrap();
    assert_eq!(top(&sim), top(&servo));
    assert_ne!(top(&sim), z0);
}

#[test]
fn every_procedure_ends_a_stage_at_its_target_with_nothing_left_to_break() {
    for (platen, check, sibling) in [
        (
            RoundPlaten::Hold,
            RoundCheck::AfterSeparation,
            SiblingContact::Include,
        ),
        (
            RoundPlaten::Retract,
            RoundCheck::AtRest,
            SiblingContact::Include,
        ),
        (
            RoundPlaten::Servo,
            RoundCheck::Equilibrium,
            SiblingContact::Exclude,
        ),
        (
            RoundPlaten::Hold,
            RoundCheck::AtRest,
            SiblingContact::Exclude,
        ),
    ] {
        let mut c = weak(1.5e6);
        c.procedure.round_platen = platen;
        c.procedure.check = check;
        c.procedure.sibling_contact = sibling;
        let tol = c.loading.stress_tolerance;
        let mut sim = Simulation::new(c).unwrap();
        while !sim.is_done() {
            let r = sim.run_stage().expect("no failure").clone();
            let what = format!("{platen:?} {check:?} {sibling:?}: {r:?}");
            assert!(r.equilibrium, "{what}");
            assert!((r.sigma_v - r.target).abs() <= tol * r.target, "{what}");
            assert!(sim.find_breaking().is_empty(), "{what}");
        }
        assert!(sim.n_broken > 0);
        assert_eq!(sim.breakage.len() as u64, sim.n_broken);
        if sibling == SiblingContact::Exclude {
            let r = sim
                .breakage
                .iter()
                .find(|r| r.fmax_partner_kind == PartnerKind::Sibling);
            assert!(
                r.is_none(),
                "a sibling loaded a grain the check left it out of: {r:?}"
            );
        }
    }
}
