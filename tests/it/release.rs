//! The worst case of the sibling-overlap release: a grain broken while squeezed among its
//! neighbours in a packing under about 13 MPa. With the ramped, force-capped release no grain
//! leaves the oedometer or turns non-finite, the kinetic energy stays below the bound derived
//! below, and it decays. Released at once, the same breakage launches the fragments.

use dembreak::breakage::{fragment_particles, principal_stresses, sibling_overlap, ParentGrain};
use dembreak::math::{norm, sub};
use dembreak::oedometer::config::{CapBasis, ReleaseMode};
use dembreak::oedometer::Simulation;

use crate::common::small_sample;
use dembreak::pipeline::world::SiblingRelease;
use dembreak::pipeline::World;
use dembreak::scenes::peer_oedometer;

/// The peer packing pressed to about 13 MPa, platen then held, local damping 0.7.
fn squeezed() -> World {
    let mut w = peer_oedometer(857).unwrap();
    w.run(50_000).unwrap();
    w.walls[1].velocity = [0.0; 3];
    let mut p = w.params.clone();
    p.local_damping = 0.7;
    w.set_params(p).unwrap();
    w.run(2_000).unwrap();
    w
}

/// Breaks the most loaded grain of the packing's core; returns the world, the bound on the
/// kinetic energy the breakage may inject (J) and the parent's radius.
fn break_worst(mut w: World, ramp: bool) -> (World, f64, f64) {
    let loads = w.particle_loads();
    let p = &w.particles;
    let centre = [0.0, 0.0, 0.01];
    let slot = (0..p.len())
        .filter(|&k| norm(sub(p.position[k], centre)) < 5e-3)
        .max_by(|&a, &b| loads.fmax[a].total_cmp(&loads.fmax[b]))
        .unwrap();
    let fmax = loads.fmax[slot];
    let pr = principal_stresses(loads.stress[slot]);
    let parent = ParentGrain::from_set(p, slot);
    // Elastic energy of the parent's own contacts (the fragments can at most inherit it).
    let mut e_parent = 0.0;
    for k in 0..w.pairs.len() {
        let (i, j) = (w.pairs.i(k), w.pairs.j(k));
        let o = &w.pairs.out[k];
        if (i == slot || j == slot) && o.overlap > 0.0 {
            let r_eff = p.radius[i] * p.radius[j] / (p.radius[i] + p.radius[j]);
            e_parent += w.law.hertz_energy(r_eff, o.overlap);
        }
    }
    let overlap = sibling_overlap(parent.radius);
    let next = p.next_id;
    let frags = fragment_particles(&parent, pr.directions[2], [f64::INFINITY; 2]);
    let mut keep = vec![true; p.len()];
    keep[slot] = false;
    w.modify_particles(Some(&keep), &frags);
    if ramp {
        w.release
            .push(SiblingRelease::new(next, next + 1, overlap, 1000, fmax));
    }
    // Bound: the sibling contact does at most F_cap × delta0 of work, plus the elastic energy
    // of the parent's contacts, plus the kinetic energy already there.
    let bound = w.particles.kinetic_energy() + e_parent + fmax * overlap;
    (w, bound, parent.radius)
}

fn inside(w: &World) -> bool {
    let top = -w.walls[1].offset();
    (0..w.particles.len()).all(|k| {
        let x = w.particles.position[k];
        x.iter().all(|c| c.is_finite())
            && (x[0] * x[0] + x[1] * x[1]).sqrt() < 0.01
            && x[2] > 0.0
            && x[2] < top
    })
}

/// Runs 10 000 steps after the breakage (sampled every 10 steps for the first 1000),
/// checking containment; returns (peak KE, late KE, largest speed, failure).
fn follow(w: &mut World) -> (f64, f64, f64, Option<String>) {
    let mut peak = 0.0f64;
    let mut late = 0.0f64;
    let mut max_speed = 0.0f64;
    for block in 0..136 {
        let n = if block < 100 { 10 } else { 250 };
        if let Err(e) = w.run(n) {
            return (peak, late, max_speed, Some(e.to_string()));
        }
        assert!(inside(w), "a grain left the oedometer undetected");
        let ke = w.particles.kinetic_energy();
        peak = peak.max(ke);
        if block >= 132 {
            late = late.max(ke);
        }
        for v in &w.particles.velocity {
            max_speed = max_speed.max(norm(*v));
        }
    }
    (peak, late, max_speed, None)
}

#[test]
fn release_of_a_squeezed_grain_is_bounded_and_decays() {
    let base = squeezed();
    let (mut w, bound, r) = break_worst(base.clone(), true);
    let (peak, late, max_speed, failure) = follow(&mut w);
    println!(
        "ramped release: peak KE {peak:.3e} J, bound {bound:.3e} J, late KE {late:.3e} J, \
         max speed {max_speed:.3} m/s, pairs still in release {}",
        w.release.len()
    );
    assert!(failure.is_none(), "{failure:?}");
    assert!(peak <= bound, "peak {peak} above bound {bound}");
    assert!(
        late < 0.2 * peak,
        "kinetic energy does not decay: {late} vs {peak}"
    );
    // No grain moves more than a tenth of the fragment radius per step: no tunnelling.
    assert!(max_speed * w.dt < 0.1 * r * 0.794);

    // The same breakage with the overlap released at once.
    let (mut w0, _, _) = break_worst(base, false);
    let (peak0, _, _, failure0) = follow(&mut w0);
    println!("no release: peak KE {peak0:.3e} J, failure {failure0:?}");
    assert!(failure0.is_some() || peak0 > 20.0 * peak);
}

/// 150 grains of 2 mm in a 12 mm cylinder (density scaling 100), unbreakable by themselves
/// (F/d^2 strength 1e12 Pa), loaded in 1 MPa stages to 4 MPa, with the release `mode`.
fn pressed_to_4_mpa(mode: ReleaseMode) -> Simulation {
    let mut c = small_sample();
    c.loading.stress_increment = 1.0e6;
    c.breakage.fmax_strength = 1e12;
    c.breakage.release.mode = mode;
    let mut sim = Simulation::new(c).unwrap();
    for _ in 0..4 {
        sim.run_stage().expect("no failure");
    }
    sim
}

/// The most loaded grain of a simulation's sample, with its minor principal direction and
/// largest contact force (the arguments of `Simulation::break_particles`).
fn most_loaded(
    sim: &dembreak::oedometer::Simulation,
    among: &[u64],
) -> Vec<(usize, [f64; 3], f64)> {
    let w = &sim.world;
    let loads = w.particle_loads();
    let p = &w.particles;
    let mut slots: Vec<usize> = (0..p.len())
        .filter(|&k| among.is_empty() || among.contains(&p.id[k]))
        .collect();
    if among.is_empty() {
        let best = *slots
            .iter()
            .max_by(|&&a, &&b| loads.fmax[a].total_cmp(&loads.fmax[b]))
            .unwrap();
        slots = vec![best];
    }
    slots
        .into_iter()
        .map(|k| {
            (
                k,
                principal_stresses(loads.stress[k]).directions[2],
                loads.fmax[k],
            )
        })
        .collect()
}

#[test]
fn a_stress_cap_holds_fragments_at_their_parents_force_per_squared_diameter() {
    // The most loaded grain of the pressed sample is broken, then (its siblings still
    // squeezed together) both fragments are broken again. With `cap_basis: force` every cap
    // is the first parent's largest contact force F_p; with `stress` the siblings' cap is
    // F_p (d_f/d_p)^2 = 2^(-2/3) F_p, and the cap the grandchildren inherit is scaled once
    // more, 2^(-4/3) F_p: each generation held at its cap carries the F/d^2 of the first.
    let base = pressed_to_4_mpa(ReleaseMode::Ramp);
    let caps = |basis: CapBasis| {
        let mut sim = base.clone();
        sim.config.breakage.release.cap_basis = basis;
        let first = most_loaded(&sim, &[]);
        let f_p = first[0].2;
        let next = sim.world.particles.next_id;
        let n0 = sim.world.release.len();
        sim.break_particles(&first);
        let sibling = sim.world.release[n0].force_cap / f_p;
        sim.servo_steps(20).unwrap();
        let n1 = sim.world.release.len();
        let second = most_loaded(&sim, &[next, next + 1]);
        sim.break_particles(&second);
        let inherited: Vec<f64> = sim.world.release[n1 + 2..]
            .iter()
            .map(|r| r.force_cap / f_p)
            .collect();
        // The fragments' own sibling releases are capped by their own largest force.
        let own: Vec<f64> = (0..2)
            .map(|k| sim.world.release[n1 + k].force_cap / second[k].2)
            .collect();
        (sibling, inherited, own)
    };
    let (s_force, i_force, o_force) = caps(CapBasis::Force);
    let (s_stress, i_stress, o_stress) = caps(CapBasis::Stress);
    println!("force: sibling {s_force}, inherited {i_force:?}, own {o_force:?}");
    println!("stress: sibling {s_stress}, inherited {i_stress:?}, own {o_stress:?}");
    let k = 2f64.powf(-2.0 / 3.0);
    assert!((s_force - 1.0).abs() < 1e-12);
    assert!((s_stress - k).abs() < 1e-12);
    assert!(!i_force.is_empty() && i_force.len() == i_stress.len());
    assert!(i_force.iter().all(|c| (c - 1.0).abs() < 1e-12));
    assert!(i_stress.iter().all(|c| (c - k * k).abs() < 1e-12));
    assert!(o_force.iter().all(|c| (c - 1.0).abs() < 1e-12));
    assert!(o_stress.iter().all(|c| (c - k).abs() < 1e-12));
}

#[test]
fn siblings_broken_again_while_squeezed_inherit_the_release() {
    // 150 grains pressed to 4 MPa (unbreakable by themselves), then the most loaded grain is
    // broken, and after 20 steps (its siblings still squeezed together, their overlap held at
    // the release cap) both fragments are broken again. Their fragments overlap each other
    // by up to the siblings' overlap: without inheriting the release, the full Hertz force of
    // that overlap acts at once.
    let base = pressed_to_4_mpa(ReleaseMode::Ramp);
    assert_eq!(base.n_broken, 0);
    let run = |inherit: bool| {
        let mut sim = base.clone();
        let first = most_loaded(&sim, &[]);
        let r_parent = sim.world.particles.radius[first[0].0];
        let next = sim.world.particles.next_id;
        sim.break_particles(&first);
        sim.servo_steps(20).unwrap();
        let n_rel = sim.world.release.len();
        let second = most_loaded(&sim, &[next, next + 1]);
        assert_eq!(second.len(), 2);
        sim.break_particles(&second);
        let inherited = sim.world.release.len() - n_rel - 2;
        if !inherit {
            // What the code did before: only the new sibling pairs are released.
            let keep = sim.world.release.len() - inherited;
            sim.world.release.truncate(keep);
        }
        let r_f = 0.794 * 0.794 * r_parent;
        let mut max_speed = 0.0f64;
        let mut failure = None;
        for _ in 0..200 {
            if let Err(e) = sim.servo_steps(10) {
                failure = Some(e.to_string());
                break;
            }
            for v in &sim.world.particles.velocity {
                max_speed = max_speed.max(norm(*v));
            }
        }
        (inherited, max_speed * sim.world.dt / r_f, failure)
    };
    let (inherited, travel, failure) = run(true);
    println!(
        "inherited releases {inherited}, largest travel per step {travel:.2e} r_f, {failure:?}"
    );
    assert!(inherited >= 1, "the cousin fragments do not overlap?");
    assert!(failure.is_none(), "{failure:?}");
    assert!(
        travel < 0.01,
        "a fragment moves {travel} of its radius per step"
    );
    let (_, travel0, failure0) = run(false);
    println!("without inheritance: largest travel per step {travel0:.2e} r_f, {failure0:?}");
    assert!(failure0.is_some() || travel0 > 10.0 * travel);
}

#[test]
fn paper_release_applies_the_full_overlap_force_with_a_stable_step() {
    use dembreak::breakage::fragment_radius;
    use dembreak::oedometer::sample::platen_gap;
    // 150 grains pressed to 4 MPa (unbreakable by themselves), then the most loaded grain
    // breaks with the paper's release: no allowance, no cap.
    let mut sim = pressed_to_4_mpa(ReleaseMode::Paper);
    let dt_before = sim.world.dt;
    let first = most_loaded(&sim, &[]);
    let r_parent = sim.world.particles.radius[first[0].0];
    let r_f = fragment_radius(r_parent);
    let e_before = sim.world.particles.kinetic_energy_integrated() + sim.world.elastic_energy();
    let h_before = platen_gap(&sim.world);
    sim.break_particles(&first);
    assert!(
        sim.world.release.is_empty(),
        "the paper's release holds nothing back"
    );
    // The sibling contact at its initial overlap: Hertz energy, and the critical step of its
    // tangent stiffness k = (3/2) (4/3) E* sqrt(R* delta) with the integrated masses.
    let w = &sim.world;
    let delta0 = sibling_overlap(r_parent);
    let r_eff = 0.5 * r_f;
    let e_sibling = w.law.hertz_energy(r_eff, delta0);
    let m_f = 1.0 / w.particles.inv_mass[w.particles.len() - 1];
    let k = 2.0 * w.law.e_star * (r_eff * delta0).sqrt();
    let dt_sibling = sim.config.numerics.dt_safety * 2.0 * (0.5 * m_f / k).sqrt();
    sim.servo_steps(1).unwrap();
    let dt_paper = sim.world.dt;
    let dt_auto = sim.world.automatic_time_step();
    println!(
        "step before {dt_before:.3e} s, Rayleigh of the fragment {dt_auto:.3e} s, paper {dt_paper:.3e} s \
         (sibling bound {dt_sibling:.3e} s, ratio {:.3})",
        dt_paper / dt_auto
    );
    assert!(dt_paper <= dt_sibling * (1.0 + 1e-9));
    assert!(dt_paper / dt_auto > 0.45 && dt_paper / dt_auto < 0.65);
    // The full force separates the siblings without escape or tunnelling, and the energy
    // of the integrated dynamics stays below what was there plus the overlap's energy plus
    // the platen's work (at most twice the target times its travel), then decays.
    let target = sim.target;
    let area = std::f64::consts::PI * 0.25 * sim.config.sample.cylinder_diameter.powi(2);
    let (mut peak, mut travel) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        sim.servo_steps(10).expect("no failure");
        peak = peak.max(sim.world.particles.kinetic_energy_integrated());
        for v in &sim.world.particles.velocity {
            travel = travel.max(norm(*v) * sim.world.dt / r_f);
        }
        let top = -sim.world.walls[1].offset();
        let rc = 0.5 * sim.config.sample.cylinder_diameter;
        let p = &sim.world.particles;
        assert!((0..p.len()).all(|k| {
            let x = p.position[k];
            x.iter().all(|c| c.is_finite()) && x[0].hypot(x[1]) < rc && x[2] > 0.0 && x[2] < top
        }));
    }
    let platen = 2.0 * target * area * (platen_gap(&sim.world) - h_before).abs();
    let bound = e_before + e_sibling + platen;
    let late = sim.world.particles.kinetic_energy_integrated();
    println!(
        "peak KE {peak:.3e} J <= {bound:.3e} J (sibling overlap {e_sibling:.3e} J), late {late:.3e} J, \
         largest travel per step {travel:.3e} r_f"
    );
    assert!(peak > 0.0 && peak <= bound);
    assert!(late < 0.1 * peak);
    assert!(travel < 0.05);
    // Once the siblings are apart the step returns to the Rayleigh step.
    assert!(sim.world.dt > 0.9 * dt_auto);
}

/// 150 grains of 2 mm in a 12 mm cylinder (density scaling 100) with the paper's release or
/// the ramp (over `release_steps` steps), breakable (q, m = 3.3, 41.7 MPa at 2 mm), loaded in
/// 1 MPa stages to `stages` MPa with a Verlet skin of `skin_factor` times the smallest
/// diameter.
fn crushed_with_skin(
    mode: ReleaseMode,
    release_steps: u64,
    skin_factor: f64,
    stages: usize,
) -> Simulation {
    let mut c = small_sample();
    c.numerics.skin_factor = skin_factor;
    c.loading.stress_increment = 1.0e6;
    c.breakage.release.mode = mode;
    c.breakage.release.steps = release_steps;
    c.breakage.separation_steps = 500;
    let mut sim = Simulation::new(c).unwrap();
    for _ in 0..stages {
        sim.run_stage().expect("no failure");
    }
    sim
}

/// The bits of a crushing run's state, in one list: every particle's id, position and
/// velocity, the breakage count and the recorded stresses.
fn state_bits(sim: &Simulation) -> Vec<u64> {
    let p = &sim.world.particles;
    let mut bits = p.id.clone();
    for v in p.position.iter().chain(&p.velocity) {
        bits.extend(v.map(f64::to_bits));
    }
    bits.push(sim.n_broken);
    bits.extend(sim.series.iter().map(|s| s.sigma_v.to_bits()));
    bits
}

/// Runs [`crushed_with_skin`] with skins of 0.1 and 1.0 times the smallest diameter and checks
/// that the wide skin rebuilds the list less than half as often and that both runs are the
/// same bit for bit, with at least `min_broken` breakages.
fn assert_the_skin_changes_nothing(
    mode: ReleaseMode,
    release_steps: u64,
    stages: usize,
    min_broken: u64,
) {
    let thin = crushed_with_skin(mode, release_steps, 0.1, stages);
    let wide = crushed_with_skin(mode, release_steps, 1.0, stages);
    println!(
        "{mode:?} release: {} breakages, N {}, rebuilds {} (skin 0.1) and {} (skin 1.0)",
        thin.n_broken,
        thin.world.particles.len(),
        thin.world.counters.rebuilds,
        wide.world.counters.rebuilds
    );
    assert!(thin.n_broken >= min_broken, "the run must crush");
    assert!(thin.world.counters.rebuilds > 2 * wide.world.counters.rebuilds);
    assert!(state_bits(&thin) == state_bits(&wide));
}

#[test]
fn the_verlet_skin_does_not_change_a_crushing_run_under_the_paper_release() {
    // Under the paper's release nothing depends on which non-touching pairs the neighbour
    // list holds, so a skin ten times larger (fewer rebuilds, longer lists) must give the same
    // run bit for bit: the reason the paper-release campaigns (`paper`, `paper-limit`,
    // `paper-m-sweep`) may raise `skin_factor` for speed alone (docs/benchmark.md, "The Verlet
    // skin in late crushing stages").
    assert_the_skin_changes_nothing(ReleaseMode::Paper, 1000, 9, 10);
}

#[test]
fn the_verlet_skin_does_not_change_a_crushing_run_under_the_ramp_release() {
    // A ramp release ends on the first step its siblings do not touch, whatever the list
    // holds. Were it to end when the pair leaves the list (as before 2026-12-20), siblings
    // that part by more than the thin skin but less than the wide one would lose their
    // allowance in one run and keep it in the other, and a later touch between them would
    // differ. A ramp of 5000 steps (ten separation phases) makes such touches happen: with the
    // old rule this scene, run as a scene file with `dembreak sim`, ends its 16 MPa stage at
    // N 215 with skin 0.1 and N 221 with skin 1.0; with the new rule at N 212 with both
    // (docs/benchmark.md, "The Verlet skin and the ramp release").
    assert_the_skin_changes_nothing(ReleaseMode::Ramp, 5000, 16, 30);
}
