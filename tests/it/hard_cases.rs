//! Numerical stability on hard cases (issue 7): a 32:1 size-ratio packing under 2 MPa, the
//! stiffest servo the configuration allows, hundreds of breakages in one check, forced NaN and
//! escapes at the stage level, and 10^6 steps under constant load.
//!
//! Material: the paper's silica (G = 28 GPa, nu = 0.25, rho = 2650 kg/m3, friction 0.5).
//! Run with `cargo test --test it hard_cases:: -- --nocapture` to see the measured values.

use dembreak::breakage::sibling_overlap;
use dembreak::dynamics::particles::NewParticle;
use dembreak::geometry::Wall;
use dembreak::math::*;
use dembreak::oedometer::sample::{platen_gap, WALL_CYLINDER, WALL_TOP};
use dembreak::oedometer::{SceneConfig, Simulation, StageRecord, StopReason};
use dembreak::{IntegrationParameters, Material, StepError, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::sync::OnceLock;

/// The silica of the paper: G = 28 GPa, nu = 0.25, rho = 2650 kg/m3, grain friction 0.5.
fn silica() -> Material {
    Material {
        shear_modulus: 28.0e9,
        poisson_ratio: 0.25,
        density: 2650.0,
        friction: 0.5,
        restitution: None,
    }
}

/// Random sequential insertion of `classes` (radius, count), largest first, in a cylinder of
/// radius `rc` between z = 0 and `h`.
fn insert(
    rng: &mut ChaCha8Rng,
    classes: &[(f64, usize)],
    existing: &[(Vec3, f64)],
    rc: f64,
    h: f64,
) -> Vec<NewParticle> {
    let mut out: Vec<NewParticle> = Vec::new();
    for &(r, n) in classes {
        let mut placed = 0;
        let mut tries = 0;
        while placed < n {
            tries += 1;
            assert!(tries < 10_000_000, "no room");
            let lim = rc - r;
            let x = [
                rng.gen_range(-lim..lim),
                rng.gen_range(-lim..lim),
                rng.gen_range(r..h - r),
            ];
            if x[0] * x[0] + x[1] * x[1] > lim * lim
                || out.iter().any(|p| norm(sub(p.position, x)) < p.radius + r)
                || existing.iter().any(|&(q, rq)| norm(sub(q, x)) < rq + r)
            {
                continue;
            }
            out.push(NewParticle::at_rest(x, r));
            placed += 1;
        }
    }
    out
}

/// `a / |a|`.
fn unit(a: Vec3) -> Vec3 {
    scale(a, 1.0 / norm(a))
}

/// Cylinder radius of the 32:1 packing, m.
const RC32: f64 = 1.5e-3;

/// Oedometer walls: bottom z = 0 (wall 0), top platen at `h` (wall 1), cylinder (wall 2).
fn oedometer(rc: f64, h: f64) -> Vec<Wall> {
    vec![
        Wall::plane([0.0; 3], [0.0, 0.0, 1.0]),
        Wall::plane([0.0, 0.0, h], [0.0, 0.0, -1.0]),
        Wall::cylinder(0.0, 0.0, rc),
    ]
}

/// The Simulation's servo law on the top platen: v = gain (target - sigma) A / (k dt), capped.
fn servo(w: &mut World, target: f64, area: f64, gain: f64, vmax: f64) -> f64 {
    let top = &w.walls[1];
    let sigma = top.force[2] / area;
    let v = if top.stiffness > 0.0 {
        (gain * (target - sigma) * area / (top.stiffness * w.dt)).clamp(-vmax, vmax)
    } else {
        vmax
    };
    w.walls[1].velocity = [0.0, 0.0, -v];
    v
}

/// Over the fines (radius `r_f`): the largest overlap / r_f of their contacts with grains and
/// walls, the largest normal force on one of their contacts (N), and how many fines carry load
/// (touch something).
fn fine_overlaps(w: &World, r_f: f64) -> (f64, f64, usize) {
    let p = &w.particles;
    let is_fine = |k: usize| p.radius[k] < 1.5 * r_f;
    let mut worst = 0.0f64;
    let mut fmax = 0.0f64;
    let mut touching = vec![false; p.len()];
    for k in 0..w.pairs.len() {
        let o = &w.pairs.out[k];
        let (i, j) = (w.pairs.i(k), w.pairs.j(k));
        if o.overlap > 0.0 && (is_fine(i) || is_fine(j)) {
            worst = worst.max(o.overlap / r_f);
            fmax = fmax.max(o.normal_force);
            touching[i] = true;
            touching[j] = true;
        }
    }
    for k in (0..p.len()).filter(|&k| is_fine(k)) {
        for wall in &w.walls {
            if let Some(c) = wall.contact(p.position[k], p.radius[k]) {
                worst = worst.max(c.overlap / r_f);
                touching[k] = true;
            }
        }
    }
    let loaded = (0..p.len()).filter(|&k| is_fine(k) && touching[k]).count();
    (worst, fmax, loaded)
}

/// A 32:1 packing under 2 MPa: a skeleton of 24 grains of 1 mm and 40 of 0.25 mm pressed to
/// 50 kPa (frictionless) in a 3 mm cylinder, then 164 fines of 31.25 um (64 wedged into the
/// skeleton's contacts, 100 in the voids), friction 0.5, local damping 0.7, density scaling
/// 100, and the Simulation's servo law (gain 0.2, at most 1 m/s) to 2 MPa for 60 000 steps.
///
/// Asserted: the automatic step equals 0.2 x the Rayleigh step of the smallest grain
/// (computed here from the formula, before and after the fines arrive); every 200 steps all
/// states finite and every centre inside the cylinder and between the platens; the energy
/// bound kinetic + elastic <= initial + platen work; at the end the stress within 1 % of the
/// target, the kinetic energy below 10 % of its peak and 1 % of the elastic energy; fines
/// loaded, none overlapping more than the Hertz overlap of a fine under the largest platen
/// contact force (itself < r_f), and no grain moving more than 5 % of r_min per step.
#[test]
fn size_ratio_32_packing_under_mpa_load_is_stable() {
    let t0 = std::time::Instant::now();
    let r_max: f64 = 0.5e-3;
    let r_min = r_max / 32.0;
    let rc = RC32;
    let area = std::f64::consts::PI * rc * rc;
    let skeleton = [(r_max, 24), (r_max / 4.0, 40)];
    let vs: f64 = skeleton
        .iter()
        .map(|&(r, n)| n as f64 * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let h0 = vs / (0.25 * area);
    let mut rng = ChaCha8Rng::seed_from_u64(32);
    let ps = insert(&mut rng, &skeleton, &[], rc, h0);
    let ds = 100.0;
    let params = IntegrationParameters {
        density_scale: ds,
        local_damping: 0.7,
        ..IntegrationParameters::default()
    };
    let mut w = World::new(
        Material {
            friction: 0.0,
            ..silica()
        },
        params,
        oedometer(rc, h0),
    )
    .unwrap();
    w.add_particles(&ps);
    w.compute_forces().unwrap();
    // 1. The skeleton alone, frictionless, pressed at 1 m/s until jammed (platen and bottom
    //    stress above 20 kPa, unbalanced-force ratio below 0.05), then 10 000 steps of the
    //    servo at 50 kPa (it lets the jam overshoot back).
    loop {
        w.walls[1].velocity = [0.0, 0.0, -1.0];
        w.run(10).unwrap();
        let top = w.walls[1].force[2] / area;
        let bottom = -w.walls[0].force[2] / area;
        if top.min(bottom) > 20e3 && w.unbalanced_force_ratio() < 0.05 {
            break;
        }
        assert!(w.steps < 100_000, "skeleton does not jam");
    }
    w.run_with(10_000, |w| {
        servo(w, 50e3, area, 0.2, 1.0);
    })
    .unwrap();
    let h1 = -w.walls[1].offset();
    let dt_skeleton = w.dt;
    let skeleton_n = w.particles.len();
    println!(
        "skeleton: {} steps, h {h1:.4e}, phi {:.3}, {:?}",
        w.steps,
        vs / (area * h1),
        t0.elapsed()
    );
    // 2. Fines wedged into the skeleton's contacts, where they are squeezed as the load
    //    grows: beside every grain-grain contact (centres x_i, x_j, radii R_i, R_j, normal n),
    //    at the lateral distance s from the contact where the gap between the spheres equals
    //    the fine's diameter, gap(s) ~ s^2 (1/R_i + 1/R_j) / 2 = 2 r_f, so s = sqrt(4 r_f /
    //    (1/R_i + 1/R_j)) (2 % more, so that they start without overlap), at 4 azimuths; the
    //    same against the platens (1/R_j = 0). Then 100 fines at random in the voids.
    let mut sites: Vec<Vec3> = Vec::new();
    let p = &w.particles;
    let mut contacts: Vec<(Vec3, Vec3, f64)> = Vec::new(); // (contact point, normal, curvature sum)
    for k in 0..w.pairs.len() {
        if w.pairs.out[k].overlap > 0.0 {
            let (i, j) = (w.pairs.i(k), w.pairs.j(k));
            let n = unit(sub(p.position[j], p.position[i]));
            let c = axpy(p.position[i], p.radius[i], n);
            contacts.push((c, n, 1.0 / p.radius[i] + 1.0 / p.radius[j]));
        }
    }
    for i in 0..p.len() {
        for (wi, zn) in [(0usize, -1.0f64), (1, 1.0)] {
            if w.walls[wi].contact(p.position[i], p.radius[i]).is_some() {
                let n = [0.0, 0.0, zn];
                contacts.push((axpy(p.position[i], p.radius[i], n), n, 1.0 / p.radius[i]));
            }
        }
    }
    for &(c, n, kappa) in &contacts {
        let s = 1.02 * (4.0 * r_min / kappa).sqrt();
        // Two unit vectors normal to n.
        let a = unit(cross(
            n,
            if n[0].abs() < 0.9 {
                [1.0, 0.0, 0.0]
            } else {
                [0.0, 1.0, 0.0]
            },
        ));
        let b = cross(n, a);
        let phi0 = rng.gen_range(0.0..std::f64::consts::TAU);
        for q in 0..4 {
            let phi = phi0 + q as f64 * std::f64::consts::FRAC_PI_2;
            sites.push(add(
                c,
                add(scale(a, s * phi.cos()), scale(b, s * phi.sin())),
            ));
        }
    }
    let mut fines: Vec<NewParticle> = Vec::new();
    for x in sites {
        let free = (0..p.len()).all(|k| norm(sub(p.position[k], x)) >= p.radius[k] + r_min)
            && fines
                .iter()
                .all(|f| norm(sub(f.position, x)) >= 2.0 * r_min)
            && w.walls.iter().all(|wall| wall.distance(x) >= r_min);
        if free {
            fines.push(NewParticle::at_rest(x, r_min));
        }
    }
    let wedged = fines.len();
    let mut existing: Vec<(Vec3, f64)> =
        (0..p.len()).map(|k| (p.position[k], p.radius[k])).collect();
    existing.extend(fines.iter().map(|f| (f.position, f.radius)));
    fines.extend(insert(&mut rng, &[(r_min, 100)], &existing, rc, h1));
    w.add_particles(&fines);
    w.sort_spatially();
    w.set_material(silica()).unwrap();
    w.compute_forces().unwrap();
    let n = w.particles.len();
    // The automatic step, independently: 0.2 x Rayleigh step of the smallest grain (a fine),
    // T_R = pi r sqrt(rho / G) / (0.1631 nu + 0.8766), with the scaled density (x sqrt(100)).
    let m = silica();
    let rayleigh = |r: f64| {
        std::f64::consts::PI * r * (m.density * ds / m.shear_modulus).sqrt()
            / (0.1631 * m.poisson_ratio + 0.8766)
    };
    let r_smallest = w
        .particles
        .radius
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    assert_eq!(r_smallest, r_min);
    let dt = 0.2 * rayleigh(r_min);
    println!(
        "{n} grains ({wedged} fines wedged at {} contacts, {} fines in all), r_max / r_min = {}, \
         dt = {:.4e} s (expected {dt:.4e} s; {:.4e} s before the fines)",
        contacts.len(),
        n - skeleton_n,
        r_max / r_min,
        w.dt,
        dt_skeleton
    );
    assert!((w.dt / dt - 1.0).abs() < 1e-12, "dt {} vs {dt}", w.dt);
    assert!((dt_skeleton / (0.2 * rayleigh(r_max / 4.0)) - 1.0).abs() < 1e-12);
    assert!(wedged >= 30, "only {wedged} fines wedged");

    // 3. Servo (the Simulation's law, gain 0.2, at most 1 m/s) to 2 MPa, friction 0.5, local
    //    damping 0.7, 60 000 steps; checked every 200 steps.
    let target = 2.0e6;
    let e0 = w.particles.kinetic_energy_integrated() + w.elastic_energy();
    let mut work = 0.0f64;
    let mut prev: Option<(f64, f64)> = None; // platen force and velocity of the last step
    let (mut ke_peak, mut ke_late, mut worst, mut fine_f, mut loaded, mut speed_max) =
        (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0usize, 0.0f64);
    let mut energy_margin = f64::INFINITY;
    let n_chunks = 300;
    for chunk in 0..n_chunks {
        w.run_with(200, |w| {
            // Work of the platen on the grains over the step just taken, trapezoidal in the
            // force: -(F_before + F_after)/2 . v dt (the grains push the platen up, +z).
            let f = w.walls[1].force[2];
            if let Some((f0, v0)) = prev {
                work -= 0.5 * (f0 + f) * v0 * w.dt;
            }
            let v = servo(w, target, area, 0.2, 1.0);
            prev = Some((f, -v));
        })
        .unwrap_or_else(|e| panic!("chunk {chunk}: {e}"));
        let p = &w.particles;
        let top = -w.walls[1].offset();
        for k in 0..n {
            let x = p.position[k];
            assert!(
                is_finite(x) && is_finite(p.velocity[k]) && is_finite(p.omega[k]),
                "particle {} not finite",
                p.id[k]
            );
            assert!(
                (x[0] * x[0] + x[1] * x[1]).sqrt() < rc && x[2] > 0.0 && x[2] < top,
                "particle {} outside at {x:?}",
                p.id[k]
            );
            speed_max = speed_max.max(norm(p.velocity[k]));
        }
        let ke = p.kinetic_energy_integrated();
        let el = w.elastic_energy();
        // Energy: the platen is the only source; friction, local damping are sinks.
        energy_margin = energy_margin.min(e0 + work - (ke + el));
        let (wf, ff, nl) = fine_overlaps(&w, r_min);
        worst = worst.max(wf);
        fine_f = fine_f.max(ff);
        loaded = loaded.max(nl);
        ke_peak = ke_peak.max(ke);
        if chunk >= n_chunks - 10 {
            ke_late = ke_late.max(ke);
        }
    }
    let sigma = w.walls[1].force[2] / area;
    let el = w.elastic_energy();
    // Largest platen contact force, Hertz: F = (4/3) E* sqrt(R) delta^(3/2).
    let e_star = m.young_modulus() / (2.0 * (1.0 - m.poisson_ratio.powi(2)));
    let hertz_f = |r_eff: f64, d: f64| 4.0 / 3.0 * e_star * r_eff.sqrt() * d.powf(1.5);
    let f_platen = (0..n)
        .filter_map(|k| {
            let r = w.particles.radius[k];
            w.walls[1]
                .contact(w.particles.position[k], r)
                .map(|c| hertz_f(r, c.overlap))
        })
        .fold(0.0, f64::max);
    // Overlap of a fine on a large grain (R* = r_f R / (r_f + R)) carrying that force.
    let r_star = r_min * r_max / (r_min + r_max);
    let delta_bound = (3.0 * f_platen / (4.0 * e_star * r_star.sqrt())).powf(2.0 / 3.0);
    println!(
        "after {} steps ({:?}): sigma = {sigma:.4e} Pa, KE peak {ke_peak:.3e} J, late {ke_late:.3e} J, \
         elastic {el:.3e} J, platen work {work:.3e} J, smallest energy margin {energy_margin:.3e} J; \
         fines: {loaded} loaded, largest overlap {worst:.4} r_f, largest force {fine_f:.3} N; \
         largest platen contact force {f_platen:.3} N (a fine under it: {:.4} r_f); \
         max speed x dt = {:.3e} r_min",
        w.steps,
        t0.elapsed(),
        delta_bound / r_min,
        speed_max * w.dt / r_min
    );
    // The platen holds the target within the Simulation's default tolerance (1 %).
    assert!((sigma / target - 1.0).abs() < 0.01, "sigma = {sigma}");
    // Energy bound, every 200 steps: kinetic + elastic <= initial + platen work (friction
    // and local damping only dissipate; the trapezoidal work and the O(dt^2) Verlet error are
    // far below the dissipated margin).
    assert!(
        energy_margin > 0.0,
        "energy created: margin {energy_margin}"
    );
    // Decay: quasi-static at the end, kinetic energy a small fraction of its peak and of
    // the stored elastic energy.
    assert!(ke_late < 0.1 * ke_peak, "KE {ke_late} vs peak {ke_peak}");
    assert!(ke_late < 1e-2 * el, "KE {ke_late} vs elastic {el}");
    // The fines carry load, and none is squeezed more than a fine would be under the
    // strongest force chain reaching the platen (every chain ends on a platen; the
    // contact force of a fine is at most that of the chain it sits in). That bound itself is
    // below r_f: the fine's centre stays outside the large grain (it would enter it at
    // overlap r_f, and pass through at 2 r_f).
    assert!(loaded >= 10, "only {loaded} fines touch anything");
    assert!(
        worst <= delta_bound / r_min,
        "fine overlap {worst} r_f > bound"
    );
    assert!(delta_bound < r_min, "bound {delta_bound}");
    // No tunnelling: no grain moves more than 5 % of the smallest radius per step.
    assert!(speed_max * w.dt < 0.05 * r_min);
}

/// A small sample: `n` grains of 2 mm in a cylinder of `diameter` (m), density scaling 100
/// (time step x10); breakage off.
fn small_config(n: usize, diameter: f64) -> SceneConfig {
    let mut c = SceneConfig::default();
    c.sample.n_particles = n;
    c.sample.cylinder_diameter = diameter;
    c.sample.prep_platen_speed = 2.0;
    c.numerics.density_scale = 100.0;
    c.breakage.enabled = false;
    c.breakage.separation_steps = 400;
    c.breakage.release.steps = 200;
    c
}

/// Runs exactly `n` servo steps at the current target through `run_stage` (one equilibrium
/// check of `n` steps that never passes: unbalanced-force tolerance 0), and returns the record.
fn hold(sim: &mut Simulation, n: u64) -> StageRecord {
    let l = &mut sim.config.loading;
    l.check_interval = n;
    l.max_equilibrium_steps = n;
    l.unbalanced_force_tolerance = 0.0;
    sim.target -= l.stress_increment;
    sim.run_stage().expect("no failure").clone()
}

/// The 150-grain sample (12 mm cylinder) loaded to 1 MPa with the default servo, prepared
/// once and cloned by the tests that start from it.
fn loaded_small() -> Simulation {
    static SIM: OnceLock<Simulation> = OnceLock::new();
    SIM.get_or_init(|| {
        let mut c = small_config(150, 0.012);
        c.loading.stress_increment = 1.0e6;
        c.stop.max_stress = 100e6;
        let mut sim = Simulation::new(c).unwrap();
        let r = sim.run_stage().expect("no failure").clone();
        assert!((r.sigma_v / r.target - 1.0).abs() <= sim.config.loading.stress_tolerance);
        sim
    })
    .clone()
}

/// Relative stress errors sigma / target - 1 on the top platen after each of `n` steps.
fn stress_trace(sim: &mut Simulation, n: usize) -> Vec<f64> {
    let target = sim.target;
    (0..n)
        .map(|_| hold(sim, 1).sigma_v / target - 1.0)
        .collect()
}

/// Number of sign reversals of `s` beyond the dead band +-`band`: a reversal is counted when
/// `s` goes above `band` after having been below `-band`, or the other way round.
fn reversals(s: &[f64], band: f64) -> usize {
    let mut last = 0i32;
    let mut n = 0;
    for &x in s {
        let side = if x > band {
            1
        } else if x < -band {
            -1
        } else {
            0
        };
        if side != 0 {
            if last != 0 && side != last {
                n += 1;
            }
            last = side;
        }
    }
    n
}

/// The servo of the top platen made as stiff as the configuration allows: gain 1 (a full
/// Newton step on the stiffness of the platen's contacts every step) and a speed cap of
/// 10 m/s (100 x the default), at a jump of the target from 1 to 2 MPa.
///
/// What the code guarantees: the gain is validated to (0, 1], so the step would remove the
/// whole stress error if only the platen contacts deformed and the contacts were linear.
/// Hertz contacts stiffen (F ~ delta^(3/2)), so a Newton step on their tangent stiffness
/// overshoots: for one contact at stress ratio rho = 2, the platen advances
/// Delta = gain (rho - 1) delta / 1.5 and the force becomes (1 + gain (rho - 1) / 1.5)^(3/2)
/// = 2.15 times the old one, a 7.6 % overshoot of the new target; contacts that just touch
/// (little stiffness, all of the displacement) add to it, so twice that, 15 %, is the bound.
/// The grains behind the platen then take up the displacement and the stress falls back:
/// at most one overshoot and one undershoot beyond a dead band of 0.1 x tolerance, then a
/// decay (no limit cycle) to well inside the tolerance. The same measure applied to a gain
/// of 2.5 (beyond the validated range: the loop gain |1 - g| > 1 is unstable) must find a
/// sustained oscillation, which shows that the measure detects one.
#[test]
fn stiff_servo_overshoot_is_bounded_and_decays() {
    let tol = SceneConfig::default().loading.stress_tolerance;
    let band = 0.1 * tol;
    let base = loaded_small();
    let run = |gain: f64, vmax: f64, steps: usize| {
        let mut sim = base.clone();
        sim.config.loading.servo_gain = gain;
        sim.config.loading.max_platen_speed = vmax;
        sim.target += sim.config.loading.stress_increment;
        stress_trace(&mut sim, steps)
    };
    let summary = |label: &str, s: &[f64]| {
        let over = s.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let h = s.len() / 2;
        let amp = |w: &[f64]| w.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let entered = s.iter().position(|x| x.abs() <= tol).map(|i| i + 1);
        println!(
            "{label}: overshoot {over:+.3e}, first within tolerance after {entered:?} steps, \
             {} reversals beyond +-{band:.0e}, largest |error| {:.3e} (first half) {:.3e} (second half)",
            reversals(s, band),
            amp(&s[..h]),
            amp(&s[h..])
        );
        (over, reversals(s, band), amp(&s[h..]))
    };
    let stiff = run(1.0, 10.0, 3000);
    let (over, rev, late) = summary("gain 1, cap 10 m/s", &stiff);
    assert!(over < 0.15, "overshoot {over}");
    assert!(rev <= 2, "{rev} reversals: oscillation");
    assert!(late < band, "error {late} in the second half");
    // The default servo (gain 0.2, cap 0.1 m/s) approaches from below without overshoot.
    let soft = run(0.2, 0.1, 3000);
    let (over, rev, late) = summary("gain 0.2, cap 0.1 m/s", &soft);
    assert!(over < band && rev == 0 && late < tol);
    // Beyond the validated gain the same measure sees the oscillation.
    let wild = run(2.5, 10.0, 1000);
    let (_, rev, late) = summary("gain 2.5 (not allowed by validation)", &wild);
    assert!(rev >= 10 || late > tol, "gain 2.5 should oscillate");
    let mut c = SceneConfig::default();
    c.loading.servo_gain = 2.5;
    assert!(c.validate().is_err());
}

/// Slot of the grain with id `id`.
fn slot_of(sim: &Simulation, id: u64) -> usize {
    sim.world
        .particles
        .id
        .iter()
        .position(|&i| i == id)
        .unwrap()
}

/// Ids of the grains listed as neighbours of slot `k` (pairs of the neighbour list).
fn listed_partners(w: &World, k: usize) -> Vec<u64> {
    (0..w.pairs.len())
        .filter_map(|q| {
            let (i, j) = (w.pairs.i(q), w.pairs.j(q));
            (i == k).then_some(j).or((j == k).then_some(i))
        })
        .map(|s| w.particles.id[s])
        .collect()
}

/// Runs one stage of `sim` that must fail at the very next step; returns the failure message
/// after checking that nothing was recorded, that the run is stopped, and that the error
/// is `expected(step)` with `step` the first step after the corruption.
fn expect_failure(
    label: &str,
    mut sim: Simulation,
    expected: impl Fn(u64) -> Vec<StepError>,
) -> Simulation {
    let steps_before = sim.world.steps;
    let stages_before = sim.series.len();
    assert!(sim.run_stage().is_none(), "{label}: the stage did not fail");
    let msg = match &sim.stop {
        Some(StopReason::Failed(m)) => m.clone(),
        other => panic!("{label}: stop reason {other:?}"),
    };
    println!(
        "{label}: stop reason \"{}\": {msg}",
        sim.stop.as_ref().unwrap().name()
    );
    assert!(sim.is_done());
    assert_eq!(
        sim.series.len(),
        stages_before,
        "{label}: a failed stage was recorded"
    );
    assert_eq!(
        sim.world.steps,
        steps_before + 1,
        "{label}: not stopped at once"
    );
    let allowed: Vec<String> = expected(steps_before + 1)
        .iter()
        .map(|e| e.to_string())
        .collect();
    assert!(
        allowed
            .iter()
            .any(|a| *a == msg || msg.starts_with(&format!("{a} ("))),
        "{label}: {msg} not among {allowed:?}"
    );
    sim
}

/// Failures during a loading stage, as a user sees them: a grain given a NaN velocity, two
/// grains put on the same centre (their normal is 0/0), a grain shot up through the platen
/// and one shot through the cylinder at 10 km/s (21 mm per step, more than the sample's
/// size). Each must stop the stage at the first step after the corruption with
/// [`StopReason::Failed`] carrying the [`StepError`] message (particle id, step, cause or
/// wall); the other grains stay finite (for a NaN only the corrupted grain and the grains
/// listed with it may be touched: a NaN spreads along contacts within the step), and the
/// failing stage is not recorded.
#[test]
fn forced_nan_and_escape_stop_the_stage_with_particle_step_and_cause() {
    let base = loaded_small();
    let p = &base.world.particles;
    let n = p.len();
    // The grain with the most contacts (in the core of the packing) and one of its partners.
    let touching = |k: usize| {
        (0..base.world.pairs.len())
            .filter(|&q| {
                base.world.pairs.out[q].overlap > 0.0
                    && (base.world.pairs.i(q) == k || base.world.pairs.j(q) == k)
            })
            .count()
    };
    let core = (0..n).max_by_key(|&k| touching(k)).unwrap();
    let core_id = p.id[core];
    let nan_allowed = |sim: &Simulation, ids: &[u64]| {
        let mut ok: Vec<u64> = ids.to_vec();
        for &id in ids {
            ok.extend(listed_partners(&sim.world, slot_of(sim, id)));
        }
        ok
    };

    // NaN velocity.
    let mut sim = base.clone();
    sim.world.particles.velocity[core][0] = f64::NAN;
    let ok = nan_allowed(&sim, &[core_id]);
    // The corrupted grain itself is named, not one of the neighbours it made non-finite.
    let sim = expect_failure("NaN velocity", sim, |step| {
        vec![StepError::NonFinite {
            id: core_id,
            step,
            what: "position, velocity or spin",
        }]
    });
    let wp = &sim.world.particles;
    let bad: Vec<u64> = (0..n)
        .filter(|&k| !(is_finite(wp.position[k]) && is_finite(wp.velocity[k])))
        .map(|k| wp.id[k])
        .collect();
    println!(
        "  non-finite grains: {bad:?} (corrupted {core_id}, listed with it {:?})",
        &ok[1..]
    );
    assert!(bad.contains(&core_id) && bad.iter().all(|id| ok.contains(id)));

    // NaN spin (frictional contacts carry it to the neighbours' tangential forces).
    let mut sim = base.clone();
    sim.world.particles.omega[core][2] = f64::NAN;
    expect_failure("NaN spin", sim, |step| {
        vec![StepError::NonFinite {
            id: core_id,
            step,
            what: "position, velocity or spin",
        }]
    });

    // Two centres made to coincide.
    let mut sim = base.clone();
    let partner = listed_partners(&sim.world, core)[0];
    let ps = slot_of(&sim, partner);
    // Same centre, velocity and force: the drift keeps them coincident, and the normal of the
    // pair is 0/0 (placed merely close, they are pushed apart by a finite Hertz force: a stage
    // survives an overlap of 2 r).
    let wp = &mut sim.world.particles;
    wp.position[ps] = wp.position[core];
    wp.velocity[ps] = wp.velocity[core];
    wp.force[ps] = wp.force[core];
    wp.mass[ps] = wp.mass[core];
    wp.inv_mass[ps] = wp.inv_mass[core];
    let ok = [core_id, partner];
    let sim = expect_failure("coincident centres", sim, |step| {
        [core_id, partner]
            .map(|id| StepError::NonFinite {
                id,
                step,
                what: "force or torque",
            })
            .to_vec()
    });
    let wp = &sim.world.particles;
    assert!((0..n).all(|k| ok.contains(&wp.id[k]) || is_finite(wp.velocity[k])));

    // Escapes: the highest grain shot up through the platen, the outermost one through the
    // cylinder, at 10 km/s.
    for (label, wall, pick, dir) in [
        ("shot through the platen", WALL_TOP, 2usize, None),
        ("shot through the cylinder", WALL_CYLINDER, 0, Some(())),
    ] {
        let mut sim = base.clone();
        let wp = &sim.world.particles;
        let key = |k: usize| {
            let x = wp.position[k];
            if pick == 2 {
                x[2]
            } else {
                x[0].hypot(x[1])
            }
        };
        let k = (0..n).max_by(|&a, &b| key(a).total_cmp(&key(b))).unwrap();
        let x = wp.position[k];
        let v = if dir.is_some() {
            scale([x[0], x[1], 0.0], 1e4 / x[0].hypot(x[1]))
        } else {
            [0.0, 0.0, 1e4]
        };
        let id = wp.id[k];
        sim.world.particles.velocity[k] = v;
        let sim = expect_failure(label, sim, |step| {
            vec![StepError::Escaped { id, step, wall }]
        });
        let wp = &sim.world.particles;
        assert!((0..n).all(|q| is_finite(wp.position[q]) && is_finite(wp.velocity[q])));
    }
}

/// Hundreds of breakages in one check: 300 weak grains (Weibull F/d^2 strength 0.2 MPa, 200
/// times below the paper's) at a target of 0.5 MPa, fragments unbreakable (generation limit
/// 1), and the stage cut after its first breakage event (`stop.max_particles` = 300), so the
/// stage's count is exactly the count of one check. A probe (the same simulation with the
/// strengths hidden, so that its stage stops at the same equilibrium without breaking) gives
/// the state just before the breakage and the list of breaking grains.
///
/// Asserted: the one check breaks >= 100 grains (the probe's list, exactly); mass and solid
/// volume are conserved to round-off (2 r_f^3 = r^3 per breakage: relative error a few 1e-16
/// per grain, so 1e-12 for a sum over 545 grains); nothing non-finite or outside the walls,
/// and no grain overlaps a wall by more than 5 % of its radius (a Hertz wall contact of
/// 0.05 r carries (4/3) E* r^2 0.05^(3/2) = 350 N for a 0.79 mm fragment, 3.5 times the whole
/// platen load of 100 N); the peak kinetic energy of the separation is below the energy the
/// breakage can release: kinetic + elastic energy before it, plus the work of the capped
/// sibling contacts (<= F_cap delta0 per pair), plus the platen's work (<= 2 x target x A x
/// its travel); a following stage reaches equilibrium at 1 MPa with the kinetic energy
/// decayed below 1 % of that peak.
#[test]
fn hundreds_of_simultaneous_breakages_conserve_mass_and_stay_inside() {
    let mut c = small_config(300, 0.016);
    c.breakage.enabled = true;
    c.breakage.fmax_strength = 0.2e6;
    c.breakage.max_generation = Some(1);
    c.loading.stress_increment = 0.5e6;
    c.stop.max_particles = 300;
    let rc = 0.5 * c.sample.cylinder_diameter;
    let area = std::f64::consts::PI * rc * rc;
    let sim0 = Simulation::new(c).unwrap();
    let mut probe = sim0.clone();
    probe.weibull = None;
    probe.run_stage().expect("no failure");
    probe.weibull = sim0.weibull;
    let list = probe.find_breaking();
    let w = &probe.world;
    let e_before = w.particles.kinetic_energy_integrated() + w.elastic_energy();
    let cap = probe.config.breakage.release.force_cap_factor;
    let sibling_work: f64 = list
        .iter()
        .map(|&(k, _, f)| cap * f * sibling_overlap(w.particles.radius[k]))
        .sum();
    let h_before = platen_gap(w);

    let mut sim = sim0.clone();
    let (m0, v0) = (
        sim.world.particles.total_mass(),
        sim.world.particles.solid_volume(),
    );
    let r = sim.run_stage().expect("no failure").clone();
    assert_eq!(sim.stop, Some(StopReason::MaxParticles));
    let platen_work = 2.0 * r.target * area * (platen_gap(&sim.world) - h_before).abs();
    let bound = e_before + sibling_work + platen_work;
    let p = &sim.world.particles;
    let (m1, v1) = (p.total_mass(), p.solid_volume());
    let mut worst_wall = 0.0f64;
    let top = -sim.world.walls[WALL_TOP].offset();
    for k in 0..p.len() {
        let x = p.position[k];
        assert!(is_finite(x) && is_finite(p.velocity[k]) && is_finite(p.omega[k]));
        assert!(
            x[0].hypot(x[1]) < rc && x[2] > 0.0 && x[2] < top,
            "grain {} outside",
            p.id[k]
        );
        for wall in &sim.world.walls {
            if let Some(c) = wall.contact(x, p.radius[k]) {
                worst_wall = worst_wall.max(c.overlap / p.radius[k]);
            }
        }
    }
    println!(
        "one check broke {} grains (probe: {}), {} particles; mass {:+.2e}, volume {:+.2e} \
         (relative); deepest wall overlap {:.3e} r; separation KE peak {:.3e} J <= bound {:.3e} J \
         (before {:.3e}, sibling contacts {:.3e}, platen {:.3e})",
        r.stage_broken,
        list.len(),
        p.len(),
        (m1 - m0) / m0,
        (v1 - v0) / v0,
        worst_wall,
        r.release_ke_peak,
        bound,
        e_before,
        sibling_work,
        platen_work
    );
    assert!(r.stage_broken >= 100);
    assert_eq!(r.stage_broken, list.len() as u64);
    assert_eq!(p.len(), 300 + list.len());
    assert!(((m1 - m0) / m0).abs() < 1e-12 && ((v1 - v0) / v0).abs() < 1e-12);
    assert!(worst_wall < 0.05);
    assert!(r.release_ke_peak > 0.0 && r.release_ke_peak <= bound);

    sim.config.stop.max_particles = 100_000;
    let r2 = sim.run_stage().expect("no failure").clone();
    let ke = sim.world.particles.kinetic_energy_integrated();
    println!(
        "next stage: {} more broke, sigma {:.4e} Pa (target {:.1e}), KE {ke:.3e} J",
        r2.stage_broken, r2.sigma_v, r2.target
    );
    assert!((r2.sigma_v / r2.target - 1.0).abs() <= sim.config.loading.stress_tolerance);
    assert!(ke < 0.01 * r.release_ke_peak);
}

/// Long-run drift: 10^6 steps of a static packing of 40 grains (8 mm cylinder) held by the
/// servo at 1 MPa (density scaling 100: dt = 2.1 us, 2.1 s of simulated time, ~600 wave
/// crossings of the sample per ms), sampled every 1000 steps through `run_stage`.
///
/// Bounds. Stress: every sample after the first 5 % of the run (settling: the stage's
/// equilibrium check is one sample, and the packing may still settle after it; the run
/// reports by how much) within the Simulation's tolerance (1 %) of the target.
/// Void ratio: the model has no creep (Hertz-Mindlin contacts, Coulomb friction, no rate
/// dependence), so at constant load e may only follow the stress fluctuations elastically:
/// |de| <= (sigma_max - sigma_min) / M_e over the last half, with M_e = -d sigma / de the
/// secant oedometric modulus between the 0.5 and 1 MPa stages (the tangent modulus at 1 MPa
/// is larger for stiffening Hertz contacts, so this overestimates the response), plus a
/// round-off floor of 1e-12 e; a drift of the integrator or of the contact history would
/// show as a steady creep of e far above it.
#[test]
fn million_steps_under_constant_load_do_not_drift() {
    let mut c = small_config(40, 0.008);
    c.sample.insertion_solid_fraction = 0.2;
    c.loading.stress_increment = 0.5e6;
    c.stop.max_stress = 100e6;
    let tol = c.loading.stress_tolerance;
    let mut sim = Simulation::new(c).unwrap();
    let r1 = sim.run_stage().expect("no failure").clone();
    let r2 = sim.run_stage().expect("no failure").clone();
    let m_e = (r2.sigma_v - r1.sigma_v) / (r1.void_ratio - r2.void_ratio);
    let target = sim.target;
    let steps0 = sim.world.steps;
    let mut samples = Vec::new();
    for _ in 0..1000 {
        let r = hold(&mut sim, 1000);
        samples.push((r.sigma_v, r.void_ratio));
    }
    assert_eq!(sim.world.steps - steps0, 1_000_000);
    let err = |s: &(f64, f64)| (s.0 / target - 1.0).abs();
    let first = err(&samples[0]);
    let settled = samples
        .iter()
        .position(|s| err(s) < 1e-4)
        .unwrap_or(samples.len());
    let worst = samples[50..].iter().fold(0.0f64, |a, s| a.max(err(s)));
    let late = &samples[500..];
    let (s_min, s_max) = late
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.0), b.max(s.0))
        });
    let (e_min, e_max) = late
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
            (a.min(s.1), b.max(s.1))
        });
    let e = late[0].1;
    let de_bound = (s_max - s_min) / m_e + 1e-12 * e;
    println!(
        "{} grains, dt {:.3e} s, 1e6 steps: |sigma/target - 1| = {first:.3e} 1000 steps after the stage, \
         below 1e-4 after {} steps, at most {worst:.3e} after 5e4 steps; last half: \
         sigma in [{s_min:.6e}, {s_max:.6e}] Pa, e in [{e_min:.9}, {e_max:.9}] \
         (relative spread {:.3e}, bound {:.3e}; M_e = {m_e:.3e} Pa), \
         e first -> last sample {:.9} -> {:.9}",
        sim.world.particles.len(),
        sim.world.dt,
        1000 * (settled + 1),
        (e_max - e_min) / e,
        de_bound / e,
        samples[0].1,
        samples[999].1
    );
    assert!(worst <= tol, "stress left the tolerance: {worst}");
    assert!(m_e > 0.0);
    assert!(
        e_max - e_min <= de_bound,
        "void ratio drifts: {e_min} .. {e_max}"
    );
    assert!((e_max - e_min) / e < 1e-4);
}
