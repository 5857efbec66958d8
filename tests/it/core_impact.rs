//! Binary impacts against closed-form solutions: Hertz normal impact of two spheres and of a
//! sphere on a wall, viscous damping calibrated to a restitution coefficient, and the oblique
//! impact of a sphere sliding on a frictional wall (Chung & Ooi 2011, tests 1, 2 and 4).
//!
//! Run with `cargo test --release --test it core_impact:: -- --nocapture` to see measured vs
//! expected values.

use crate::common::physics::*;
use dembreak::geometry::Wall;
use dembreak::math::*;
use dembreak::{IntegrationParameters, Material, World};

/// Time steps per (undamped) Hertz contact: the sampling error of the overlap peak and of the
/// interpolated contact times is then O(1e-6), far below the 1 % tolerance.
const STEPS_PER_CONTACT: f64 = 2000.0;

/// A fixed time step `dt`, or the automatic one (0.2 x Rayleigh step) when `auto` is set.
fn params(dt: f64, auto: bool) -> IntegrationParameters {
    IntegrationParameters {
        dt_fixed: (!auto).then_some(dt),
        ..IntegrationParameters::default()
    }
}

/// t_c / 2000, or the automatic step of the engine (0.2 x Rayleigh step of `r_min`).
fn step_size(mat: &Material, hz: &Hertz, r_min: f64, auto_dt: bool) -> f64 {
    if auto_dt {
        IntegrationParameters::default().dt_safety * mat.rayleigh_time_step(r_min)
    } else {
        hz.contact_time() / STEPS_PER_CONTACT
    }
}

/// Two spheres of radii `r1`, `r2` approaching along an oblique line at relative speed `v`
/// (centre-of-mass frame); returns the measured impact and Hertz's prediction. The time step
/// is t_c / 2000, or the automatic one if `auto_dt`.
fn sphere_sphere(mat: Material, r1: f64, r2: f64, v: f64, auto_dt: bool) -> (Impact, Hertz) {
    let (m1, m2) = (sphere_mass(mat.density, r1), sphere_mass(mat.density, r2));
    let hz = Hertz {
        e_star: e_star(&mat),
        r_star: r1 * r2 / (r1 + r2),
        m_star: m1 * m2 / (m1 + m2),
        v,
    };
    let dt = step_size(&mat, &hz, r1.min(r2), auto_dt);
    let mut w = World::new(mat, params(dt, auto_dt), vec![]).unwrap();
    let n = scale([1.0, 2.0, 2.0], 1.0 / 3.0);
    let gap = 20.0 * v * dt;
    let x1 = [1e-3, -2e-3, 3e-3];
    let x2 = axpy(x1, r1 + r2 + gap, n);
    w.add_particles(&[
        moving(x1, scale(n, v * m2 / (m1 + m2)), r1),
        moving(x2, scale(n, -v * m1 / (m1 + m2)), r2),
    ]);
    w.compute_forces().unwrap();
    let imp = measure_impact(
        &mut w,
        |w| {
            let p = &w.particles.position;
            r1 + r2 - norm(sub(p[1], p[0]))
        },
        |w| {
            let p = &w.particles;
            let d = sub(p.position[1], p.position[0]);
            dot(sub(p.velocity[0], p.velocity[1]), scale(d, 1.0 / norm(d)))
        },
        |_| {},
        100_000,
    );
    (imp, hz)
}

/// A sphere of radius `r` falling (no gravity) at speed `v` on the plane z = 0; time step as
/// in [`sphere_sphere`].
fn sphere_wall(mat: Material, r: f64, v: f64, auto_dt: bool) -> (Impact, Hertz) {
    // Wall convention of the engine: R* = R, m* = m, wall of the grain material.
    let hz = Hertz {
        e_star: e_star(&mat),
        r_star: r,
        m_star: sphere_mass(mat.density, r),
        v,
    };
    let walls = vec![Wall::plane([0.0; 3], [0.0, 0.0, 1.0])];
    let dt = step_size(&mat, &hz, r, auto_dt);
    let mut w = World::new(mat, params(dt, auto_dt), walls).unwrap();
    let gap = 20.0 * v * dt;
    w.add_particles(&[moving([2e-3, -1e-3, r + gap], [0.0, 0.0, -v], r)]);
    w.compute_forces().unwrap();
    let imp = measure_impact(
        &mut w,
        move |w| r - w.particles.position[0][2],
        |w| -w.particles.velocity[0][2],
        |_| {},
        100_000,
    );
    (imp, hz)
}

fn check_hertz(label: &str, imp: &Impact, hz: &Hertz) {
    let (dm, tc) = (hz.delta_max(), hz.contact_time());
    let (ed, et, ee) = (
        rel(imp.delta_max, dm),
        rel(imp.duration(), tc),
        imp.restitution() - 1.0,
    );
    println!(
        "{label}: delta_max {:.6e} m (Hertz {:.6e}, {:+.2e}), t_c {:.6e} s (Hertz {:.6e}, {:+.2e}), \
         e {:.8} ({} steps)",
        imp.delta_max,
        dm,
        ed,
        imp.duration(),
        tc,
        et,
        imp.restitution(),
        imp.steps
    );
    assert!(ed.abs() < 0.01, "{label}: delta_max off by {ed:+.3e}");
    assert!(et.abs() < 0.01, "{label}: contact time off by {et:+.3e}");
    assert!(
        ee.abs() < 1e-3,
        "{label}: restitution {} != 1",
        imp.restitution()
    );
}

#[test]
fn sphere_sphere_normal_impact_matches_hertz() {
    let cases = [
        ("silica R=1mm v=1 m/s", silica(0.0, None), 1e-3, 1e-3, 1.0),
        (
            "silica R=1mm v=10 m/s mu=0.5",
            silica(0.5, None),
            1e-3,
            1e-3,
            10.0,
        ),
        (
            "silica R=1mm+0.5mm v=2 m/s",
            silica(0.0, None),
            1e-3,
            0.5e-3,
            2.0,
        ),
        ("soft R=5mm v=0.5 m/s", soft(0.0, None), 5e-3, 5e-3, 0.5),
    ];
    for (label, mat, r1, r2, v) in cases {
        let (imp, hz) = sphere_sphere(mat, r1, r2, v, false);
        check_hertz(&format!("sphere-sphere {label}"), &imp, &hz);
    }
}

#[test]
fn sphere_wall_normal_impact_matches_hertz() {
    let cases = [
        ("silica R=1mm v=1 m/s", silica(0.0, None), 1e-3, 1.0),
        (
            "silica R=1mm v=10 m/s mu=0.5",
            silica(0.5, None),
            1e-3,
            10.0,
        ),
        ("soft R=5mm v=0.5 m/s", soft(0.0, None), 5e-3, 0.5),
    ];
    for (label, mat, r, v) in cases {
        let (imp, hz) = sphere_wall(mat, r, v, false);
        check_hertz(&format!("sphere-wall {label}"), &imp, &hz);
    }
}

#[test]
fn viscous_damping_gives_requested_restitution() {
    for e in [0.5, 0.9] {
        for (name, mat, r, v) in [
            ("silica R=1mm v=1 m/s", silica(0.0, Some(e)), 1e-3, 1.0),
            ("soft R=5mm v=0.2 m/s", soft(0.0, Some(e)), 5e-3, 0.2),
        ] {
            let (a, _) = sphere_sphere(mat.clone(), r, r, v, false);
            let (b, _) = sphere_wall(mat, r, v, false);
            for (kind, imp) in [("sphere-sphere", a), ("sphere-wall", b)] {
                let err = rel(imp.restitution(), e);
                println!(
                    "{kind} {name}: requested e = {e}, measured {:.6} ({err:+.2e})",
                    imp.restitution()
                );
                assert!(err.abs() < 0.02, "{kind} {name}: e = {}", imp.restitution());
            }
        }
    }
}

/// The calibration also holds at the automatic time step of the scenes (0.2 x Rayleigh
/// step, 2.1e-7 s for R = 1 mm silica: 17 to 70 steps per contact from 10 to 0.1 m/s).
#[test]
fn viscous_damping_restitution_at_automatic_time_step() {
    for e in [0.5, 0.9] {
        for v in [0.1, 1.0, 10.0] {
            let mat = silica(0.5, Some(e));
            let (a, _) = sphere_sphere(mat.clone(), 1e-3, 1e-3, v, true);
            let (b, _) = sphere_wall(mat, 1e-3, v, true);
            for (kind, imp) in [("sphere-sphere", a), ("sphere-wall", b)] {
                let err = rel(imp.restitution(), e);
                println!(
                    "automatic dt, {kind} silica v={v} m/s: requested e = {e}, measured {:.5} ({err:+.2e}, {} steps in all)",
                    imp.restitution(),
                    imp.steps
                );
                assert!(err.abs() < 0.02, "{kind} v={v}: e = {}", imp.restitution());
            }
        }
    }
}

/// Oblique impact on a frictional plane in the gross-sliding regime.
///
/// Rigid-body impulse theory: the normal impulse is J_n = m (1 + e) v_n and, sliding
/// throughout the contact, the friction impulse is J_t = mu J_n. Hence
///   v_t' = v_t - mu (1 + e) v_n,
///   omega' = R J_t / I = 5 mu (1 + e) v_n / (2 R)   (solid sphere, I = (2/5) m R^2).
/// The contact point keeps slipping while v_t - (7/2) mu (1 + e) v_n > 0, i.e.
/// tan(theta) > 7 mu for e = 1 (theta from the normal): 2.1 for mu = 0.3, theta > 64.5 deg.
#[test]
fn oblique_frictional_wall_impact_slides_as_rigid_body() {
    let mu = 0.3;
    let r = 1e-3;
    let speed = 2.0;
    let mat = silica(mu, None);
    for theta_deg in [70.0f64, 75.0, 80.0, 85.0] {
        let th = theta_deg.to_radians();
        let (vt, vn) = (speed * th.sin(), speed * th.cos());
        assert!(th.tan() > 7.0 * mu * 1.1, "not in the sliding regime");
        let hz = Hertz {
            e_star: e_star(&mat),
            r_star: r,
            m_star: sphere_mass(mat.density, r),
            v: vn,
        };
        let dt = hz.contact_time() / STEPS_PER_CONTACT;
        let walls = vec![Wall::plane([0.0; 3], [0.0, 0.0, 1.0]).with_friction(mu)];
        let mut w = World::new(mat.clone(), params(dt, false), walls).unwrap();
        w.add_particles(&[moving([0.0, 0.0, r + 20.0 * vn * dt], [vt, 0.0, -vn], r)]);
        w.compute_forces().unwrap();
        let mut worst_ratio = 0.0f64;
        let mut contact_steps = 0;
        let imp = measure_impact(
            &mut w,
            move |w| r - w.particles.position[0][2],
            |w| -w.particles.velocity[0][2],
            |w| {
                let wall = &w.walls[0];
                if wall.n_contacts == 0 {
                    return;
                }
                // Force of the sphere on the wall, split along the wall normal (z).
                let f = wall.force;
                let fnorm = f[2].abs();
                let ft = (f[0] * f[0] + f[1] * f[1]).sqrt();
                assert!(
                    ft <= mu * fnorm * (1.0 + 1e-9),
                    "Coulomb cap exceeded at step {}: |Ft| = {ft:e} > mu Fn = {:e}",
                    w.steps,
                    mu * fnorm
                );
                worst_ratio = worst_ratio.max(ft / (mu * fnorm));
                contact_steps += 1;
            },
            100_000,
        );
        let e = imp.restitution();
        let vt_exp = vt - mu * (1.0 + 1.0) * vn;
        let om_exp = 5.0 * mu * (1.0 + 1.0) * vn / (2.0 * r);
        let vt_out = w.particles.velocity[0][0];
        let om_out = w.particles.omega[0][1];
        let (evt, eom) = (rel(vt_out, vt_exp), rel(om_out, om_exp));
        println!(
            "oblique theta={theta_deg} deg: e_n {e:.8}, v_t' {vt_out:.6} m/s (rigid {vt_exp:.6}, {evt:+.2e}), \
             omega' {om_out:.3} rad/s (rigid {om_exp:.3}, {eom:+.2e}), max |Ft|/(mu Fn) {worst_ratio:.12} \
             over {contact_steps} contact steps"
        );
        assert!((e - 1.0).abs() < 1e-3, "normal restitution {e}");
        assert!(
            evt.abs() < 0.02,
            "tangential rebound velocity off by {evt:+.3e}"
        );
        assert!(eom.abs() < 0.02, "rebound spin off by {eom:+.3e}");
        // Off-plane components stay zero.
        let p = &w.particles;
        assert!(
            p.velocity[0][1].abs() < 1e-12
                && p.omega[0][0].abs() < 1e-9
                && p.omega[0][2].abs() < 1e-9
        );
        // Sliding from the first step (|Ft| reaches the cap), as theory says.
        assert!(worst_ratio > 1.0 - 1e-9, "never slid: {worst_ratio}");
    }
}
