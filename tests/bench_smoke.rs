//! Smoke test of the benchmark scenes: each builds, has the expected particle count and size
//! ratio, starts static and stressed, and stays finite over a handful of steps; the timing
//! harness reports consistent figures. Nothing here asserts a timing.

use dembreak::bench::{self, Scene};
use dembreak::scenes::{self, PolyPackingSpec};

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
    let listed: std::collections::BTreeSet<u64> = w.pairs.keys.iter().copied().collect();
    let missing = brute.iter().filter(|k| !listed.contains(k)).count();
    assert_eq!(missing, 0, "{missing} pairs within the skin not listed");
    assert!(
        w.pairs.len() <= brute.len() + 10,
        "{} listed vs {}",
        w.pairs.len(),
        brute.len()
    );
}
