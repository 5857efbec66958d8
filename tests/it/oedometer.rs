//! The oedometer procedure: loading without breakage, breakage on a small sample, exact
//! resume from a checkpoint, and independence of the thread count.

use dembreak::campaign::{checkpoint_stage, SimState, SimStatus, StageInProgress};
use dembreak::oedometer::sample::{platen_gap, WALL_BOTTOM, WALL_CYLINDER, WALL_TOP};
use dembreak::oedometer::{SceneConfig, Simulation};

use crate::common::small_sample;

/// The small sample ([`small_sample`]) with short separation and release phases.
fn small(stress_increment: f64, max_stress: f64) -> SceneConfig {
    let mut c = small_sample();
    c.breakage.separation_steps = 400;
    c.breakage.release.steps = 200;
    c.loading.stress_increment = stress_increment;
    c.stop.max_stress = max_stress;
    c
}

fn inside(sim: &Simulation) -> Result<(), String> {
    let w = &sim.world;
    let rc = 0.5 * sim.config.sample.cylinder_diameter;
    let top = -w.walls[WALL_TOP].offset();
    let bottom = w.walls[WALL_BOTTOM].offset();
    let _ = WALL_CYLINDER;
    for k in 0..w.particles.len() {
        let x = w.particles.position[k];
        let r = w.particles.radius[k];
        if !(x[0].is_finite() && x[1].is_finite() && x[2].is_finite()) {
            return Err(format!("particle {} not finite", w.particles.id[k]));
        }
        if (x[0] * x[0] + x[1] * x[1]).sqrt() > rc || x[2] < bottom || x[2] > top {
            return Err(format!(
                "particle {} (r = {r}) outside at {x:?}",
                w.particles.id[k]
            ));
        }
    }
    Ok(())
}

#[test]
fn paper_sample_is_prepared_at_the_target_void_ratio() {
    // The paper's 857 grains in the 20 mm cylinder (density scaling only speeds it up).
    let mut c = SceneConfig::default();
    c.numerics.density_scale = 100.0;
    let (world, rep) = dembreak::oedometer::sample::prepare(&c).unwrap();
    println!("{rep:?}");
    assert_eq!(world.particles.len(), 857);
    assert!(
        (rep.void_ratio - 0.75).abs() <= 0.005,
        "e0 = {}",
        rep.void_ratio
    );
    assert!(rep.sigma_v < c.sample.prep_max_stress);
    assert!(rep.mean_coordination > 3.0, "Z = {}", rep.mean_coordination);
}

#[test]
fn loading_without_breakage_follows_the_targets() {
    let mut c = small(0.5e6, 3.0e6);
    c.breakage.enabled = false;
    let mut sim = Simulation::new(c).unwrap();
    println!("prepared: {:?}", sim.prep);
    let mut last_e = sim.void_ratio();
    while !sim.is_done() {
        let r = sim.run_stage().expect("no failure").clone();
        let tol = sim.config.loading.stress_tolerance;
        println!(
            "target {:.2} MPa sigma {:.4} MPa e {:.5}",
            r.target / 1e6,
            r.sigma_v / 1e6,
            r.void_ratio
        );
        assert!(
            (r.sigma_v - r.target).abs() <= tol * r.target,
            "stress {} vs target {}",
            r.sigma_v,
            r.target
        );
        assert!(r.void_ratio < last_e, "void ratio must fall with stress");
        last_e = r.void_ratio;
        inside(&sim).unwrap();
    }
    assert_eq!(sim.series.len(), 6);
    assert_eq!(sim.stop.as_ref().unwrap().name(), "max_stress");
}

#[test]
fn breakage_keeps_particles_inside_and_conserves_mass() {
    // Weak grains (F/d^2 strength 6 MPa) so that some break within 2 MPa.
    let mut c = small(0.5e6, 2.0e6);
    c.breakage.fmax_strength = 6e6;
    c.stop.max_particles = 600;
    let mut sim = Simulation::new(c).unwrap();
    let m0 = sim.world.particles.total_mass();
    let v0 = sim.world.particles.solid_volume();
    while !sim.is_done() {
        let r = sim.run_stage().expect("no failure").clone();
        println!(
            "target {:.2} MPa n {} broken {} ke_peak {:.3e} J",
            r.target / 1e6,
            r.n_particles,
            r.n_broken,
            r.release_ke_peak
        );
        inside(&sim).unwrap();
    }
    let n_broken = sim.n_broken;
    assert!(n_broken >= 5, "only {n_broken} breakages");
    assert_eq!(sim.world.particles.len() as u64, 150 + n_broken);
    let m1 = sim.world.particles.total_mass();
    let v1 = sim.world.particles.solid_volume();
    assert!(((m1 - m0) / m0).abs() < 1e-12, "mass {m0} -> {m1}");
    assert!(((v1 - v0) / v0).abs() < 1e-12, "volume {v0} -> {v1}");
    // Lineage: every fragment's parent is a removed id, generation >= 1.
    let p = &sim.world.particles;
    for k in 0..p.len() {
        if p.generation[k] > 0 {
            assert!(p.parent[k] < p.next_id);
            assert!(!p.id.contains(&p.parent[k]));
        }
    }
    let gap = platen_gap(&sim.world);
    assert!(gap > 0.0);
}

fn run_series(sim: &mut Simulation, stages: usize) -> Vec<(u64, u64, u64, u64)> {
    let mut out = Vec::new();
    for _ in 0..stages {
        let r = sim.run_stage().expect("no failure");
        out.push((
            r.sigma_v.to_bits(),
            r.void_ratio.to_bits(),
            r.n_particles,
            r.steps,
        ));
    }
    out
}

#[test]
fn resumed_run_equals_uninterrupted_run_bitwise() {
    for sort in [false, true] {
        resumed_run_equals_uninterrupted_run_bitwise_with(sort);
    }
}

fn resumed_run_equals_uninterrupted_run_bitwise_with(sort: bool) {
    let mut c = small(0.5e6, 10e6);
    c.breakage.fmax_strength = 6e6;
    c.numerics.sort_after_breakage = sort;
    let mut a = Simulation::new(c).unwrap();
    run_series(&mut a, 2);
    let dir = crate::common::scratch("oedometer", "resume");
    let ck = dir.join("sim.ckpt");
    a.save_checkpoint(&ck).unwrap();
    let rest_a = run_series(&mut a, 2);
    let mut b = Simulation::load_checkpoint(&ck).unwrap();
    let rest_b = run_series(&mut b, 2);
    assert_eq!(rest_a, rest_b);
    assert_eq!(a.world.particles.position, b.world.particles.position);
    std::fs::remove_dir_all(&dir).ok();
}

/// A stage record without its wall-clock time, bit for bit.
fn record_bits(r: &dembreak::oedometer::StageRecord) -> Vec<u64> {
    vec![
        r.target.to_bits(),
        r.sigma_v.to_bits(),
        r.void_ratio.to_bits(),
        r.void_ratio_nominal.to_bits(),
        u64::from(r.equilibrium),
        r.n_particles,
        r.n_broken,
        r.stage_broken,
        r.steps,
        r.time.to_bits(),
        r.dt.to_bits(),
        r.work_per_solid_volume.to_bits(),
        r.release_ke_peak.to_bits(),
        r.release_ke_before.to_bits(),
        r.equilibrium_timeouts,
    ]
}

#[test]
fn a_stage_resumed_between_its_breakage_rounds_equals_the_uninterrupted_stage() {
    for sort in [false, true] {
        a_stage_resumed_between_its_breakage_rounds_equals_the_uninterrupted_stage_with(sort);
    }
}

fn a_stage_resumed_between_its_breakage_rounds_equals_the_uninterrupted_stage_with(sort: bool) {
    // Weak grains and 1 MPa stages: some stage has several rounds of breakage; a checkpoint
    // is saved at its first round boundary, and the stage finished from it must equal the
    // stage that ran on (also when the slots are sorted after each round, before the
    // checkpoint).
    let mut c = small(1.0e6, 10e6);
    c.breakage.fmax_strength = 5e6;
    c.numerics.sort_after_breakage = sort;
    let mut a = Simulation::new(c).unwrap();
    let dir = crate::common::scratch("oedometer", "midstage");
    let ck = dir.join("sim.ckpt");
    let mut saved = None;
    let mut seen = None;
    for _ in 0..10 {
        let mut at = None;
        let rec = a
            .run_stage_with(&mut |s: &Simulation| {
                if at.is_none() {
                    s.save_checkpoint(&ck).unwrap();
                    let p = s.stage.clone().expect("a stage in progress");
                    seen = Some(StageInProgress {
                        target: s.target,
                        rounds: p.rounds,
                        broken: s.n_broken - p.broken_before,
                        n_particles: s.world.particles.len(),
                        dt: s.world.dt,
                        wall_s: s.wall_s,
                    });
                    at = Some(p);
                }
            })
            .expect("no failure")
            .clone();
        if let Some(progress) = at {
            saved = Some((progress, rec));
            break;
        }
    }
    let (progress, rec_a) = saved.expect("no stage had two breakage rounds");
    assert_eq!(progress.rounds, 1);
    // What `dembreak status` reports of this checkpoint: the state at the round boundary.
    let seen = seen.unwrap();
    assert!(seen.broken >= 1 && seen.n_particles > 150, "{seen:?}");
    assert_eq!(checkpoint_stage(&ck).unwrap(), Some(seen.clone()));
    let line = SimStatus {
        name: "x".into(),
        state: SimState::Interrupted { checkpoint: true },
        stages: 3,
        sigma_v: Some(3e6),
        max_stress: 10e6,
        n_particles: Some(150),
        wall_s: Some(1.0),
        in_stage: Some(seen.clone()),
        checkpoint_error: None,
        holder: None,
    }
    .to_string();
    let want = format!(
        "checkpoint inside stage 4: target {:.3} MPa, 1 breakage rounds, +{} broken, N {}",
        seen.target / 1e6,
        seen.broken,
        seen.n_particles
    );
    assert!(line.contains(&want), "{line}");
    assert!(rec_a.stage_broken >= 1);
    let mut b = Simulation::load_checkpoint(&ck).unwrap();
    assert_eq!(b.stage.as_ref(), Some(&progress));
    assert_eq!(b.target, rec_a.target, "the target is not raised twice");
    let rec_b = b.run_stage().expect("no failure").clone();
    assert!(b.stage.is_none());
    b.save_checkpoint(&ck).unwrap();
    assert_eq!(checkpoint_stage(&ck).unwrap(), None, "between two stages");
    assert_eq!(record_bits(&rec_a), record_bits(&rec_b));
    assert_eq!(a.world.particles.position, b.world.particles.position);
    assert_eq!(a.world.particles.strength, b.world.particles.strength);
    // And the stages after it.
    assert_eq!(run_series(&mut a, 1), run_series(&mut b, 1));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn thread_count_does_not_change_a_breakage_run() {
    for sort in [false, true] {
        thread_count_does_not_change_a_breakage_run_with(sort);
    }
}

fn thread_count_does_not_change_a_breakage_run_with(sort: bool) {
    let mut c = small(0.5e6, 1.5e6);
    c.breakage.fmax_strength = 6e6;
    c.numerics.sort_after_breakage = sort;
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut s = Simulation::new(c.clone()).unwrap();
            let series = run_series(&mut s, 3);
            (
                series,
                s.world.particles.position.clone(),
                format!("{:?}", s.breakage),
                s.breakage.len(),
            )
        })
    };
    let one = run(1);
    let two = run(2);
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
    assert!(one.3 > 0, "no breakage recorded");
    assert_eq!(
        one.2, two.2,
        "the breakage record depends on the thread count"
    );
}

/// The positions of `sim`'s particles by id.
fn positions_by_id(sim: &Simulation) -> std::collections::BTreeMap<u64, [f64; 3]> {
    let p = &sim.world.particles;
    p.id.iter()
        .copied()
        .zip(p.position.iter().copied())
        .collect()
}

/// `numerics.sort_after_breakage`: until the first breakage the run is the run without it,
/// bit for bit; after the first round of that stage the same particles sit at the same
/// places to within rounding (1e-12 m against grains of 1 mm after the separation phase,
/// where 4e-17 m was seen: the forces are summed in another order; the fragments' ids,
/// which follow the slot order of the grains that break, can differ only from the second
/// round on), but in other slots: in spatial order, where the run without the sort has its
/// fragments at the end.
#[test]
fn sorting_after_breakage_orders_the_slots_and_changes_the_first_round_only_by_rounding() {
    let mut c = small(0.5e6, 10e6);
    c.breakage.fmax_strength = 6e6;
    let mut plain = Simulation::new(c.clone()).unwrap();
    c.numerics.sort_after_breakage = true;
    let mut sorted = Simulation::new(c).unwrap();
    let first_round = |s: &mut Simulation| {
        let mut at = None;
        for _ in 0..20 {
            let rec = s
                .run_stage_with(&mut |s: &Simulation| {
                    if at.is_none() {
                        at = Some(s.clone());
                    }
                })
                .expect("no failure")
                .clone();
            if let Some(a) = at {
                return (a, rec);
            }
            assert_eq!(
                rec.stage_broken, 0,
                "a stage broke grains in one round only"
            );
        }
        panic!("no stage with two breakage rounds");
    };
    let (pa, rec_a) = first_round(&mut plain);
    let (sa, rec_b) = first_round(&mut sorted);
    // The stages before the first breakage are the same, bit for bit.
    let n = plain.series.len() - 1;
    assert_eq!(n, sorted.series.len() - 1);
    for (a, b) in plain.series[..n].iter().zip(&sorted.series[..n]) {
        assert_eq!(record_bits(a), record_bits(b));
    }
    assert_eq!(rec_a.target, rec_b.target);
    // After the first round: the same particles, at the same places to within rounding.
    assert_eq!(pa.n_broken, sa.n_broken);
    let (xa, xb) = (positions_by_id(&pa), positions_by_id(&sa));
    assert!(xa.keys().eq(xb.keys()), "not the same particles");
    let worst = xa
        .values()
        .zip(xb.values())
        .map(|(a, b)| (0..3).map(|k| (a[k] - b[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max);
    assert!(worst < 1e-12, "positions differ by {worst} m");
    assert!(pa.world.particles.id != sa.world.particles.id, "same slots");
    // The sorted run's slots are in spatial order (sorting again changes nothing); the
    // plain run's are not.
    let in_order = |s: &Simulation| {
        let mut w = s.world.clone();
        w.sort_spatially();
        w.particles.id == s.world.particles.id
    };
    assert!(in_order(&sa), "sorted run not in spatial order");
    assert!(!in_order(&pa), "plain run already in spatial order");
}

#[test]
fn the_time_step_limit_ends_a_breakage_cascade_after_its_first_round() {
    // The first stage of this scene has several breakage rounds; its first fragments lower
    // the time step. With stop.min_time_step just below the starting time step, the run must
    // stop right after the first round, not after the whole cascade.
    let mut c = small(1.0e6, 10e6);
    c.breakage.fmax_strength = 5e6;
    let mut free = Simulation::new(c.clone()).unwrap();
    let dt0 = free.world.dt;
    let mut first_round = None;
    let mut rec = None;
    for _ in 0..10 {
        let r = free
            .run_stage_with(&mut |s: &Simulation| {
                if first_round.is_none() {
                    first_round = Some((s.n_broken, s.world.particles.len() as u64));
                }
            })
            .expect("no failure")
            .clone();
        if r.stage_broken > 0 {
            rec = Some(r);
            break;
        }
    }
    let rec = rec.expect("a stage with breakage");
    let (broken_1, n_1) = first_round.expect("that stage had more than one round");
    assert!(rec.n_broken > broken_1);
    assert!(rec.dt < dt0);

    c.stop.min_time_step = 0.999 * dt0;
    let mut limited = Simulation::new(c).unwrap();
    while !limited.is_done() {
        limited.run_stage().expect("no failure");
    }
    assert_eq!(
        limited.stop,
        Some(dembreak::oedometer::StopReason::MinTimeStep)
    );
    let last = limited.series.last().unwrap();
    assert_eq!(last.target, rec.target);
    assert_eq!((last.n_broken, last.n_particles), (broken_1, n_1));
    assert!(last.dt < 0.999 * dt0);
    // Recorded mid-cascade: flagged as short of equilibrium, the stages before it not.
    assert!(!last.equilibrium);
    let n = limited.series.len();
    assert!(limited.series[..n - 1].iter().all(|r| r.equilibrium));
}

#[test]
fn void_ratio_counts_the_solid_shared_by_overlapping_spheres_once() {
    use dembreak::geometry::volume::{cap_volume, lens_volume, solid_volume, sphere_volume};
    use dembreak::geometry::Wall;
    use std::f64::consts::PI;
    let r = 1e-3;
    // A cell of 1 cm3 (its walls far from the spheres unless stated).
    let cell = 1e-6;
    let e = |vs: f64| (cell - vs) / vs;
    let far = vec![Wall::plane([0.0, 0.0, -1.0], [0.0, 0.0, 1.0])];
    // Two spheres overlapping by 0.2 r: a lens of two caps of height 0.1 r.
    let x2 = [[0.0, 0.0, 0.0], [1.8 * r, 0.0, 0.0]];
    let v = solid_volume(&x2, &[r, r], [(0, 1)], &far);
    let lens = 2.0 * PI * (0.1 * r).powi(2) * (3.0 * r - 0.1 * r) / 3.0;
    let exact = 2.0 * 4.0 / 3.0 * PI * r.powi(3) - lens;
    assert!((e(v.net()) / e(exact) - 1.0).abs() < 1e-9, "{v:?}");
    assert!((v.nominal - 2.0 * sphere_volume(r)).abs() < 1e-18);
    // Three in a row, radii 1, 0.5, 1 mm, each neighbour pair overlapping; the outer two
    // do not touch, so listing them adds nothing.
    let (r1, r2) = (r, 0.5 * r);
    let x3 = [[0.0, 0.0, 0.0], [1.4 * r, 0.0, 0.0], [2.8 * r, 0.0, 0.0]];
    let v = solid_volume(&x3, &[r1, r2, r1], [(0, 1), (1, 2), (0, 2)], &far);
    // The lens of spheres a, b at distance d: the caps of heights h_a, h_b on either side of
    // the plane where the two surfaces meet.
    let lens_ab = |ra: f64, rb: f64, d: f64| {
        let xa = (d * d + ra * ra - rb * rb) / (2.0 * d);
        cap_volume(ra, ra - xa) + cap_volume(rb, rb - (d - xa))
    };
    let exact = 2.0 * sphere_volume(r1) + sphere_volume(r2) - 2.0 * lens_ab(r1, r2, 1.4 * r);
    assert!((e(v.net()) / e(exact) - 1.0).abs() < 1e-9);
    assert!((lens_volume(r1, r2, 1.4 * r) / lens_ab(r1, r2, 1.4 * r) - 1.0).abs() < 1e-12);
    // One sphere crossing a plane by 0.3 r: the cap beyond it is not solid of the cell.
    let floor = vec![Wall::plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])];
    let v = solid_volume(&[[0.0, 0.0, 0.7 * r]], &[r], [], &floor);
    let exact = sphere_volume(r) - PI * (0.3 * r).powi(2) * (3.0 * r - 0.3 * r) / 3.0;
    assert!((e(v.net()) / e(exact) - 1.0).abs() < 1e-9);
    assert!((v.wall_caps - (sphere_volume(r) - exact)).abs() < 1e-18);
}

#[test]
fn snapshots_hold_what_recomputes_the_void_ratio() {
    use dembreak::geometry::volume::solid_volume;
    use dembreak::io::wall_index_of;
    use dembreak::oedometer::snapshot::snapshot;
    let mut c = small(1.0e6, 2.0e6);
    c.breakage.enabled = false;
    let mut sim = Simulation::new(c).unwrap();
    sim.run_stage().expect("no failure");
    sim.run_stage().expect("no failure");
    let s = snapshot(&sim, 0, true, true);
    let p = &s.particles;
    let rc = s.cylinder_radius;
    assert_eq!(rc, 0.5 * sim.config.sample.cylinder_diameter);
    let cell = std::f64::consts::PI * rc * rc * s.height;
    let vs: f64 = p
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let e_nominal = (cell - vs) / vs;
    assert!((e_nominal / s.void_ratio_nominal - 1.0).abs() < 1e-12);
    // The net value from the snapshot's particles and its list of contacts (the pairs that
    // overlap), with the scene's walls.
    let slot: std::collections::HashMap<u64, usize> =
        p.id.iter().enumerate().map(|(k, &id)| (id, k)).collect();
    let pairs: Vec<(usize, usize)> = s
        .contacts
        .pair
        .iter()
        .filter(|pr| wall_index_of(pr[1]).is_none())
        .map(|pr| (slot[&(pr[0] as u64)], slot[&(pr[1] as u64)]))
        .collect();
    let v = solid_volume(&p.position, &p.radius, pairs, &sim.world.walls);
    let e_net = (cell - v.net()) / v.net();
    println!(
        "sigma_v {:.3} MPa: e net {:.6}, nominal {:.6} (lenses {:.3e} m3, wall caps {:.3e} m3)",
        s.sigma_v * 1e-6,
        s.void_ratio,
        s.void_ratio_nominal,
        v.lenses,
        v.wall_caps
    );
    assert!((e_net / s.void_ratio - 1.0).abs() < 1e-9);
    // Overlaps make the net solid smaller, so e net is above the nominal.
    assert!(s.void_ratio > s.void_ratio_nominal && v.lenses > 0.0);
    let last = sim.series.last().unwrap();
    assert_eq!(last.void_ratio.to_bits(), s.void_ratio.to_bits());
    assert!(last.equilibrium);
}
