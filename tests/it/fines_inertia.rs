//! Inertia scaling of the fines (`numerics.fines_inertia_diameter`): the automatic time step
//! follows the reference diameter, the true masses are kept for everything reported and for
//! gravity, the option changes nothing when no grain is a fine, a scaled world resumes bit
//! for bit from its state, and a loaded packing with fines comes to the same quasi-static
//! equilibrium as without the scaling.

use crate::common::physics::{silica, sphere_mass};
use dembreak::dynamics::particles::NewParticle;
use dembreak::dynamics::IntegrationParameters;
use dembreak::geometry::Wall;
use dembreak::oedometer::{SceneConfig, Simulation};
use dembreak::pipeline::WorldState;
use dembreak::World;

/// Rayleigh time step of a silica grain of radius `r`, s.
fn rayleigh(r: f64) -> f64 {
    silica(0.5, None).rayleigh_time_step(r)
}

/// Three grains far apart (2 mm, 0.5 mm, 0.1 mm), no walls, gravity on.
fn three_grains(fines: Option<f64>, density_scale: f64) -> World {
    let params = IntegrationParameters {
        density_scale,
        fines_inertia_diameter: fines,
        gravity: Some([0.0, 0.0, -9.81]),
        ..IntegrationParameters::default()
    };
    let mut w = World::new(silica(0.5, Some(0.5)), params, Vec::<Wall>::new()).unwrap();
    let grains: Vec<NewParticle> = [(1e-3, 0.0), (0.25e-3, 0.01), (0.05e-3, 0.02)]
        .iter()
        .map(|&(r, x)| {
            let mut p = NewParticle::at_rest([x, 0.0, 0.0], r);
            p.velocity = [0.1, -0.2, 0.3];
            p.omega = [5.0, 1.0, -2.0];
            p
        })
        .collect();
    w.add_particles(&grains);
    w
}

#[test]
fn with_fines_scaling_the_automatic_time_step_is_that_of_the_reference_diameter() {
    for ds in [1.0, 100.0] {
        let off = three_grains(None, ds);
        let expect_off = 0.2 * rayleigh(0.05e-3) * f64::sqrt(ds);
        assert!((off.dt / expect_off - 1.0).abs() < 1e-14, "off {}", off.dt);
        // Reference 0.5 mm: the 0.1 mm fine gets the step of a 0.5 mm grain.
        let on = three_grains(Some(0.5e-3), ds);
        let expect_on = 0.2 * rayleigh(0.25e-3) * f64::sqrt(ds);
        assert!(
            (on.dt / expect_on - 1.0).abs() < 1e-12,
            "on {} expected {expect_on}",
            on.dt
        );
        assert!((on.dt / off.dt - 5.0).abs() < 1e-12);
        // A reference above every grain: every grain steps like the reference.
        let all = three_grains(Some(4e-3), ds);
        let expect_all = 0.2 * rayleigh(2e-3) * f64::sqrt(ds);
        assert!((all.dt / expect_all - 1.0).abs() < 1e-12, "all {}", all.dt);
        // A reference below every grain changes nothing, bit for bit.
        let below = three_grains(Some(0.05e-3), ds);
        assert_eq!(below.dt.to_bits(), off.dt.to_bits());
    }
}

#[test]
fn fines_scaling_scales_the_inertia_of_the_fines_only_and_no_reported_mass() {
    let mut off = three_grains(None, 10.0);
    let mut on = three_grains(Some(0.5e-3), 10.0);
    let (po, pn) = (&off.particles, &on.particles);
    assert_eq!(po.mass, pn.mass);
    for (k, &r) in [1e-3, 0.25e-3, 0.05e-3].iter().enumerate() {
        assert_eq!(pn.mass[k], sphere_mass(2650.0, r));
        // 2 mm and 0.5 mm: not fines, bitwise unchanged; 0.1 mm: inertia x (0.5 / 0.1)^2.
        let factor = if r < 0.25e-3 { 25.0 } else { 1.0 };
        for (a, b) in [
            (po.inv_mass[k], pn.inv_mass[k]),
            (po.inv_inertia[k], pn.inv_inertia[k]),
        ] {
            if factor == 1.0 {
                assert_eq!(a.to_bits(), b.to_bits(), "grain {k}");
            } else {
                assert!((a / b / factor - 1.0).abs() < 1e-14, "grain {k}: {a} / {b}");
            }
        }
    }
    assert_eq!(po.total_mass(), pn.total_mass());
    assert_eq!(po.kinetic_energy(), pn.kinetic_energy());
    // Gravity acts with the true mass: the same force on every grain.
    off.compute_forces().unwrap();
    on.compute_forces().unwrap();
    for k in 0..3 {
        let m = on.particles.mass[k];
        assert_eq!(on.particles.force[k], off.particles.force[k]);
        assert!((on.particles.force[k][2] / (-9.81 * m) - 1.0).abs() < 1e-14);
    }
    // Changing the parameters re-derives the inertia: back to off is bitwise the unscaled set.
    let params = IntegrationParameters {
        fines_inertia_diameter: None,
        ..on.params.clone()
    };
    on.set_params(params).unwrap();
    assert_eq!(on.particles.inv_mass, off.particles.inv_mass);
    assert_eq!(on.particles.inv_inertia, off.particles.inv_inertia);
    assert_eq!(on.dt.to_bits(), off.dt.to_bits());
}

#[test]
fn a_reference_diameter_below_every_grain_leaves_the_trajectory_bitwise_unchanged() {
    let base = dembreak::scenes::peer_oedometer(857).unwrap();
    let mut off = base.clone();
    let mut on = base;
    let params = IntegrationParameters {
        fines_inertia_diameter: Some(1.5e-3),
        ..on.params.clone()
    };
    on.set_params(params).unwrap();
    let same = off.params.clone();
    off.set_params(same).unwrap();
    off.run(2000).unwrap();
    on.run(2000).unwrap();
    assert_eq!(off.particles.position, on.particles.position);
    assert_eq!(off.particles.velocity, on.particles.velocity);
    assert_eq!(off.walls[1].force, on.walls[1].force);
}

#[test]
fn a_world_with_fines_scaling_resumes_bit_for_bit_from_its_saved_state() {
    let mut sim = Simulation::new(small_config()).unwrap();
    sim.target = 0.5e6;
    sim.equilibrate(None).unwrap();
    make_fines(&mut sim, 2);
    set_fines(&mut sim, Some(1.0e-3));
    sim.servo_steps(300).unwrap();
    let bytes = bincode::serialize(&sim.world.state()).unwrap();
    let state: WorldState = bincode::deserialize(&bytes).unwrap();
    let mut resumed = World::from_state(state).unwrap();
    assert_eq!(resumed.params.fines_inertia_diameter, Some(1.0e-3));
    assert_eq!(resumed.particles.inv_mass, sim.world.particles.inv_mass);
    sim.world.run(500).unwrap();
    resumed.run(500).unwrap();
    assert_eq!(sim.world.particles.position, resumed.particles.position);
    assert_eq!(sim.world.particles.velocity, resumed.particles.velocity);
    assert_eq!(sim.world.dt.to_bits(), resumed.dt.to_bits());
}

/// 150 grains of 2 mm in a 12 mm cylinder, density scaling 100, tight equilibrium tolerances.
fn small_config() -> SceneConfig {
    let mut c = SceneConfig::default();
    c.sample.n_particles = 150;
    c.sample.cylinder_diameter = 0.012;
    c.sample.prep_platen_speed = 2.0;
    c.numerics.density_scale = 100.0;
    c.breakage.release.steps = 200;
    c.loading.stress_tolerance = 1e-3;
    c.loading.unbalanced_force_tolerance = 1e-3;
    c
}

/// Breaks every third grain `generations` times (the fragments of the last generation are
/// unbreakable), releasing each generation's overlaps before the next: 2 mm grains become
/// fragments of 2 mm / 2^(g/3).
fn make_fines(sim: &mut Simulation, generations: u32) {
    for g in 0..generations {
        let p = &mut sim.world.particles;
        for k in 0..p.len() {
            p.strength[k] = if p.id[k].is_multiple_of(3) || (g > 0 && p.generation[k] == g) {
                0.0
            } else {
                f64::INFINITY
            };
        }
        let broken = sim.find_breaking();
        assert!(!broken.is_empty());
        sim.break_particles(&broken);
        sim.servo_steps(400).unwrap();
    }
    let p = &mut sim.world.particles;
    p.strength.iter_mut().for_each(|s| *s = f64::INFINITY);
}

fn set_fines(sim: &mut Simulation, d: Option<f64>) {
    sim.config.numerics.fines_inertia_diameter = d;
    sim.world
        .set_params(sim.config.numerics.integration())
        .unwrap();
}

#[test]
fn a_loaded_packing_with_fines_reaches_the_same_quasi_static_equilibrium_with_scaled_inertia() {
    // A packing with fines of two generations (1.59 mm and 1.26 mm) under 0.5 MPa, then
    // loaded to 1 MPa with and without scaling the inertia of grains below 1.8 mm (factors
    // 1.29 and 2.04; the time step grows by 1.43). Equilibrium is force balance, which
    // inertia does not enter: both must stop at states that satisfy the same tolerances.
    let mut sim = Simulation::new(small_config()).unwrap();
    sim.target = 0.5e6;
    sim.equilibrate(None).unwrap();
    make_fines(&mut sim, 2);
    sim.equilibrate(None).unwrap();
    // The platen's measure of compression, the nominal void ratio (solid = sum of sphere
    // volumes): the tolerance below is built on the platen's travel. The net void ratio also
    // counts the overlaps, which differ between equilibria reached along different paths; its
    // differences are printed beside.
    let e_half = sim.void_ratio_nominal();
    let mut off = sim.clone();
    let mut on = sim.clone();
    let mut fine_dt = sim;
    set_fines(&mut on, Some(1.8e-3));
    fine_dt.config.numerics.dt_safety = 0.1;
    fine_dt
        .world
        .set_params(fine_dt.config.numerics.integration())
        .unwrap();
    assert!(
        on.world.dt > 1.4 * off.world.dt,
        "{} {}",
        on.world.dt,
        off.world.dt
    );
    let mut e = Vec::new();
    let mut e_net = Vec::new();
    let mut sigma = Vec::new();
    for s in [&mut off, &mut on, &mut fine_dt] {
        s.target = 1.0e6;
        let eq = s.equilibrate(None).unwrap();
        assert_eq!(eq, dembreak::oedometer::simulation::Equilibrium::Reached);
        e.push(s.void_ratio_nominal());
        e_net.push(s.void_ratio());
        sigma.push(s.sigma_v());
    }
    // Justified tolerance. Equilibrium is force balance, but which balanced state a packing
    // settles into depends on the path (rearrangements of the fines): any change of the
    // dynamics moves it a little. The measure of that path noise is a run that changes the
    // dynamics and not the statics in another way: the unscaled run with half the time step
    // (dt_safety 0.1). The scaled run must agree with the unscaled one within three times that
    // (the ratio of two draws of the same scatter), plus what the stress tolerance allows:
    // both stresses are within tol of the target, which through the packing's secant
    // compliance between 0.5 and 1 MPa (measured here, unscaled) is 2 tol sigma |de/dsigma|.
    let tol = off.config.loading.stress_tolerance;
    let de_dsigma = (e_half - e[0]).abs() / 0.5e6;
    let path_noise = (e[2] - e[0]).abs();
    let bound = 3.0 * path_noise + 2.0 * tol * 1.0e6 * de_dsigma;
    println!(
        "e_half {e_half:.6} e_off {:.7} e_on {:.7} e_dt0.1 {:.7} |de| {:.2e} |de_dt| {:.2e} bound {bound:.2e} sigma {sigma:?}",
        e[0],
        e[1],
        e[2],
        (e[0] - e[1]).abs(),
        (e[0] - e[2]).abs()
    );
    println!(
        "net void ratio: off {:.7} on {:.7} half step {:.7} (|de| {:.2e}, half step {:.2e})",
        e_net[0],
        e_net[1],
        e_net[2],
        (e_net[0] - e_net[1]).abs(),
        (e_net[0] - e_net[2]).abs()
    );
    assert!(e_half > e[0], "compression must reduce e");
    assert!((sigma[0] - sigma[1]).abs() <= 2.0 * tol * 1.0e6 + 1e-9);
    // The scaled run is a quasi-static compression like the unscaled one: the same change of
    // e under the load step within 5 %.
    let (de_off, de_on) = (e_half - e[0], e_half - e[1]);
    assert!(
        (de_on / de_off - 1.0).abs() < 0.05,
        "de off {de_off} on {de_on}"
    );
    assert!(
        (e[0] - e[1]).abs() <= bound,
        "void ratio off {} on {}: difference {} above {bound}",
        e[0],
        e[1],
        (e[0] - e[1]).abs()
    );
}
