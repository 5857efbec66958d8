//! The per-particle average stress tensor of a sphere under a diametral load.
//!
//! sigma_ij = -(1/V) sum_c (x_c - x_p)_i F_j^c (compression positive). A sphere of diameter d
//! squeezed by two opposite forces F has one non-zero principal stress,
//! sigma1 = F d / V = 6 F / (pi d^2), and sigma2 = sigma3 = 0. (The engine puts the contact
//! point in the middle of the overlap, at r - delta/2 from the centre, so the measured sigma1 is
//! 6 F (d - delta) / (pi d^3): relative difference delta / d, 5e-4 here.)
//!
//! Run with `cargo test --release --test it core_stress:: -- --nocapture` to see the numbers.

use crate::common::physics::*;
use dembreak::dynamics::particles::NewParticle;
use dembreak::geometry::Wall;
use dembreak::math::*;
use dembreak::{IntegrationParameters, World};
use nalgebra::{Matrix3, SymmetricEigen, Vector3};

const R: f64 = 1e-3;
/// Overlap at each platen, m (delta / d = 5e-4).
const DELTA: f64 = 1e-6;

/// Principal stresses in decreasing order and the unit direction of the largest.
fn principal(s: [f64; 6]) -> ([f64; 3], Vector3<f64>) {
    let [xx, xy, xz, yy, yz, zz] = s;
    let m = Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
    let eig = SymmetricEigen::new(m);
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let vals = idx.map(|k| eig.eigenvalues[k]);
    (vals, eig.eigenvectors.column(idx[0]).into_owned())
}

/// Two platens with unit normal `n` pointing into the domain from the lower one; the spheres
/// are centred on a line along `n`; the first touches the lower platen by `DELTA`, the last the
/// upper platen by `DELTA`, neighbours overlap by `pair_overlap`. Forces are evaluated once.
fn column(n: Vec3, n_spheres: usize, pair_overlap: f64) -> World {
    let c0 = [0.3e-3, -0.2e-3, 1.5e-3];
    let centres: Vec<Vec3> = (0..n_spheres)
        .map(|k| axpy(c0, k as f64 * (2.0 * R - pair_overlap), n))
        .collect();
    let bottom = axpy(c0, -(R - DELTA), n);
    let top = axpy(centres[n_spheres - 1], R - DELTA, n);
    let walls = vec![Wall::plane(bottom, n), Wall::plane(top, scale(n, -1.0))];
    let params = IntegrationParameters::default();
    let mut w = World::new(silica(0.5, None), params, walls).unwrap();
    let ps: Vec<NewParticle> = centres
        .iter()
        .map(|&x| NewParticle::at_rest(x, R))
        .collect();
    w.add_particles(&ps);
    w.compute_forces().unwrap();
    w
}

/// Checks sigma1 = 6 F / (pi d^2) to 1 %, sigma2, sigma3 to 1e-6 sigma1, and that sigma1 acts
/// along the load axis `n`.
fn check(label: &str, w: &World, n: Vec3) {
    let f_platen = norm(w.walls[0].force);
    let f_top = norm(w.walls[1].force);
    assert!(rel(f_top, f_platen).abs() < 1e-9, "platens unbalanced");
    let d = 2.0 * R;
    // Expected: sigma1 = F d / V = 6 F / (pi d^2).
    let s1_exp = 6.0 * f_platen / (std::f64::consts::PI * d * d);
    let loads = w.particle_loads();
    for (k, &s) in loads.stress.iter().enumerate() {
        let (sv, dir) = principal(s);
        let align = (dir[0] * n[0] + dir[1] * n[1] + dir[2] * n[2]).abs();
        println!(
            "{label}, sphere {k}: F = {f_platen:.5} N, sigma = ({:.6e}, {:.3e}, {:.3e}) Pa, \
             6F/(pi d^2) = {s1_exp:.6e} ({:+.2e}), |n1 . n| = {align:.15}",
            sv[0],
            sv[1],
            sv[2],
            rel(sv[0], s1_exp)
        );
        assert!(sv[0] > 0.0, "compression must be positive");
        assert!(
            rel(sv[0], s1_exp).abs() < 0.01,
            "sigma1 {} vs {s1_exp}",
            sv[0]
        );
        assert!(sv[1].abs() < 1e-6 * sv[0] && sv[2].abs() < 1e-6 * sv[0]);
        assert!(align > 1.0 - 1e-9, "sigma1 is not along the load axis");
        assert_eq!(loads.coordination[k], 2);
        assert!(rel(loads.fmax[k], f_platen).abs() < 1e-9);
    }
}

#[test]
fn sphere_between_platens_has_uniaxial_stress() {
    // Axis-aligned platens (stress tensor diagonal) and oblique ones (full tensor).
    for (label, n) in [
        ("z platens", [0.0, 0.0, 1.0]),
        ("oblique platens", scale([1.0, 2.0, 2.0], 1.0 / 3.0)),
    ] {
        let w = column(n, 1, 0.0);
        // The platen force is Hertz's (4/3) E* sqrt(R) delta^(3/2) (wall: R* = R).
        let f_hertz = 4.0 / 3.0 * e_star(&w.material) * R.sqrt() * DELTA.powf(1.5);
        assert!(rel(norm(w.walls[0].force), f_hertz).abs() < 1e-12);
        check(label, &w, n);
    }
}

#[test]
fn two_spheres_between_platens_have_uniaxial_stress() {
    // Both spheres carry the same force F through one wall contact and the pair contact:
    // (4/3) E* sqrt(R) dw^(3/2) = (4/3) E* sqrt(R/2) dp^(3/2)  =>  dp = 2^(1/3) dw.
    let n = scale([2.0, -1.0, 2.0], 1.0 / 3.0);
    let w = column(n, 2, 2f64.powf(1.0 / 3.0) * DELTA);
    let f_pair = w
        .pairs
        .out
        .iter()
        .map(|o| o.normal_force)
        .fold(0.0, f64::max);
    assert!(rel(f_pair, norm(w.walls[0].force)).abs() < 1e-9);
    check("two spheres, oblique platens", &w, n);
}

/// With frictional platens the wall contacts carry tangential forces, and the stress tensor
/// must include them: it equals -(1/V) sum_walls (x_c - x_p) (x) F_c computed here from the
/// wall loads (F_c = -wall.force, x_c - x_p = -(r - delta/2) n_wall), component by component.
#[test]
fn stress_includes_tangential_wall_forces() {
    let n = [0.0, 0.0, 1.0];
    let mut w = column(n, 1, 0.0);
    for wall in w.walls.iter_mut() {
        wall.friction = 0.5;
    }
    // Shear the sphere: the top platen slides along x for 50 steps.
    w.walls[1].velocity = [0.05, 0.0, 0.0];
    w.compute_forces().unwrap();
    w.run(50).unwrap();
    let x = w.particles.position[0];
    let vol = 4.0 / 3.0 * std::f64::consts::PI * R * R * R;
    let mut s = [[0.0f64; 3]; 3];
    for wall in &w.walls {
        let delta = R - wall.distance(x);
        let nw = match wall.shape {
            dembreak::geometry::WallShape::Plane { normal, .. } => normal,
            _ => unreachable!(),
        };
        let branch = scale(nw, -(R - 0.5 * delta));
        let f = scale(wall.force, -1.0);
        for a in 0..3 {
            for b in 0..3 {
                s[a][b] -= 0.5 * (branch[a] * f[b] + branch[b] * f[a]) / vol;
            }
        }
    }
    let expected = [s[0][0], s[0][1], s[0][2], s[1][1], s[1][2], s[2][2]];
    let got = w.particle_loads().stress[0];
    let scale_ = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    println!("frictional platens: stress {got:.6?} Pa, from wall forces {expected:.6?} Pa");
    assert!(
        expected[2].abs() > 1e-3 * scale_,
        "no shear stress to check"
    );
    for k in 0..6 {
        assert!(
            (got[k] - expected[k]).abs() < 1e-9 * scale_,
            "component {k}: {} vs {}",
            got[k],
            expected[k]
        );
    }
}

/// The stress a run uses (`World::particle_loads`, summed from the contact arms of the force
/// pass) is the tested `stress_from_contacts` of the contacts a snapshot records (contact
/// point in the middle of each overlap, force on the particle), for every grain of a sample
/// loaded to 2 MPa.
#[test]
fn the_stress_the_run_uses_is_the_tested_contact_sum() {
    use dembreak::breakage::stress_from_contacts;
    use dembreak::io::wall_index_of;
    use dembreak::oedometer::snapshot::contact_snapshot;
    use dembreak::oedometer::{SceneConfig, Simulation};
    let mut c = SceneConfig::default();
    c.sample.n_particles = 150;
    c.sample.cylinder_diameter = 0.012;
    c.sample.prep_platen_speed = 2.0;
    c.numerics.density_scale = 100.0;
    c.loading.stress_increment = 1.0e6;
    c.breakage.enabled = false;
    let mut sim = Simulation::new(c).unwrap();
    sim.run_stage().expect("no failure");
    sim.run_stage().expect("no failure");
    let w = &sim.world;
    let p = &w.particles;
    let loads = w.particle_loads();
    let cs = contact_snapshot(&sim);
    let slot: std::collections::HashMap<i64, usize> =
        p.id.iter()
            .enumerate()
            .map(|(k, &id)| (id as i64, k))
            .collect();
    let mut contacts: Vec<Vec<(Vec3, Vec3)>> = vec![Vec::new(); p.len()];
    for (k, pr) in cs.pair.iter().enumerate() {
        let i = slot[&pr[0]];
        let (xi, ri, d) = (p.position[i], p.radius[i], cs.overlap[k]);
        match wall_index_of(pr[1]) {
            Some(wi) => {
                // The contact point lies r - delta/2 from the centre, against the wall normal.
                let n = w.walls[wi].contact(xi, ri).unwrap().normal;
                contacts[i].push((axpy(xi, -(ri - 0.5 * d), n), cs.force[k]));
            }
            None => {
                let j = slot[&pr[1]];
                let xj = p.position[j];
                let dir = scale(sub(xj, xi), 1.0 / norm(sub(xj, xi)));
                let xc = axpy(xi, ri - 0.5 * d, dir);
                contacts[i].push((xc, cs.force[k]));
                contacts[j].push((xc, scale(cs.force[k], -1.0)));
            }
        }
    }
    let (mut worst, mut scale_) = (0.0f64, 0.0f64);
    for (i, list) in contacts.iter().enumerate() {
        let want = stress_from_contacts(p.position[i], p.radius[i], list);
        for (got, want) in loads.stress[i].iter().zip(want) {
            worst = worst.max((got - want).abs());
            scale_ = scale_.max(want.abs());
        }
        assert_eq!(loads.coordination[i] as usize, list.len());
    }
    println!("largest difference {worst:.3e} Pa of stresses up to {scale_:.3e} Pa");
    assert!(scale_ > 1e6, "no load");
    assert!(worst <= 1e-9 * scale_);
}
