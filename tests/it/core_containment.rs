//! Containment and failure reporting: spheres thrown at 5–20 m/s in random directions at a
//! cylinder wall and two platens never leave them, with the automatic time step; a NaN is
//! reported as a [`StepError`] naming the particle.
//!
//! Run with `cargo test --release --test it core_containment:: -- --nocapture`.

use crate::common::physics::*;
use dembreak::dynamics::particles::NewParticle;
use dembreak::geometry::Wall;
use dembreak::math::*;
use dembreak::{IntegrationParameters, Material, StepError, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Cylinder radius and platen spacing, m.
const RC: f64 = 4e-3;
const H: f64 = 8e-3;

/// `n` non-overlapping spheres of radii 0.4–1 mm inside the cylinder, with speeds uniform in
/// [5, 20] m/s in uniformly random directions and random spins.
fn thrown(rng: &mut ChaCha8Rng, n: usize) -> Vec<NewParticle> {
    let mut out: Vec<NewParticle> = Vec::new();
    while out.len() < n {
        let r = rng.gen_range(0.4e-3..1.0e-3);
        let rho = (RC - r) * rng.gen::<f64>().sqrt();
        let phi = rng.gen_range(0.0..std::f64::consts::TAU);
        let x = [rho * phi.cos(), rho * phi.sin(), rng.gen_range(r..H - r)];
        if out.iter().any(|p| norm(sub(p.position, x)) < p.radius + r) {
            continue;
        }
        // Uniform direction: a point drawn uniformly in the unit ball (rejection), normalised.
        let dir = loop {
            let d = [0, 1, 2].map(|_| rng.gen_range(-1.0..1.0));
            let l = norm(d);
            if l > 0.1 && l <= 1.0 {
                break scale(d, 1.0 / l);
            }
        };
        let speed = rng.gen_range(5.0..20.0);
        out.push(NewParticle {
            velocity: scale(dir, speed),
            omega: [0, 1, 2].map(|_| rng.gen_range(-1e4..1e4)),
            ..NewParticle::at_rest(x, r)
        });
    }
    out
}

/// Throws 40 spheres and runs `steps` steps, checking after every step that every centre is
/// inside the cylinder and between the platens; prints the deepest wall overlap / radius.
/// With `energy_tol`, also checks that the total energy changed by less than that fraction.
fn contain(
    label: &str,
    mat: Material,
    params: IntegrationParameters,
    wall_mu: f64,
    steps: u64,
    energy_tol: Option<f64>,
) {
    let walls = vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]).with_friction(wall_mu),
        Wall::plane([0.0, 0.0, H], [0.0, 0.0, -1.0]).with_friction(wall_mu),
        Wall::cylinder(0.0, 0.0, RC).with_friction(wall_mu),
    ];
    let mut w = World::new(mat, params, walls).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(2011);
    w.add_particles(&thrown(&mut rng, 40));
    w.compute_forces().unwrap();
    let e0 = w.total_energy();
    let mut deepest = 0.0f64;
    let mut wall_hits = 0usize;
    for s in 1..=steps {
        w.step()
            .unwrap_or_else(|e| panic!("{label}: step {s}: {e}"));
        let p = &w.particles;
        for k in 0..p.len() {
            let x = p.position[k];
            let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
            assert!(
                rho < RC && x[2] > 0.0 && x[2] < H,
                "{label}: step {s}: particle {} outside: rho = {rho:e}, z = {:e}",
                p.id[k],
                x[2]
            );
            for wall in &w.walls {
                deepest = deepest.max((p.radius[k] - wall.distance(x)) / p.radius[k]);
            }
        }
        wall_hits += w.walls.iter().map(|w| w.n_contacts).sum::<usize>();
    }
    let e1 = w.total_energy();
    println!(
        "{label}: dt = {:.3e} s, {steps} steps ({:.2} ms), {wall_hits} wall-contact steps, deepest wall \
         overlap {:.3} % of r, kinetic + elastic energy {e0:.4e} -> {e1:.4e} J ({:+.2e})",
        w.dt,
        w.time * 1e3,
        100.0 * deepest,
        rel(e1, e0)
    );
    assert!(
        wall_hits > 1000,
        "{label}: the spheres barely touched the walls"
    );
    if let Some(tol) = energy_tol {
        // Elastic and frictionless: kinetic + elastic energy is conserved as well.
        assert!(!w.has_friction() && w.law.damping_c == 0.0);
        assert!(
            rel(e1, e0).abs() < tol,
            "{label}: energy drift {:+.3e}",
            rel(e1, e0)
        );
    }
}

#[test]
fn thrown_spheres_stay_inside_cylinder_and_platens() {
    // Elastic and frictionless, automatic time step (0.2 x Rayleigh step of r_min).
    contain(
        "elastic, frictionless, dt_safety 0.2",
        silica(0.0, None),
        IntegrationParameters::default(),
        0.0,
        20_000,
        Some(1e-3),
    );
    // Frictional (grains 0.5, walls 0.3) and viscous (restitution 0.5), automatic step.
    contain(
        "friction + damping, dt_safety 0.2",
        silica(0.5, Some(0.5)),
        IntegrationParameters::default(),
        0.3,
        20_000,
        None,
    );
    // A fixed step of 2e-7 s (0.45 x Rayleigh step of the smallest sphere), elastic: still
    // contained, though with only about 6 steps per 20 m/s contact the energy error of the
    // integrator reaches a few 1e-3.
    contain(
        "elastic, frictionless, dt_fixed 2e-7 s",
        silica(0.0, None),
        IntegrationParameters {
            dt_fixed: Some(2e-7),
            ..IntegrationParameters::default()
        },
        0.0,
        8_000,
        None,
    );
    // A coarser automatic step (half the Rayleigh step), elastic and frictional.
    contain(
        "elastic, friction, dt_safety 0.5",
        silica(0.5, None),
        IntegrationParameters {
            dt_safety: 0.5,
            ..IntegrationParameters::default()
        },
        0.3,
        8_000,
        None,
    );
}

/// Five spheres resting on a plane, spatially sorted so that slots and ids differ, stepped
/// 10 times; then `poison` corrupts the grain with id 3 and the next step must fail with
/// `NonFinite` naming it.
fn expect_non_finite(label: &str, friction: f64, poison: impl Fn(&mut World, usize)) {
    let walls = vec![Wall::plane([0.0; 3], [0.0, 0.0, 1.0])];
    let mut w = World::new(
        silica(friction, None),
        IntegrationParameters::default(),
        walls,
    )
    .unwrap();
    let ps: Vec<NewParticle> = (0..5)
        .map(|k| moving([(4 - k) as f64 * 3e-3, 0.0, 1.5e-3], [0.0, 0.0, -0.1], 1e-3))
        .collect();
    w.add_particles(&ps);
    w.compute_forces().unwrap();
    w.run(10).unwrap();
    // The spatial sort (x ascending here) reverses the slots.
    w.sort_spatially();
    let slot = w.particles.id.iter().position(|&i| i == 3).unwrap();
    assert_ne!(slot, 3);
    poison(&mut w, slot);
    let steps_before = w.steps;
    match w.step() {
        Err(e @ StepError::NonFinite { id, step, .. }) => {
            println!("{label} in slot {slot}: {e}");
            assert_eq!(id, 3, "{label}");
            assert_eq!(step, steps_before + 1, "{label}");
        }
        other => panic!("{label}: expected NonFinite for id 3, got {other:?}"),
    }
}

#[test]
fn non_finite_state_is_reported_with_the_particle_id() {
    for mu in [0.0, 0.5] {
        expect_non_finite(&format!("NaN velocity, mu = {mu}"), mu, |w, k| {
            w.particles.velocity[k][1] = f64::NAN
        });
        expect_non_finite(&format!("infinite position, mu = {mu}"), mu, |w, k| {
            w.particles.position[k][0] = f64::INFINITY
        });
        expect_non_finite(&format!("NaN spin, mu = {mu}"), mu, |w, k| {
            w.particles.omega[k][2] = f64::NAN
        });
    }
}

#[test]
fn sphere_wholly_beyond_a_wall_is_reported_as_escaped() {
    let walls = vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
        Wall::cylinder(0.0, 0.0, 5e-3),
    ];
    let mut w = World::new(silica(0.0, None), IntegrationParameters::default(), walls).unwrap();
    // Centre 1.1 mm beyond the cylinder surface: the whole sphere of 1 mm lies outside
    // (overlap 2.1 r).
    w.add_particles(&[
        NewParticle::at_rest([0.0, 0.0, 2e-3], 1e-3),
        NewParticle::at_rest([6.1e-3, 0.0, 2e-3], 1e-3),
    ]);
    match w.step() {
        Err(StepError::Escaped { id, wall, .. }) => {
            assert_eq!((id, wall), (1, 1));
        }
        other => panic!("expected Escaped, got {other:?}"),
    }
}

#[test]
fn sphere_with_its_centre_just_past_a_wall_is_pushed_back_inside() {
    // A wall is a half-space: a sphere whose centre has crossed it but which still reaches
    // inside (overlap between r and 2 r, as a fragment thrown by a full-force sibling release
    // can do for a few steps) feels the wall's Hertz force along the inward normal.
    for (label, wall, x, inward) in [
        ("platen", 0usize, [0.0, 0.0, -0.1e-3], [0.0, 0.0, 1.0]),
        ("cylinder", 1, [5.1e-3, 0.0, 2e-3], [-1.0, 0.0, 0.0]),
    ] {
        let walls = vec![
            Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
            Wall::cylinder(0.0, 0.0, 5e-3),
        ];
        let mut w = World::new(silica(0.0, None), IntegrationParameters::default(), walls).unwrap();
        w.add_particles(&[NewParticle::at_rest(x, 1e-3)]);
        let overlap = w.walls[wall].contact(x, 1e-3).unwrap().overlap;
        assert!(
            overlap > 1e-3 && overlap < 2e-3,
            "{label}: overlap {overlap}"
        );
        for _ in 0..10 {
            w.step().unwrap_or_else(|e| panic!("{label}: {e}"));
        }
        let v = w.particles.velocity[0];
        let along = v[0] * inward[0] + v[1] * inward[1] + v[2] * inward[2];
        assert!(along > 0.0, "{label}: velocity {v:?} is not inward");
    }
}
