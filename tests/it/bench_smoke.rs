//! Smoke test of the benchmark scenes: each builds, has the expected particle count and size
//! ratio, starts static and stressed, and stays finite over a handful of steps; the timing
//! harness reports consistent figures. Nothing here asserts a timing.

use dembreak::bench::{self, Scene};
use dembreak::scenes::{self, LatticeSpec, PolyPackingSpec};

fn finite_state(w: &dembreak::World) -> bool {
    let p = &w.particles;
    (0..p.len()).all(|k| {
        p.position[k].iter().all(|x| x.is_finite()) && p.velocity[k].iter().all(|x| x.is_finite())
    })
}

#[test]
fn scenes_build_with_expected_counts_and_stay_finite() {
    let poly_n: usize = PolyPackingSpec::poly16()
        .size_classes()
        .iter()
        .map(|c| c.1)
        .sum();
    for (scene, n, ratio, min_contacts) in [
        (Scene::Peer857, 857, 1.0, 4.5),
        (Scene::Peer20000, 20000, 1.0, 4.5),
        (Scene::Poly16, poly_n, 16.0, 2.0),
    ] {
        let key = scene.key();
        let mut w = scene.build().unwrap();
        assert_eq!(w.particles.len(), n, "scene {key}");
        let r = bench::size_ratio(&w);
        assert!(
            (r - ratio).abs() < 1e-6 * ratio,
            "scene {key}: size ratio {r}"
        );
        // dt = 0.2 × Rayleigh step of the smallest grain.
        let dt_r = w.material.rayleigh_time_step(w.particles.min_radius());
        assert!(
            (w.dt / dt_r - 0.2).abs() < 1e-12,
            "scene {key}: dt {}",
            w.dt
        );
        // The packings are static and pressed: the platen carries MPa (peer packings about
        // 2 MPa, poly16 was pressed to 5 MPa) and the grains are connected.
        let s0 = scenes::platen_stress(&w);
        assert!(s0 > 0.5e6 && s0 < 20e6, "scene {key}: start stress {s0} Pa");
        assert!(
            w.mean_contacts() > min_contacts,
            "scene {key}: {} contacts per particle",
            w.mean_contacts()
        );
        bench::warm_up(&mut w, 2, 20).unwrap();
        assert!(finite_state(&w), "scene {key}");
        let s1 = scenes::platen_stress(&w);
        assert!(
            (s1 / s0 - 1.0).abs() < 0.5,
            "scene {key}: stress {s0} -> {s1} Pa in 20 steps"
        );
    }
}

#[test]
fn timed_run_reports_consistent_figures() {
    let mut w = Scene::Peer857.build().unwrap();
    let r = bench::time_scene(Scene::Peer857, &mut w, 1, 200, 0, 4).unwrap();
    assert_eq!(
        (r.scene.as_str(), r.threads, r.particles, r.steps),
        ("a", 1, 857, 200)
    );
    assert_eq!(w.steps, 200);
    assert!(r.wall_s > 0.0);
    let ps = 857.0 * 200.0 / r.wall_s;
    assert!((r.particle_steps_per_s / ps - 1.0).abs() < 1e-12);
    // contacts/s over particle-steps/s = contacts per particle counted once per contact:
    // between mean_contacts / 2 (all pairs) and mean_contacts (all walls).
    let per = r.contacts_per_s / r.particle_steps_per_s;
    assert!(
        per > 0.5 * r.mean_contacts && per < r.mean_contacts,
        "{per}"
    );
    // The peers' figure for this scene: about 5.4 contacts per particle, walls included.
    assert!((r.mean_contacts - 5.4).abs() < 0.6, "{}", r.mean_contacts);
    let j = serde_json::to_value(&r).unwrap();
    for k in [
        "scene",
        "threads",
        "particles",
        "steps",
        "wall_s",
        "particle_steps_per_s",
        "contacts_per_s",
        "mean_contacts",
        "end_stress_pa",
        "size_ratio",
    ] {
        assert!(j.get(k).is_some(), "json key {k}");
    }
    let p = bench::profile_scene(Scene::Peer857, &w, 1, 20).unwrap();
    assert_eq!(p.counters.steps, 20);
    let c = &p.counters;
    let counted = c.integrate.seconds() + c.pair_forces.seconds() + c.gather.seconds();
    assert!(counted > 0.0 && counted <= p.wall_s);
}

#[test]
fn poly_insertion_follows_the_fractal_recipe_without_overlaps() {
    let mut spec = PolyPackingSpec::poly16();
    spec.n_target = 3000;
    spec.cylinder_radius = 2.2e-3;
    let classes = spec.size_classes();
    assert_eq!(classes.len(), 13);
    // N_k proportional to 2^(2.5 k / 3): class 12 outnumbers class 6 by 2^5 = 32, and the
    // diameters span 2 mm to 2 mm / 16.
    let ratio = classes[12].1 as f64 / classes[6].1 as f64;
    assert!((ratio / 32.0 - 1.0).abs() < 0.05, "{ratio}");
    assert!((classes[0].0 / classes[12].0 - 16.0).abs() < 1e-12);
    let pk = scenes::insert_poly_grains(&spec).unwrap();
    assert_eq!(pk.spheres.len(), classes.iter().map(|c| c.1).sum::<usize>());
    let rc = spec.cylinder_radius;
    for s in &pk.spheres {
        assert!((s[0] * s[0] + s[1] * s[1]).sqrt() <= rc - s[3] + 1e-15);
        assert!(s[2] >= s[3] && s[2] <= pk.z_top - s[3]);
    }
    for (a, s) in pk.spheres.iter().enumerate() {
        for t in &pk.spheres[a + 1..] {
            let d2 = (s[0] - t[0]).powi(2) + (s[1] - t[1]).powi(2) + (s[2] - t[2]).powi(2);
            assert!(d2 >= (s[3] + t[3]).powi(2), "overlap");
        }
    }
    // Same seed, same packing.
    assert_eq!(
        scenes::insert_poly_grains(&spec).unwrap().spheres,
        pk.spheres
    );
}

#[test]
fn poly_scene_lists_every_pair_within_the_skin() {
    // The 16:1 size range goes through every level of the hierarchical grid: its Verlet list
    // must equal the brute-force list of pairs closer than r_i + r_j + skin.
    let w = Scene::Poly16.build().unwrap();
    let (pos, rad, skin) = (&w.particles.position, &w.particles.radius, w.skin());
    assert!(skin > 0.0);
    let mut brute = Vec::new();
    for i in 0..pos.len() {
        for j in i + 1..pos.len() {
            let d2 = (0..3).map(|a| (pos[i][a] - pos[j][a]).powi(2)).sum::<f64>();
            let lim = rad[i] + rad[j] + skin;
            if d2 < lim * lim {
                brute.push(((i as u64) << 32) | j as u64);
            }
        }
    }
    // Pairs within 1e-12 relative of the cut-off may fall either way (sqrt vs squared test).
    let listed: std::collections::BTreeSet<u64> = w.pairs.keys.iter().map(|k| k.bits()).collect();
    let missing = brute.iter().filter(|k| !listed.contains(k)).count();
    assert_eq!(missing, 0, "{missing} pairs within the skin not listed");
    assert!(
        w.pairs.len() <= brute.len() + 10,
        "{} listed vs {}",
        w.pairs.len(),
        brute.len()
    );
}

#[test]
fn lattice_dims_are_exact_and_cube_like() {
    assert_eq!(scenes::lattice_dims(1_000), Some([10, 10, 10]));
    assert_eq!(scenes::lattice_dims(10_000), Some([20, 20, 25]));
    assert_eq!(scenes::lattice_dims(100_000), Some([40, 50, 50]));
    // A prime cannot make a box of aspect <= 2.
    assert_eq!(scenes::lattice_dims(7), None);
    for n in [216, 1_000, 10_000, 100_000, 300_000] {
        let d = scenes::lattice_dims(n).unwrap();
        assert_eq!(d.iter().product::<usize>(), n);
        assert!(d[0] <= d[1] && d[1] <= d[2] && d[2] <= 2 * d[0], "{d:?}");
    }
}

#[test]
fn lattice_packing_is_deterministic_inside_its_walls_and_loaded() {
    let spec = LatticeSpec::benchmark(216).unwrap();
    let d = spec.diameter;
    let pk = scenes::lattice_packing(&spec);
    assert_eq!(pk.spheres.len(), 216);
    // Deterministic from the seed; another seed moves every sphere.
    assert_eq!(scenes::lattice_packing(&spec).spheres, pk.spheres);
    let other = scenes::lattice_packing(&LatticeSpec {
        seed: 2,
        ..spec.clone()
    });
    assert!(pk
        .spheres
        .iter()
        .zip(&other.spheres)
        .all(|(a, b)| a[..3] != b[..3]));
    // Every sphere inside the box, overlapping a wall by at most e_w d + a (the jitter).
    let l = spec.box_size();
    let wall_max = (spec.wall_squeeze + spec.jitter) * d;
    for s in &pk.spheres {
        for (x, la) in s[..3].iter().zip(l) {
            assert!(x - s[3] >= -wall_max - 1e-15, "{s:?}");
            assert!(x + s[3] <= la + wall_max + 1e-15, "{s:?}");
        }
    }
    assert_eq!(pk.z_top, l[2]);
    // No pair overlaps by more than the squeeze plus two jitters along each axis.
    let pair_max = (spec.squeeze + 2.0 * spec.jitter) * d * 3f64.sqrt();
    for (i, a) in pk.spheres.iter().enumerate() {
        for b in &pk.spheres[i + 1..] {
            let dist =
                ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
            assert!(d - dist < pair_max, "overlap {}", d - dist);
        }
    }

    let mut w = scenes::lattice_box(&spec).unwrap();
    assert_eq!(w.walls.len(), 6);
    assert!((scenes::platen_area(&w) - l[0] * l[1]).abs() < 1e-15);
    // Before any motion each of the 6 bonds (pair or wall) of a site closes with
    // probability 0.9: 5.4 per sphere, +-0.3 for 216 spheres (about 4 standard deviations).
    let c0 = w.mean_contacts();
    assert!(
        (c0 - 5.4).abs() < 0.3,
        "{c0} contacts per sphere at the start"
    );
    let s0 = scenes::platen_stress(&w);
    assert!(s0 > 0.2e6 && s0 < 20e6, "start stress {s0} Pa");
    bench::warm_up(&mut w, 1, 300).unwrap();
    assert!(finite_state(&w));
    // It stays a loaded packing of 5 to 6 contacts per sphere, inside its walls.
    let c1 = w.mean_contacts();
    assert!((5.0..=6.0).contains(&c1), "{c1} contacts per sphere");
    let s1 = scenes::platen_stress(&w);
    assert!(s1 > 0.2e6 && s1 < 20e6, "stress {s1} Pa after 300 steps");
    for x in &w.particles.position {
        assert!(
            x.iter().zip(l).all(|(&xa, la)| xa > 0.0 && xa < la),
            "{x:?}"
        );
    }
}

#[test]
fn poly32_adds_fines_into_the_pores_without_overlaps() {
    let p16 = scenes::read_packing(&scenes::packing_dir(), "poly16").unwrap();
    let pk = scenes::poly32_packing().unwrap();
    let n16 = p16.spheres.len();
    assert_eq!(pk.spheres.len(), n16 + scenes::POLY32_EXTRA_GRAINS);
    assert_eq!(pk.spheres[..n16], p16.spheres[..]);
    let (rmin, rmax) = pk
        .spheres
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), s| {
            (a.min(s[3]), b.max(s[3]))
        });
    assert!((rmax / rmin - 32.0).abs() < 1e-9, "{}", rmax / rmin);
    let rc = scenes::POLY16_CYLINDER_RADIUS;
    for (k, s) in pk.spheres[n16..].iter().enumerate() {
        assert!((s[0] * s[0] + s[1] * s[1]).sqrt() <= rc - s[3] + 1e-15);
        assert!(s[2] >= s[3] && s[2] <= pk.z_top - s[3]);
        // Brute-force overlap check of every 5th fine against every sphere placed before it.
        if k % 5 != 0 {
            continue;
        }
        for t in &pk.spheres[..n16 + k] {
            let d2 = (s[0] - t[0]).powi(2) + (s[1] - t[1]).powi(2) + (s[2] - t[2]).powi(2);
            assert!(d2 >= (s[3] + t[3]).powi(2), "fine {k} overlaps");
        }
    }
    // Fractal split of the three new classes: 2^(2.5/3) = 1.78 more grains per class.
    let n_fine = pk.spheres.iter().filter(|s| s[3] < 1.001 * rmin).count();
    assert!((n_fine as f64 / 5320.0 - 1.0).abs() < 0.01, "{n_fine}");
}

#[test]
fn features_numerically_zero_follow_the_off_trajectory() {
    use bench::FeatureVariant as V;
    let mut base = Scene::Peer857.build().unwrap();
    bench::warm_up(&mut base, 1, 20).unwrap();
    let d = 2e-3;
    for (_, off, on) in V::PAIRS {
        let (mut a, mut b) = (base.clone(), base.clone());
        off.apply(&mut a).unwrap();
        on.apply(&mut b).unwrap();
        off.run(&mut a, 50).unwrap();
        on.run(&mut b, 50).unwrap();
        let dx = (0..a.particles.len())
            .flat_map(|k| (0..3).map(move |c| (k, c)))
            .map(|(k, c)| (a.particles.position[k][c] - b.particles.position[k][c]).abs())
            .fold(0.0, f64::max);
        assert!(
            dx < 1e-12 * d,
            "{off:?} vs {on:?}: positions differ by {dx} m"
        );
    }
    // The variants do switch what they name.
    let mut w = base.clone();
    V::AllOff.apply(&mut w).unwrap();
    assert!(w.params.gravity.is_none() && w.law.damping_c == 0.0 && !w.has_friction());
    let mut w = base.clone();
    V::AllZero.apply(&mut w).unwrap();
    assert!(w.params.gravity == Some([0.0; 3]) && w.law.damping_c > 0.0 && w.has_friction());
    assert!(w.params.local_damping > 0.0);
    let runs = bench::run_features(Scene::Peer857, 1, 5, 0, 1, |_| {}).unwrap();
    assert_eq!(runs.len(), V::ALL.len());
    assert!(dembreak::cli::bench_tables::features_table(&runs).contains("all four physics"));
}

#[test]
fn rounds_spreads_fits_and_memory_probe() {
    let s = bench::Spread::of(&[3.0, 1.0, 2.0, 10.0]);
    assert_eq!((s.rounds, s.median, s.min, s.max), (4, 2.5, 1.0, 10.0));
    let f = bench::LinearFit::of(&[1.0, 2.0, 4.0], &[5.0, 7.0, 11.0]);
    assert!((f.slope - 2.0).abs() < 1e-12 && (f.intercept - 3.0).abs() < 1e-12);
    assert!((f.r2 - 1.0).abs() < 1e-12);
    let hwm = bench::proc_status_kib("VmHWM").unwrap();
    let rss = bench::proc_status_kib("VmRSS").unwrap();
    assert!(hwm >= rss && rss > 0);

    let opts = bench::BenchOptions {
        scenes: Scene::parse_list("n216,n1e3").unwrap(),
        threads: vec![1],
        steps: Some(20),
        warmup: Some(10),
        profile: false,
    };
    assert_eq!(opts.scenes, vec![Scene::Lattice(216), Scene::Lattice(1000)]);
    let mut seen = 0;
    let series = bench::run_rounds(&opts, 2, |_, _| seen += 1).unwrap();
    assert_eq!((series.len(), seen), (2, 4));
    for s in &series {
        assert_eq!(s.runs.len(), 2);
        let p = &s.ns_per_particle_step;
        assert!(p.min <= p.median && p.median <= p.max && p.min > 0.0);
        // ns per contact-step = ns per particle-step / contacts per particle (each once).
        let r = s.ns_per_particle_step.median / s.contacts_per_particle_once;
        assert!((s.ns_per_contact_step.median / r - 1.0).abs() < 0.5);
        assert!(
            (5.0..=6.0).contains(&s.mean_contacts),
            "{}",
            s.mean_contacts
        );
    }
    let t = dembreak::cli::bench_tables::scaling_table(&series, 1);
    assert!(
        t.contains("scaling with N") && t.lines().count() == 4,
        "{t}"
    );
}

#[test]
fn the_crushing_benchmark_starts_from_its_shipped_checkpoint_and_accounts_for_its_time() {
    // The shipped state is the benchmark's scene after the stage of the start target.
    let opts = bench::CrushOptions {
        stages: 1,
        ..bench::CrushOptions::default()
    };
    let sim = dembreak::oedometer::Simulation::load_checkpoint(&opts.checkpoint).unwrap();
    let mut cfg = bench::crush_config();
    cfg.stop = sim.config.stop.clone();
    assert_eq!(sim.config, cfg);
    assert!((sim.recorded_target() / bench::CRUSH_START_TARGET - 1.0).abs() < 1e-12);
    assert!(sim.stage.is_none() && sim.stop.is_none());
    assert!(sim.world.particles.len() > 857, "fragments present");
    // One stage on one and on two threads: the same mechanics, and the phases add up.
    let one = bench::run_crush(&opts, |_| {}).unwrap();
    let two = bench::run_crush(
        &bench::CrushOptions {
            threads: 2,
            ..opts.clone()
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(one.fingerprint, two.fingerprint);
    assert!(one.searches.is_none());
    // The search trace leaves the run as it was, and accounts for every equilibration step.
    let traced = bench::run_crush(
        &bench::CrushOptions {
            search_trace: true,
            ..opts.clone()
        },
        |_| {},
    )
    .unwrap();
    assert_eq!(traced.fingerprint, one.fingerprint);
    assert_eq!(traced.steps, one.steps);
    let groups = traced.searches.as_ref().unwrap();
    println!("{}", dembreak::cli::bench_tables::crush_table(&traced));
    let traced_steps: u64 = groups.iter().map(|g| g.steps).sum();
    assert_eq!(traced_steps, traced.equilibrate_steps);
    let searches: usize = groups.iter().map(|g| g.searches).sum();
    // One search per round and the stage's first (the default loop checks at the target).
    assert_eq!(searches as u64, traced.rounds + 1);
    for g in groups {
        assert_eq!(
            g.bound_by_stress + g.bound_by_unbalanced + g.bound_by_both + g.not_reached,
            g.searches
        );
        assert!((0.0..=1.0).contains(&g.speed_cap_share));
    }
    for r in [&one, &two] {
        assert_eq!(r.stages, 1);
        assert!((r.end_target_pa - r.start_target_pa - 125e3).abs() < 1e-6);
        assert!(r.steps > 0 && r.particle_steps >= r.steps * r.particles_start as u64);
        assert_eq!(r.equilibrate_steps + r.separation_steps, r.steps);
        assert_eq!(r.separation_steps, r.rounds * 200);
        let ph = &r.phases;
        let inside = ph.equilibrate_s + ph.separation_s;
        assert!(ph.neighbour_rebuild_s + ph.pair_forces_s + ph.integrate_gather_s <= inside);
        assert!(
            ph.other_s >= -1e-6 && ph.other_s < 0.1 * r.wall_s + 0.05,
            "{ph:?}"
        );
        assert!(r.particle_steps_per_s > 0.0);
        assert_eq!(r.particles_end, r.particles_start + r.breakages as usize);
    }
    // A setting applies to the stored state (no stage run): fines scaling above the smallest
    // grain raises the time step.
    let scaled = bench::run_crush(
        &bench::CrushOptions {
            settings: vec![bench::parse_setting("numerics.fines_inertia_diameter=1.9e-3").unwrap()],
            stages: 0,
            ..opts.clone()
        },
        |_| {},
    )
    .unwrap();
    assert!(
        scaled.dt_start_s > one.dt_start_s * 1.001,
        "{} {}",
        scaled.dt_start_s,
        one.dt_start_s
    );
    assert!(bench::parse_setting("sample.n_particles=10").is_err());
    assert!(bench::parse_setting("numerics.dt_safety").is_err());
    // A value of the wrong type names its key and value, whichever setting it is.
    let bad = bench::run_crush(
        &bench::CrushOptions {
            settings: vec![
                bench::parse_setting("numerics.skin_factor=1.0").unwrap(),
                bench::parse_setting("numerics.sort_after_breakage=maybe").unwrap(),
            ],
            stages: 0,
            ..opts.clone()
        },
        |_| {},
    )
    .unwrap_err()
    .to_string();
    assert!(
        bad.contains("--set numerics.sort_after_breakage=maybe") && bad.contains("boolean"),
        "{bad}"
    );
}
