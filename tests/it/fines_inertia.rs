//! Inertia scaling of the fines (`numerics.fines_inertia_diameter`): the automatic time step
//! follows the reference diameter, the true masses are kept for everything reported and for
//! gravity, the option changes nothing when no grain is a fine, a scaled world resumes bit
//! for bit from its state, and a loaded packing with fines comes to the same quasi-static
//! equilibrium as without the scaling. And where it is not valid: a scaled fine hit at the
//! speed of a fragment thrown by the paper's release is buried, and goes through a platen, as
//! Hertz's impact of its scaled mass predicts (docs/physics.md, the impact condition), unless
//! the impact guard (on by default) bounds its factor: then it stays within one radius of
//! the contact and bounces off the platen, and the guard changes nothing bit for bit while
//! the grains are slower than the condition's speed.

use crate::common::physics::{e_star, measure_impact, moving, rel, silica, sphere_mass, Hertz};
use dembreak::dynamics::particles::NewParticle;
use dembreak::dynamics::IntegrationParameters;
use dembreak::geometry::Wall;
use dembreak::oedometer::{SceneConfig, Simulation};
use dembreak::pipeline::StepError;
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

/// The hard case of the fines sweep (q seed 1, d_ref 0.25 mm, `campaigns/paper-fines-sweep.yaml`):
/// a fine of 2 mm / 256 = 7.8 um, its inertia x1000 (density scaling) x (0.25 / 0.0078)^2 =
/// 1024 (fines scaling), hit by a 1 mm fragment that the paper's full-force release throws at
/// 18 m/s. `fines` = `numerics.fines_inertia_diameter`. The time step is fixed at 1/500 of the
/// Hertz contact time, so that the overlap is the impact's and not the step's.
/// `guard`: the impact guard ([`World::set_fines_impact_guard`]); the Hertz values are those
/// of the unbounded factor either way.
fn fine_hit_at_release_speed(fines: Option<f64>, guard: bool) -> (World, Hertz) {
    let (r, big, v): (f64, f64, f64) = (2e-3 / 512.0, 0.5e-3, 18.0);
    let mat = silica(0.0, None);
    let probe = |dt: Option<f64>| {
        let params = IntegrationParameters {
            density_scale: 1000.0,
            fines_inertia_diameter: fines,
            dt_fixed: dt,
            ..IntegrationParameters::default()
        };
        let mut w = World::new(mat.clone(), params, Vec::<Wall>::new()).unwrap();
        w.set_fines_impact_guard(guard);
        w.add_particles(&[
            NewParticle::at_rest([0.0; 3], r),
            moving([-(big + r + 1e-7), 0.0, 0.0], [v, 0.0, 0.0], big),
        ]);
        w
    };
    let w = probe(None);
    let p = &w.particles;
    let hertz = Hertz {
        e_star: e_star(&mat),
        r_star: r * big / (r + big),
        m_star: 1.0 / (p.inv_mass[0] + p.inv_mass[1]),
        v,
    };
    (probe(Some(hertz.contact_time() / 500.0)), hertz)
}

#[test]
fn a_scaled_fine_hit_at_the_speed_of_a_released_fragment_is_buried_six_radii_deep_as_hertz_predicts(
) {
    let overlap = |w: &World| {
        let p = &w.particles;
        p.radius[0] + p.radius[1] - (p.position[0][0] - p.position[1][0])
    };
    let approach = |w: &World| w.particles.velocity[1][0] - w.particles.velocity[0][0];
    let mut buried = Vec::new();
    for fines in [None, Some(0.25e-3)] {
        let (mut w, hertz) = fine_hit_at_release_speed(fines, false);
        let r = w.particles.radius[0];
        let imp = measure_impact(&mut w, overlap, approach, |_| {}, 100_000);
        // With 500 steps per contact the measured peak agreed with Hertz to four digits
        // (2026-12-21); 1 % is the margin for the step's discretisation.
        assert!(
            rel(imp.delta_max, hertz.delta_max()).abs() < 0.01,
            "{fines:?}: delta_max {} against Hertz {}",
            imp.delta_max,
            hertz.delta_max()
        );
        // The closed form of docs/physics.md for a fine hit by a much heavier grain:
        // delta / r = (5 pi / 4 rho_eff v^2 / E*)^(2/5), rho_eff its integration density. It
        // takes m* = m_fine and R* = r, 0.2 % from the pair's values here.
        let rho_eff = 2650.0 * 1000.0 * fines.map_or(1.0, |d| (d / (2.0 * r)).powi(2));
        let closed =
            (5.0 * std::f64::consts::PI / 4.0 * rho_eff * 18.0 * 18.0 / hertz.e_star).powf(0.4);
        assert!(
            rel(imp.delta_max / r, closed).abs() < 0.01,
            "{fines:?}: delta/r {} against {closed}",
            imp.delta_max / r
        );
        println!(
            "fines {fines:?}: delta_max / r = {:.4} (Hertz {:.4}, closed form {closed:.4})",
            imp.delta_max / r,
            hertz.delta_max() / r
        );
        buried.push(imp.delta_max / r);
    }
    // Unscaled (density scaling only) the fine is dented by 0.38 r; scaled x1024 (the factor
    // grows as d_ref^2) it is buried by 6.1 r, three times its own diameter: 1024^(2/5) = 16
    // times deeper.
    assert!(buried[0] < 0.4, "unscaled: {}", buried[0]);
    assert!(buried[1] > 6.0, "scaled: {}", buried[1]);
    assert!(rel(buried[1] / buried[0], 1024f64.powf(0.4)).abs() < 0.01);
}

#[test]
fn a_scaled_fine_thrown_at_a_platen_goes_through_it_where_the_unscaled_one_bounces_off() {
    // The same fine, thrown up at the top platen (normal -z) at 15.7 m/s, the speed towards
    // the platen of the fine of the sweep's failure. Hertz on a wall of the
    // grain material: delta / r = (5 pi / 4 rho_eff v^2 / E*)^(2/5) = 0.34 unscaled, 5.5
    // scaled, and a sphere lies wholly beyond the wall once delta > 2 r.
    let (r, v): (f64, f64) = (2e-3 / 512.0, 15.7);
    let mat = silica(0.0, None);
    for fines in [None, Some(0.25e-3)] {
        let factor = 1000.0 * fines.map_or(1.0, |d| (d / (2.0 * r)).powi(2));
        let hertz = Hertz {
            e_star: e_star(&mat),
            r_star: r,
            m_star: sphere_mass(2650.0, r) * factor,
            v,
        };
        let params = IntegrationParameters {
            density_scale: 1000.0,
            fines_inertia_diameter: fines,
            dt_fixed: Some(hertz.contact_time() / 500.0),
            ..IntegrationParameters::default()
        };
        let platen = Wall::plane([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        let mut w = World::new(mat.clone(), params, vec![platen]).unwrap();
        w.set_fines_impact_guard(false);
        w.add_particles(&[moving([0.0, 0.0, -r - 1e-8], [0.0, 0.0, v], r)]);
        let mut deepest = 0.0f64;
        let mut outcome = None;
        for _ in 0..100_000 {
            let step = w.step();
            // The state of the failing step is kept: the overlap that failed it counts.
            deepest = deepest.max(w.particles.position[0][2] + r);
            if let Err(e) = step {
                outcome = Some(e);
                break;
            }
            if w.particles.velocity[0][2] < 0.0 && w.particles.position[0][2] < -r {
                break;
            }
        }
        println!(
            "fines {fines:?}: deepest overlap / r = {:.4} (Hertz {:.4}), outcome {outcome:?}",
            deepest / r,
            hertz.delta_max() / r
        );
        if fines.is_none() {
            assert!(outcome.is_none(), "unscaled: {outcome:?}");
            assert!(w.particles.velocity[0][2] < 0.0, "unscaled: no rebound");
            assert!(rel(deepest, hertz.delta_max()).abs() < 0.01, "{deepest}");
            assert!(deepest / r < 0.35, "unscaled: {}", deepest / r);
        } else {
            assert!(hertz.delta_max() / r > 5.0, "{}", hertz.delta_max() / r);
            match outcome {
                Some(StepError::Escaped { id, wall, .. }) => assert_eq!((id, wall), (0, 0)),
                other => panic!("scaled: expected the escape, got {other:?} (deepest {deepest})"),
            }
            assert!(deepest > 2.0 * r);
        }
    }
}

/// The fine of [`fine_hit_at_release_speed`] thrown up at the top platen at `v` (m/s), with
/// fines scaling of 0.25 mm and the impact guard as given; returns the deepest overlap / r
/// and the first step error.
fn fine_thrown_at_platen(guard: bool, v: f64) -> (World, f64, Option<StepError>) {
    let r: f64 = 2e-3 / 512.0;
    let mat = silica(0.0, None);
    let hertz = Hertz {
        e_star: e_star(&mat),
        r_star: r,
        m_star: sphere_mass(2650.0, r) * 1000.0,
        v,
    };
    let params = IntegrationParameters {
        density_scale: 1000.0,
        fines_inertia_diameter: Some(0.25e-3),
        dt_fixed: Some(hertz.contact_time() / 500.0),
        ..IntegrationParameters::default()
    };
    let platen = Wall::plane([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
    let mut w = World::new(mat, params, vec![platen]).unwrap();
    w.set_fines_impact_guard(guard);
    w.add_particles(&[moving([0.0, 0.0, -r - 1e-8], [0.0, 0.0, v], r)]);
    let mut deepest = 0.0f64;
    for _ in 0..200_000 {
        let step = w.step();
        deepest = deepest.max(w.particles.position[0][2] + r);
        if let Err(e) = step {
            return (w, deepest / r, Some(e));
        }
        if w.particles.velocity[0][2] < 0.0 && w.particles.position[0][2] < -r {
            break;
        }
    }
    (w, deepest / r, None)
}

#[test]
fn with_the_impact_guard_the_fine_that_went_through_the_platen_bounces_off_within_one_radius() {
    // The failure of the fines sweep's q seed 1 (a 7.8 um fine with factor 1024 thrown at
    // the platen at 15.7 m/s), reproduced without the guard and contained with it: the
    // guard bounds the factor at the condition for twice the fine's speed, 31.4 m/s,
    // E* / (5 pi / 4 rho s v^2) = 3.6, so the overlap at 15.7 m/s is (1/4)^(2/5) = 0.57
    // of the radius at which the condition holds with equality, whatever the step.
    let (_, deepest_off, failed) = fine_thrown_at_platen(false, 15.7);
    assert!(
        matches!(failed, Some(StepError::Escaped { .. })),
        "without the guard: {failed:?} (deepest {deepest_off})"
    );
    let (w, deepest, outcome) = fine_thrown_at_platen(true, 15.7);
    println!("guard on: deepest overlap / r = {deepest:.4}, outcome {outcome:?}");
    assert!(outcome.is_none(), "with the guard: {outcome:?}");
    assert!(
        w.particles.velocity[0][2] < 0.0,
        "with the guard: no rebound"
    );
    assert!(w.counters.fines_bounded_steps > 0);
    // The bound in flight, the condition at 2 x 15.7 m/s: 3.6 against 1024 unbounded. As
    // the fine slows in the contact the bound rises and the fine keeps its momentum, so its
    // kinetic energy only falls: the overlap stays below the 0.57 r of the bound in flight.
    let bound = dembreak::dynamics::integration::impact_factor_bound(
        e_star(&silica(0.0, None)),
        2650.0,
        1000.0,
        2.0 * 15.7,
    );
    assert!((3.0..4.0).contains(&bound), "bound {bound}");
    assert!(deepest < 0.58, "with the guard: buried {deepest} r");
}

#[test]
fn with_the_impact_guard_a_fine_hit_at_release_speed_stays_within_one_radius_of_the_contact() {
    let overlap = |w: &World| {
        let p = &w.particles;
        p.radius[0] + p.radius[1] - (p.position[0][0] - p.position[1][0])
    };
    let approach = |w: &World| w.particles.velocity[1][0] - w.particles.velocity[0][0];
    let (mut w, _) = fine_hit_at_release_speed(Some(0.25e-3), true);
    let r = w.particles.radius[0];
    let imp = measure_impact(&mut w, overlap, approach, |_| {}, 200_000);
    println!("guard on: delta_max / r = {:.4}", imp.delta_max / r);
    // Unbounded: 6.1 r (the test above). Bounded at twice the fastest speed, 36 m/s, and
    // then at twice the fine's rebound speed: at most (1/4)^(2/5) = 0.57 r at 18 m/s.
    assert!(imp.delta_max / r < 0.6, "buried {} r", imp.delta_max / r);
    assert!(w.counters.fines_bounded_steps > 0);
}

#[test]
fn the_impact_guard_changes_nothing_bit_for_bit_while_the_grains_are_slower_than_its_speed() {
    // Grains at 0.4 m/s with a fine of factor 25 (0.1 mm under d_ref 0.5 mm): the bound at
    // 0.8 m/s is about 5600, far above 25, so the guard never binds.
    let run = |guard: bool| {
        let mut w = three_grains(Some(0.5e-3), 1000.0);
        w.set_fines_impact_guard(guard);
        w.run(3000).unwrap();
        w
    };
    let (off, on) = (run(false), run(true));
    assert_eq!(on.counters.fines_bounded_steps, 0);
    assert_eq!(off.particles.position, on.particles.position);
    assert_eq!(off.particles.velocity, on.particles.velocity);
    assert_eq!(off.particles.inv_mass, on.particles.inv_mass);
    assert_eq!(off.dt.to_bits(), on.dt.to_bits());
}

#[test]
fn a_world_whose_impact_guard_binds_resumes_bit_for_bit_from_its_saved_state() {
    let (mut w, _) = fine_hit_at_release_speed(Some(0.25e-3), true);
    w.run(300).unwrap();
    assert!(w.counters.fines_bounded_steps > 0);
    let bytes = bincode::serialize(&w.state()).unwrap();
    let state: WorldState = bincode::deserialize(&bytes).unwrap();
    let mut resumed = World::from_state(state).unwrap();
    w.run(700).unwrap();
    resumed.run(700).unwrap();
    assert_eq!(w.particles.position, resumed.particles.position);
    assert_eq!(w.particles.velocity, resumed.particles.velocity);
    assert_eq!(w.particles.inv_mass, resumed.particles.inv_mass);
    assert_eq!(w.time.to_bits(), resumed.time.to_bits());
}

#[test]
fn the_largest_fines_factor_bounds_a_sub_micrometre_fine_and_the_step_follows_it() {
    // A fine of 0.5 um under d_ref = 0.25 mm has the factor 250 000; bounded at 1000 it is
    // integrated as 1000 times heavier than itself, and the step is that of its own size
    // times sqrt(1000).
    let (r, r_big): (f64, f64) = (0.25e-6, 0.5e-3);
    let params = IntegrationParameters {
        density_scale: 1000.0,
        fines_inertia_diameter: Some(0.25e-3),
        ..IntegrationParameters::default()
    };
    let mut w = World::new(silica(0.0, None), params, Vec::<Wall>::new()).unwrap();
    w.set_fines_max_factor(1000.0);
    w.add_particles(&[
        NewParticle::at_rest([0.0; 3], r),
        NewParticle::at_rest([0.01, 0.0, 0.0], r_big),
    ]);
    let unbounded_dt = w.dt;
    let t0 = w.time;
    w.step().unwrap();
    let p = &w.particles;
    let factor = 1.0 / (p.inv_mass[0] * p.mass[0] * 1000.0);
    assert!(rel(factor, 1000.0).abs() < 1e-12, "factor {factor}");
    let want = 0.2 * rayleigh(r) * (1000.0f64 * 1000.0).sqrt();
    assert!(
        rel(w.time - t0, want).abs() < 1e-12,
        "step {} want {want}",
        w.time - t0
    );
    assert!(w.time - t0 < unbounded_dt);
    // Without the bound (a world's default) the factor is 250 000.
    let mut free = World::new(silica(0.0, None), w.params.clone(), Vec::<Wall>::new()).unwrap();
    free.set_fines_impact_guard(false);
    free.add_particles(&[NewParticle::at_rest([0.0; 3], r)]);
    free.step().unwrap();
    let p = &free.particles;
    assert!(rel(1.0 / (p.inv_mass[0] * p.mass[0] * 1000.0), 250_000.0).abs() < 1e-9);
}
