//! Energy conservation of the undamped, frictionless integrator in a dense, vibrating packing.
//!
//! Velocity Verlet is symplectic: with no dissipation and a fixed step, the total energy
//! (translational + rotational kinetic + Hertz elastic, grain–grain and grain–wall) oscillates
//! by O((omega dt)^2) around its initial value and does not drift.
//!
//! Run with `cargo test --release --test it core_energy:: -- --nocapture` to see the numbers.

use crate::common::physics::*;
use dembreak::dynamics::particles::NewParticle;
use dembreak::geometry::Wall;
use dembreak::scenes::{packing_dir, read_packing};
use dembreak::{IntegrationParameters, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A random vector with components uniform in [-a, a].
fn random_vec(rng: &mut ChaCha8Rng, a: f64) -> [f64; 3] {
    [0, 1, 2].map(|_| rng.gen_range(-a..=a))
}

#[test]
fn dense_vibrating_packing_conserves_energy() {
    // The 857 spheres of 2 mm pressed to about 2 MPa in a cylinder of radius 10 mm between two
    // platens: every sphere starts with several Hertz contacts.
    let pk = read_packing(&packing_dir(), "dense857").unwrap();
    let walls = vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
        Wall::plane([0.0, 0.0, pk.z_top], [0.0, 0.0, -1.0]),
        Wall::cylinder(0.0, 0.0, 0.01),
    ];
    // Frictionless, undamped, no gravity, automatic time step (0.2 x Rayleigh step).
    let params = IntegrationParameters::default();
    let mut w = World::new(silica(0.0, None), params, walls).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(20160101);
    let ps: Vec<NewParticle> = pk
        .spheres
        .iter()
        .map(|s| NewParticle {
            // Vibration: random velocity components up to 1 m/s and spins up to 1000 rad/s,
            // a kinetic energy comparable to the elastic energy of the pressed packing.
            velocity: random_vec(&mut rng, 1.0),
            omega: random_vec(&mut rng, 1000.0),
            ..NewParticle::at_rest([s[0], s[1], s[2]], s[3])
        })
        .collect();
    w.add_particles(&ps);
    w.sort_spatially();
    w.compute_forces().unwrap();

    let e0 = w.total_energy();
    let (k0, el0) = (w.particles.kinetic_energy(), w.elastic_energy());
    println!(
        "N = {}, dt = {:.4e} s, mean contacts {:.2}; E0 = {e0:.6e} J (kinetic {k0:.4e}, elastic {el0:.4e})",
        w.particles.len(),
        w.dt,
        w.mean_contacts()
    );
    assert!(k0 > 0.1 * e0 && el0 > 0.1 * e0, "both energies must matter");
    let steps = 10_000;
    let mut worst = 0.0f64;
    let mut ke_min = f64::INFINITY;
    let mut ke_max = 0.0f64;
    for s in 1..=steps {
        w.step().unwrap();
        let e = w.total_energy();
        let err = (e - e0) / e0;
        worst = worst.max(err.abs());
        let ke = w.particles.kinetic_energy();
        ke_min = ke_min.min(ke);
        ke_max = ke_max.max(ke);
        assert!(
            err.abs() < 1e-3,
            "step {s}: energy {e:e} J drifted by {err:+.3e} from {e0:e}"
        );
    }
    let e_end = w.total_energy();
    println!(
        "after {steps} steps ({} neighbour rebuilds): E = {e_end:.6e} J, final {:+.3e}, worst |dE|/E0 {worst:.3e}; \
         kinetic energy ranged {ke_min:.3e} .. {ke_max:.3e} J",
        w.counters.rebuilds,
        rel(e_end, e0)
    );
    // The energy really was exchanged between its forms (the test is not vacuous).
    assert!(ke_max - ke_min > 0.1 * k0);
}

/// The tangential springs of sphere–wall contacts store energy too: a sphere squeezed between
/// two frictional platens (mu = 0.5) and given a small sideways velocity oscillates in the
/// stick regime (|Ft| < mu Fn throughout), exchanging kinetic and tangential spring energy.
/// The normal overlaps stay constant, so the total energy must stay constant to a small
/// fraction of the initial kinetic energy.
#[test]
fn frictional_wall_contacts_store_tangential_energy() {
    let r = 1e-3;
    let delta = 1e-6;
    let walls = vec![
        Wall::plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0]).with_friction(0.5),
        Wall::plane([0.0, 0.0, 2.0 * (r - delta)], [0.0, 0.0, -1.0]).with_friction(0.5),
    ];
    let params = IntegrationParameters {
        dt_fixed: Some(1e-8),
        ..IntegrationParameters::default()
    };
    let mut w = World::new(silica(0.5, None), params, walls).unwrap();
    w.add_particles(&[moving([0.0, 0.0, r - delta], [0.02, 0.0, 0.0], r)]);
    w.compute_forces().unwrap();
    let e0 = w.total_energy();
    let k0 = w.particles.kinetic_energy();
    let mut worst = 0.0f64;
    let mut k_min = k0;
    for _ in 0..5000 {
        w.step().unwrap();
        worst = worst.max((w.total_energy() - e0).abs());
        k_min = k_min.min(w.particles.kinetic_energy());
        let f = w.walls[0].force;
        assert!(
            (f[0] * f[0] + f[1] * f[1]).sqrt() < 0.5 * f[2].abs(),
            "slid"
        );
    }
    println!(
        "sphere between frictional platens: kinetic energy {k0:.4e} J down to {k_min:.4e} J, \
         worst |E - E0| = {worst:.3e} J ({:.2e} of the initial kinetic energy)",
        worst / k0
    );
    assert!(k_min < 0.5 * k0, "no exchange with the tangential springs");
    assert!(worst < 1e-3 * k0, "energy not conserved: {worst:e} J");
}
