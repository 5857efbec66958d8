//! Campaigns end to end: expansion, rejection of bad files before anything is written, HDF5
//! files checked with h5py against the run's own figures, snapshots checked against the
//! physics (wall forces, average stress), failures that stop one simulation only, and resume
//! after SIGKILL reproducing an uninterrupted run bit for bit.
//!
//! The binary is run as a child process. Tests that run it take the shared lock
//! (`crate::common::serial`): they are serialised, with each other and with the other
//! modules' tests that write HDF5 files or spawn processes, because HDF5 opens files without
//! close-on-exec and the test process itself reads HDF5 files between the runs (and the
//! machine has few cores).

use dembreak::breakage::Criterion;
use dembreak::campaign::{Campaign, CampaignSpec};
use dembreak::io::{self, wall_index_of, SeriesRow, Snapshot};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use crate::common::{bin, python as pyenv, run_bin, serial};

fn tmpdir(tag: &str) -> PathBuf {
    crate::common::scratch("campaign", tag)
}

/// A tiny scene: 150 grains of 2 mm in a 12 mm cylinder, inertia x1000, 0.5 MPa stages to
/// 2 MPa, weak grains (F/d^2 = 10 MPa at 2 mm) so that some break, snapshots every 1 MPa.
const TINY_BASE: &str = "\
base:
  sample:
    n_particles: 150
    cylinder_diameter: 0.012
    insertion_solid_fraction: 0.2
    prep_platen_speed: 2.0
  loading:
    stress_increment: 0.5e6
  breakage:
    fmax_strength: 10.0e6
    separation_steps: 500
  numerics:
    density_scale: 1000
  stop:
    max_stress: 2.0e6
    max_particles: 400
  output:
    snapshot_interval: 1.0e6
";

fn tiny_campaign(name: &str, rest: &str) -> String {
    format!("name: {name}\n{TINY_BASE}{rest}")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn expansion_gives_uniquely_named_simulations_with_their_parameters() {
    let text = tiny_campaign(
        "exp",
        "criteria: [q, sigma1]\nseeds: [1, 7]\nweibull_moduli: [3.3, 10]\n",
    );
    let file = Path::new("exp.yaml");
    let spec = CampaignSpec::parse(file, &text).unwrap();
    let c = Campaign::from_spec(file, &spec).unwrap();
    assert_eq!(c.simulations.len(), 8);
    let mut names: Vec<&str> = c.simulations.iter().map(|s| s.name.as_str()).collect();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), 8, "names not unique: {names:?}");
    let mut combos = std::collections::BTreeSet::new();
    for s in &c.simulations {
        let expect = format!(
            "{}-m{}-s{}",
            s.criterion.name(),
            if s.weibull_modulus == 10.0 {
                "10"
            } else {
                "3.3"
            },
            s.seed
        );
        assert_eq!(s.name, expect);
        assert_eq!(s.scene.breakage.criterion, s.criterion);
        assert_eq!(s.scene.breakage.weibull_modulus, s.weibull_modulus);
        assert_eq!(s.scene.seed, s.seed);
        // Everything else is the base scene.
        let mut back = s.scene.clone();
        back.seed = spec.base.seed;
        back.breakage.criterion = spec.base.breakage.criterion;
        back.breakage.weibull_modulus = spec.base.breakage.weibull_modulus;
        assert_eq!(back, spec.base);
        combos.insert((s.criterion.name(), s.seed, s.weibull_modulus.to_bits()));
    }
    assert_eq!(combos.len(), 8);
    assert!(c
        .simulations
        .iter()
        .any(|s| s.criterion == Criterion::Sigma1 && s.seed == 7));

    // Sweeps of any scene key, generically; names carry them.
    let text2 = format!(
        "{text}sweep:\n  numerics.dt_safety: [0.1, 0.2]\n  breakage.release.mode: [ramp, none]\n"
    );
    let c2 = Campaign::from_spec(file, &CampaignSpec::parse(file, &text2).unwrap()).unwrap();
    assert_eq!(c2.simulations.len(), 32);
    let s = c2
        .simulations
        .iter()
        .find(|s| s.name == "q-m3.3-s7-dt_safety0.1-modenone")
        .expect("named by its sweep values");
    assert_eq!(s.scene.numerics.dt_safety, 0.1);
    assert_eq!(
        s.scene.breakage.release.mode,
        dembreak::oedometer::config::ReleaseMode::None
    );

    // Variants: named sets applied together, one at a time, times the other lists.
    let text_v = format!(
        "{text}variants:\n  ref: {{}}\n  fast: {{numerics.dt_safety: 0.4, breakage.separation_steps: 50}}\n"
    );
    let cv = Campaign::from_spec(file, &CampaignSpec::parse(file, &text_v).unwrap()).unwrap();
    assert_eq!(cv.simulations.len(), 16);
    let fast = cv
        .simulations
        .iter()
        .find(|s| s.name == "sigma1-m10-s7-fast")
        .expect("named by its variant label");
    assert_eq!(fast.variant.as_deref(), Some("fast"));
    assert_eq!(fast.scene.numerics.dt_safety, 0.4);
    assert_eq!(fast.scene.breakage.separation_steps, 50);
    let reference = cv
        .simulations
        .iter()
        .find(|s| s.name == "sigma1-m10-s7-ref")
        .unwrap();
    let mut back = reference.scene.clone();
    back.seed = spec.base.seed;
    back.breakage.criterion = spec.base.breakage.criterion;
    back.breakage.weibull_modulus = spec.base.breakage.weibull_modulus;
    assert_eq!(back, spec.base, "an empty variant is the base");
    for (bad, what) in [
        ("  x: {numerics.dt_safty: 0.3}\n", "variants.x"),
        ("  x: {numerics.dt_safety: 3}\n", "must lie in (0, 1]"),
        ("  x: 0.3\n", "must be a mapping"),
        ("  x: {seed: 3}\n", "has its own list"),
        ("  x y: {}\n", "plain name"),
    ] {
        let t = format!("{text}variants:\n{bad}");
        let e = CampaignSpec::parse(file, &t)
            .and_then(|sp| Campaign::from_spec(file, &sp))
            .expect_err(bad)
            .to_string();
        assert!(e.contains(what), "{bad}: {e}");
    }

    // The hash follows the resolved values, not the formatting.
    let reformatted = text.replace("seeds: [1, 7]", "seeds:\n  - 1\n  - 7");
    let c3 = Campaign::from_spec(file, &CampaignSpec::parse(file, &reformatted).unwrap()).unwrap();
    assert_eq!(c3.hash(), c.hash());
    let changed = text.replace("max_stress: 2.0e6", "max_stress: 2.5e6");
    let c4 = Campaign::from_spec(file, &CampaignSpec::parse(file, &changed).unwrap()).unwrap();
    assert_ne!(c4.hash(), c.hash());
}

/// A setting added later does not change the hash of a campaign that leaves it at the value
/// every scene had before it, so a folder written by the earlier binary still resumes: the
/// hash below was printed by `dembreak validate` with the binary of 93cee9a, the last commit
/// before `numerics.sort_after_breakage`. Set to the other value, the setting changes the hash.
/// The campaign scales its fines, so `numerics.fines_impact_guard` (added later, on by default)
/// is set to false and `numerics.fines_inertia_max_factor` to null, the values of its runs
/// before them; at their defaults they change the hash, and without fines scaling they do not.
#[test]
fn a_setting_added_later_leaves_the_hash_of_a_campaign_without_it_unchanged() {
    let file = Path::new("hash-stability.yaml");
    let text = "name: hash-stability
base:
  sample:
    n_particles: 200
  numerics:
    density_scale: 100
    fines_inertia_diameter: 2.5e-4
    fines_impact_guard: false
    fines_inertia_max_factor: null
  stop:
    max_stress: 5.0e6
criteria: [q, p]
seeds: [1, 2]
weibull_moduli: [3.3]
";
    let hash = |t: &str| {
        Campaign::from_spec(file, &CampaignSpec::parse(file, t).unwrap())
            .unwrap()
            .hash()
    };
    assert_eq!(hash(text), "fnv1a64:e33eb1093903e9c0");
    let off = text.replace(
        "    density_scale: 100\n",
        "    density_scale: 100\n    sort_after_breakage: false\n",
    );
    assert_ne!(off, text);
    assert_eq!(hash(&off), "fnv1a64:e33eb1093903e9c0");
    let on = off.replace("sort_after_breakage: false", "sort_after_breakage: true");
    assert_ne!(hash(&on), "fnv1a64:e33eb1093903e9c0");
    let guarded = text.replace("    fines_impact_guard: false\n", "");
    let bounded = text.replace("    fines_inertia_max_factor: null\n", "");
    assert_ne!(hash(&bounded), "fnv1a64:e33eb1093903e9c0");
    assert_eq!(hash(&unscaled_of(&bounded)), hash(&unscaled_of(text)));
    assert_ne!(guarded, text);
    assert_ne!(hash(&guarded), "fnv1a64:e33eb1093903e9c0");
    assert_eq!(hash(&unscaled_of(&guarded)), hash(&unscaled_of(text)));
}

/// The campaign text without its fines scaling.
fn unscaled_of(t: &str) -> String {
    t.replace("    fines_inertia_diameter: 2.5e-4\n", "")
}

#[test]
fn bad_campaigns_are_rejected_before_anything_is_written() {
    let _g = serial();
    let dir = tmpdir("bad");
    let base = |rest: &str| tiny_campaign("bad", rest);
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "unknown_key",
            base("").replace("n_particles: 150", "n_partcles: 150"),
            vec!["base.sample.n_partcles", "unknown field", "`n_particles`"],
        ),
        (
            "unknown_top_key",
            base("seed: [1]\n"),
            vec!["unknown field `seed`", "`seeds`"],
        ),
        (
            "wrong_type",
            base("seeds: [1, abc]\n"),
            vec!["seeds[1]", "expected u64"],
        ),
        (
            "wrong_type_in_scene",
            base("").replace("separation_steps: 500", "separation_steps: 5.5"),
            vec!["base.breakage.separation_steps", "expected u64"],
        ),
        (
            "negative_modulus",
            base("weibull_moduli: [3.3, -2]\n"),
            vec!["weibull_moduli[1]", "> 0"],
        ),
        (
            "empty_seeds",
            base("seeds: []\n"),
            vec!["seeds", "empty list"],
        ),
        (
            "empty_sweep",
            base("sweep:\n  numerics.dt_safety: []\n"),
            vec!["sweep.numerics.dt_safety", "empty list"],
        ),
        (
            "unknown_criterion",
            base("criteria: [q, tau]\n"),
            vec!["criteria[1]", "tau", "`sigma1`", "`fmax`"],
        ),
        (
            "scene_validation",
            base("").replace(
                "stress_increment: 0.5e6",
                "stress_increment: 0.5e6\n    servo_gain: 2",
            ),
            vec!["base.loading.servo_gain", "(0, 1]"],
        ),
        (
            "impossible_void_ratio",
            base("").replace("n_particles: 150", "n_particles: 150\n    void_ratio: 0.1"),
            vec![
                "base.sample.void_ratio",
                "sample.void_ratio = 0.1",
                "densest packing of equal spheres",
            ],
        ),
        (
            "unknown_sweep_path",
            base("sweep:\n  numerics.dt_safty: [0.1]\n"),
            vec!["sweep.numerics.dt_safty", "allowed", "dt_safety"],
        ),
        (
            "invalid_sweep_value",
            base("sweep:\n  numerics.dt_safety: [0.1, 2]\n"),
            vec!["sweep.numerics.dt_safety[1]", "(0, 1]"],
        ),
        (
            "reserved_sweep_key",
            base("sweep:\n  breakage.criterion: [q]\n"),
            vec!["sweep.breakage.criterion", "criteria"],
        ),
        (
            "duplicate_names",
            base("seeds: [3, 3]\n"),
            vec!["q-m3.3-s3", "both named"],
        ),
    ];
    for (tag, text, needles) in &cases {
        let file = format!("{tag}.yaml");
        std::fs::write(dir.join(&file), text).unwrap();
        for args in [
            vec!["validate", file.as_str()],
            vec!["run", file.as_str(), "--out", "out"],
            vec!["run", file.as_str()],
        ] {
            let o = run_bin(&args, &dir);
            let err = stderr(&o);
            assert_eq!(o.status.code(), Some(2), "{tag} {args:?}: {err}");
            assert!(err.contains(&file), "{tag}: file not named: {err}");
            for n in needles {
                assert!(err.contains(n), "{tag}: {n:?} missing in: {err}");
            }
            assert!(!dir.join("out").exists(), "{tag}: out dir written");
            assert!(!dir.join("results").exists(), "{tag}: results/ written");
            assert!(!dir.join("runs").exists(), "{tag}: runs/ written");
        }
    }
    // And a good one validates, listing its simulations, still writing nothing.
    std::fs::write(dir.join("good.yaml"), base("criteria: [q, p]\n")).unwrap();
    let o = run_bin(&["validate", "good.yaml"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("2 simulations") && out.contains("q-m3.3-s1") && out.contains("p-m3.3-s1")
    );
    assert!(!dir.join("results").exists());
    std::fs::remove_dir_all(&dir).ok();
}

/// Every campaign file shipped in campaigns/ passes `validate` (which writes nothing), so an
/// edit that breaks one is caught here and not hours into a run.
#[test]
fn every_shipped_campaign_validates() {
    let _g = serial();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("campaigns");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "yaml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "campaign files: {files:?}");
    for f in &files {
        let o = run_bin(&["validate", f.to_str().unwrap()], &dir);
        assert!(
            o.status.success(),
            "{}: {}{}",
            f.display(),
            stdout(&o),
            stderr(&o)
        );
        assert!(stdout(&o).contains(": OK: campaign"), "{}", stdout(&o));
    }
}

/// Parses the plain log of a run: per simulation, the (N, sigma_v in MPa) of each stage line.
fn log_stages(log: &str) -> BTreeMap<String, Vec<(u64, f64)>> {
    let mut m: BTreeMap<String, Vec<(u64, f64)>> = BTreeMap::new();
    for line in log.lines() {
        let Some((_, rest)) = line.split_once("] ") else {
            continue;
        };
        let Some((name, text)) = rest.split_once(": ") else {
            continue;
        };
        if !text.starts_with("stage") {
            continue;
        }
        let words: Vec<&str> = text.split_whitespace().collect();
        let after = |key: &str| {
            let k = words.iter().position(|w| *w == key).expect(key);
            words[k + 1]
        };
        m.entry(name.to_string()).or_default().push((
            after("N").parse().unwrap(),
            after("sigma_v").parse().unwrap(),
        ));
    }
    m
}

/// Runs `scripts/NAME` with the project's Python on the HDF5 file `h5`, then `args`.
fn python_script(name: &str, h5: &Path, args: &[&str]) -> Output {
    pyenv::python()
        .arg(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("scripts")
                .join(name),
        )
        .arg(h5)
        .args(args)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .unwrap()
}

fn h5py_available() -> bool {
    pyenv::available("h5py, numpy")
}

/// Snapshot indices the schedule must give: 0, then each stage whose target reaches a new
/// multiple of the interval, and the last stage.
fn expected_snapshots(targets: &[f64], interval: f64) -> Vec<u32> {
    let mut out = vec![0u32];
    let mut prev = 0.0f64;
    for (i, &t) in targets.iter().enumerate() {
        let last = i + 1 == targets.len();
        if (t / interval + 1e-9).floor() > (prev / interval + 1e-9).floor() || last {
            out.push(out.len() as u32);
        }
        prev = t;
    }
    out
}

/// Checks a snapshot against the physics: the recomputed wall contacts carry the platen
/// stress, the particle stresses average to it, the size classes cover the particles.
fn check_snapshot_physics(s: &Snapshot, cylinder_diameter: f64) {
    let area = std::f64::consts::PI * 0.25 * cylinder_diameter * cylinder_diameter;
    let p = &s.particles;
    let c = &s.contacts;
    // Top platen = wall 1: its contact forces over the area give sigma_v (same positions and
    // the same Hertz law as the step that measured sigma_v).
    let top: f64 = (0..c.len())
        .filter(|&k| wall_index_of(c.pair[k][1]) == Some(1))
        .map(|k| c.normal_force[k])
        .sum();
    let rel = (top / area - s.sigma_v).abs() / s.sigma_v.abs().max(1.0);
    assert!(
        rel < 1e-9,
        "top wall forces {} Pa vs sigma_v {} Pa",
        top / area,
        s.sigma_v
    );
    // Volume average of sigma_zz over the particles = boundary stress, sigma_v A h, within
    // the equilibrium tolerances (bottom and top forces balance to the unbalanced force).
    let vs: f64 = p
        .radius
        .iter()
        .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
        .sum();
    let h = vs * (1.0 + s.void_ratio) / area;
    let szz: f64 = (0..p.len())
        .map(|i| 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3) * p.stress[i][5])
        .sum();
    let ratio = szz / (s.sigma_v * area * h);
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "sum V sigma_zz / (sigma_v A h) = {ratio}"
    );
    // Coordination counts every contact once per particle (pairs twice, walls once).
    let mut coord = vec![0u32; p.len()];
    let slot: BTreeMap<i64, usize> =
        p.id.iter()
            .enumerate()
            .map(|(k, &id)| (id as i64, k))
            .collect();
    for pair in &c.pair {
        coord[slot[&pair[0]]] += 1;
        if pair[1] >= 0 {
            coord[slot[&pair[1]]] += 1;
        }
    }
    assert_eq!(coord, p.coordination);
    // Size classes.
    let n: u64 = s.sizes.count.iter().sum();
    assert_eq!(n as usize, p.len());
    let mf: f64 = s.sizes.mass_fraction.iter().sum();
    assert!((mf - 1.0).abs() < 1e-12);
    // Characteristic stress <= strength for every unbroken particle at equilibrium (nothing
    // left to break when the stage was recorded).
    for i in 0..p.len() {
        assert!(
            p.char_stress[i] < p.strength[i],
            "particle {} unbroken above its strength",
            p.id[i]
        );
    }
}

#[test]
fn campaign_files_pass_the_h5py_checker() {
    let _g = serial();
    let dir = tmpdir("h5");
    let text = tiny_campaign("h5", "criteria: [q, fmax]\nseeds: [1]\n");
    std::fs::write(dir.join("c.yaml"), &text).unwrap();
    let t0 = Instant::now();
    let o = run_bin(&["run", "c.yaml", "--out", "out", "--threads", "2"], &dir);
    let log = stdout(&o);
    assert!(o.status.success(), "{log}\n{}", stderr(&o));
    println!("run: {:.1} s\n{log}", t0.elapsed().as_secs_f64());
    let out = dir.join("out");
    assert_eq!(
        std::fs::read_to_string(out.join("campaign.yaml")).unwrap(),
        text
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("manifest.json")).unwrap()).unwrap();
    let c = Campaign::from_spec(
        Path::new("c.yaml"),
        &CampaignSpec::parse(Path::new("c.yaml"), &text).unwrap(),
    )
    .unwrap();
    assert_eq!(manifest["hash"].as_str().unwrap(), c.hash());
    assert_eq!(manifest["simulations"].as_array().unwrap().len(), 2);
    let stages = log_stages(&log);
    let h5py = h5py_available();
    for sim in &c.simulations {
        let h5 = out.join(format!("{}.h5", sim.name));
        assert!(
            !out.join(format!("{}.ckpt", sim.name)).exists(),
            "checkpoint left"
        );
        assert!(
            !out.join(format!("{}.h5.d", sim.name)).exists(),
            "not consolidated"
        );
        let series = io::read_series(&h5).unwrap();
        let header = io::read_header(&h5).unwrap();
        let last = *series.last().unwrap();
        // The log's lines are the series rows.
        let logged = &stages[&sim.name];
        assert_eq!(logged.len(), series.len());
        for (row, (n, s)) in series.iter().zip(logged) {
            assert_eq!(row.n_particles, *n);
            assert!((row.sigma_v / 1e6 - s).abs() <= 0.0005 + 1e-9);
        }
        // Stress targets of 0.5 MPa up to 2 MPa: four stages within the stress tolerance.
        assert_eq!(series.len(), 4);
        for (k, r) in series.iter().enumerate() {
            let target = 0.5e6 * (k + 1) as f64;
            assert!(
                (r.sigma_v - target).abs() <= 0.01 * target,
                "stage {k}: {}",
                r.sigma_v
            );
        }
        assert!(
            last.n_broken > 0,
            "{}: no breakage in the tiny test",
            sim.name
        );
        assert_eq!(last.n_particles, 150 + last.n_broken);
        let targets: Vec<f64> = (1..=4).map(|k| 0.5e6 * k as f64).collect();
        let snaps = expected_snapshots(&targets, 1e6);
        assert_eq!(header.snapshots, snaps);
        let final_snap = io::read_snapshot(&h5, *snaps.last().unwrap()).unwrap();
        assert_eq!(final_snap.particles.len() as u64, last.n_particles);
        assert_eq!(final_snap.sigma_v, last.sigma_v);
        assert_eq!(final_snap.step, last.steps);
        check_snapshot_physics(&final_snap, 0.012);
        if h5py {
            let expect = serde_json::json!({
                "rtol": 1e-12,
                "status": "done",
                "stop_reason": "max_stress",
                "name": sim.name,
                "criterion": sim.criterion.name(),
                "attrs": {"seed": sim.seed, "weibull_modulus": sim.weibull_modulus},
                "series_rows": series.len(),
                "final": {"sigma_v": last.sigma_v, "n_particles": last.n_particles,
                          "n_broken": last.n_broken, "void_ratio": last.void_ratio},
                "snapshots": snaps,
                "snapshot_sizes": {snaps.last().unwrap().to_string():
                                   {"particles": last.n_particles}},
                "consolidated": true,
                "breakage_rows": last.n_broken
            });
            let o = python_script("check_h5.py", &h5, &["--expect-json", &expect.to_string()]);
            assert!(o.status.success(), "check_h5: {}{}", stdout(&o), stderr(&o));
            println!("{}", stdout(&o).trim());
            // The four criteria recomputed in Python from the stored stress tensors and
            // contact forces: the run's own one must equal the stored char_stress.
            let o = python_script("criteria_compare.py", &h5, &[]);
            let text = stdout(&o);
            println!("{}", text.trim());
            assert!(o.status.success(), "criteria_compare: {text}{}", stderr(&o));
            assert!(text.contains(&format!("self-check ({}", sim.criterion.name())));
            // One row per snapshot; the breakages between snapshots add up to the run's.
            let o = python_script("avalanches.py", &h5, &[]);
            let text = stdout(&o);
            println!("{}", text.trim());
            assert!(o.status.success(), "avalanches: {text}{}", stderr(&o));
            let rows: Vec<Vec<&str>> = text
                .lines()
                .skip(2)
                .map(|l| l.split_whitespace().collect())
                .collect();
            assert_eq!(rows.len(), snaps.len(), "{text}");
            let later: u64 = rows.iter().map(|r| r[5].parse::<u64>().unwrap()).sum();
            assert_eq!(later, last.n_broken, "{text}");
            // A grain gone from the next snapshot broke at least once in between.
            for r in &rows[..rows.len() - 1] {
                let (b, g) = (r[5].parse::<u64>().unwrap(), r[7].parse::<u64>().unwrap());
                assert!(g <= b && (b == 0) == (g == 0), "{text}");
            }
            assert_eq!(rows.last().unwrap()[7], "-", "{text}");
        }
    }
    // Status: every simulation done, with its stress and particle count.
    let o = run_bin(&["status", "out"], &dir);
    let st = stdout(&o);
    assert!(o.status.success());
    assert_eq!(st.matches(" done ").count(), 2, "{st}");
    assert!(st.contains("2 simulations: 2 done"), "{st}");

    // Running it again skips everything and changes nothing.
    let before: Vec<Vec<u8>> = c
        .simulations
        .iter()
        .map(|s| std::fs::read(out.join(format!("{}.h5", s.name))).unwrap())
        .collect();
    let o = run_bin(&["run", "c.yaml", "--out", "out", "--log"], &dir);
    assert!(o.status.success());
    assert!(stdout(&o).contains("2 finished before"), "{}", stdout(&o));
    for (s, b) in c.simulations.iter().zip(&before) {
        assert_eq!(
            &std::fs::read(out.join(format!("{}.h5", s.name))).unwrap(),
            b
        );
    }
    // A changed campaign is refused in that folder (nothing touched) unless --restart.
    std::fs::write(
        dir.join("c2.yaml"),
        text.replace("max_stress: 2.0e6", "max_stress: 1.0e6"),
    )
    .unwrap();
    let o = run_bin(&["run", "c2.yaml", "--out", "out"], &dir);
    assert_eq!(o.status.code(), Some(2));
    let err = stderr(&o);
    assert!(
        err.contains("different campaign") && err.contains("--restart"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("campaign.yaml")).unwrap(),
        text
    );
    let o = run_bin(
        &["run", "c2.yaml", "--out", "out", "--restart", "--log"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    for s in &c.simulations {
        let rows = io::read_series(&out.join(format!("{}.h5", s.name))).unwrap();
        assert_eq!(rows.len(), 2, "restarted to 1 MPa");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_failing_simulation_is_recorded_and_the_others_finish() {
    let _g = serial();
    let dir = tmpdir("fail");
    // Without the release of the fragments' overlap the full Hertz force of the overlap acts
    // at once, and with a step 2.5 times the default it throws a grain wholly through a wall
    // (deterministic for this sample).
    let text = tiny_campaign(
        "fail",
        "criteria: [q]\nsweep:\n  breakage.release.mode: [ramp, none]\n",
    )
    .replace(
        "    density_scale: 1000\n",
        "    density_scale: 1000\n    dt_safety: 0.5\n",
    );
    std::fs::write(dir.join("c.yaml"), &text).unwrap();
    let o = run_bin(
        &["run", "c.yaml", "--out", "out", "--threads", "2", "--log"],
        &dir,
    );
    let log = stdout(&o);
    println!("{log}");
    assert_eq!(o.status.code(), Some(1), "a failure gives exit status 1");
    let out = dir.join("out");
    let ok = out.join("q-m3.3-s1-moderamp.h5");
    let bad = out.join("q-m3.3-s1-modenone.h5");
    let h_ok = io::read_header(&ok).unwrap();
    let h_bad = io::read_header(&bad).unwrap();
    assert_eq!(h_ok.status, io::Status::Done);
    assert_eq!(h_bad.status, io::Status::Failed);
    assert_eq!(h_bad.stop_reason, "failed");
    assert!(
        h_bad.status_message.contains("escaped") || h_bad.status_message.contains("non-finite"),
        "{}",
        h_bad.status_message
    );
    assert!(h_bad.consolidated && !out.join("q-m3.3-s1-modenone.ckpt").exists());
    // The last good state is kept: a finite snapshot at the last recorded stage.
    let rows = io::read_series(&bad).unwrap();
    let last_snap = *h_bad.snapshots.last().expect("a snapshot kept");
    let s = io::read_snapshot(&bad, last_snap).unwrap();
    assert!(s.particles.position.iter().flatten().all(|x| x.is_finite()));
    match rows.last() {
        Some(r) => assert_eq!(s.step, r.steps, "snapshot of the last good stage"),
        None => assert_eq!(last_snap, 0),
    }
    let o = run_bin(&["status", "out"], &dir);
    let st = stdout(&o);
    assert!(
        st.contains("failed") && st.contains(&h_bad.status_message),
        "{st}"
    );
    assert!(st.contains("1 done, 1 failed"), "{st}");
    std::fs::remove_dir_all(&dir).ok();
}

fn ckpt_inodes(dir: &Path) -> Vec<(String, u64)> {
    use std::os::unix::fs::MetadataExt;
    let mut v = Vec::new();
    if let Ok(rd) = std::fs::read_dir(dir) {
        for e in rd.flatten() {
            let name = e.file_name().to_string_lossy().into_owned();
            if name.ends_with(".ckpt") {
                if let Ok(m) = e.metadata() {
                    v.push((name, m.ino()));
                }
            }
        }
    }
    v
}

/// Starts a run, waits until `ready` says so (polling the output folder), kills it with
/// SIGKILL. Returns false if the process ended by itself first.
fn kill_when(mut cmd: Command, mut ready: impl FnMut() -> bool) -> bool {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    loop {
        if ready() {
            child.kill().unwrap();
            child.wait().unwrap();
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "run did not reach the kill point"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn series_without_wall(rows: &[SeriesRow]) -> Vec<SeriesRow> {
    rows.iter()
        .map(|r| SeriesRow { wall_s: 0.0, ..*r })
        .collect()
}

#[test]
fn killed_campaign_resumes_to_the_uninterrupted_result() {
    let _g = serial();
    let dir = tmpdir("resume");
    let text = tiny_campaign("resume", "criteria: [q, fmax]\nseeds: [1]\n");
    std::fs::write(dir.join("c.yaml"), &text).unwrap();
    let o = run_bin(
        &["run", "c.yaml", "--out", "ref", "--threads", "2", "--log"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));

    let out = dir.join("out");
    // Kill 1: as soon as the first checkpoint exists (right after a sample preparation).
    let mut cmd = bin();
    cmd.args(["run", "c.yaml", "--out", "out", "--threads", "2", "--log"])
        .current_dir(&dir);
    assert!(
        kill_when(cmd, || !ckpt_inodes(&out).is_empty()),
        "finished before kill 1"
    );
    let st = stdout(&run_bin(&["status", "out"], &dir));
    assert!(st.contains("interrupted"), "{st}");

    // Kill 2: resume, and kill once two further checkpoints of one simulation were written.
    let mut seen: BTreeMap<String, std::collections::BTreeSet<u64>> = BTreeMap::new();
    let mut cmd = bin();
    cmd.args(["resume", "out", "--threads", "2", "--log"])
        .current_dir(&dir);
    let start = ckpt_inodes(&out);
    for (n, ino) in &start {
        seen.entry(n.clone()).or_default().insert(*ino);
    }
    let killed = kill_when(cmd, || {
        for (n, ino) in ckpt_inodes(&out) {
            seen.entry(n).or_default().insert(ino);
        }
        seen.values().any(|s| s.len() >= 3)
    });
    assert!(killed, "finished before kill 2");
    let st = stdout(&run_bin(&["status", "out"], &dir));
    println!("after kill 2:\n{st}");
    assert!(st.contains("interrupted"), "{st}");

    // Resume to the end.
    let o = run_bin(&["resume", "out", "--threads", "2", "--log"], &dir);
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    let c = Campaign::from_spec(
        Path::new("c.yaml"),
        &CampaignSpec::parse(Path::new("c.yaml"), &text).unwrap(),
    )
    .unwrap();
    for sim in &c.simulations {
        let a = dir.join("ref").join(format!("{}.h5", sim.name));
        let b = out.join(format!("{}.h5", sim.name));
        assert!(!out.join(format!("{}.ckpt", sim.name)).exists());
        let (ha, hb) = (io::read_header(&a).unwrap(), io::read_header(&b).unwrap());
        assert_eq!(hb.status, io::Status::Done);
        assert_eq!(ha.stop_reason, hb.stop_reason);
        assert_eq!(ha.snapshots, hb.snapshots);
        let (sa, sb) = (io::read_series(&a).unwrap(), io::read_series(&b).unwrap());
        assert!(!sa.is_empty());
        // Bit for bit (Debug prints the shortest representation that round-trips).
        assert_eq!(
            format!("{:?}", series_without_wall(&sa)),
            format!("{:?}", series_without_wall(&sb)),
            "{}: series differ",
            sim.name
        );
        // The breakage record too, row for row (NaN partner diameters compare through Debug).
        let (ba, bb) = (
            io::read_breakage(&a).unwrap(),
            io::read_breakage(&b).unwrap(),
        );
        assert_eq!(ba.len() as u64, sa.last().unwrap().n_broken, "{}", sim.name);
        assert_eq!(
            format!("{ba:?}"),
            format!("{bb:?}"),
            "{}: breakage records differ",
            sim.name
        );
        for &k in &ha.snapshots {
            let (pa, pb) = (
                io::read_snapshot(&a, k).unwrap(),
                io::read_snapshot(&b, k).unwrap(),
            );
            assert_eq!(
                format!("{pa:?}"),
                format!("{pb:?}"),
                "{}: snapshot {k} differs",
                sim.name
            );
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn sim_command_prints_each_stage_and_writes_hdf5() {
    let _g = serial();
    let dir = tmpdir("sim");
    // The scene schema is the campaign's base, with seed and criterion inside it.
    let scene: String = TINY_BASE
        .lines()
        .skip(1)
        .map(|l| format!("{}\n", l.strip_prefix("  ").unwrap_or(l)))
        .collect::<String>()
        .replace("max_stress: 2.0e6", "max_stress: 1.0e6")
        + "seed: 1\n";
    let scene = scene.replace(
        "fmax_strength: 10.0e6",
        "fmax_strength: 10.0e6\n  criterion: sigma1",
    );
    std::fs::write(dir.join("one.yaml"), &scene).unwrap();
    let o = run_bin(&["sim", "one.yaml", "--out", "o", "--threads", "1"], &dir);
    let log = stdout(&o);
    assert!(o.status.success(), "{log}{}", stderr(&o));
    let stages = log_stages(&log);
    let lines = &stages["one"];
    assert_eq!(lines.len(), 2, "{log}");
    assert!(log.contains(" e 0.") && log.contains("broken"), "{log}");
    let h5 = dir.join("o/one.h5");
    let rows = io::read_series(&h5).unwrap();
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[1].n_particles, lines[1].0);
    assert_eq!(io::read_header(&h5).unwrap().info.criterion, "sigma1");
    // output.particles / output.contacts = false: zero rows, the size classes still cover
    // every particle.
    let lean = scene
        .replace("max_stress: 1.0e6", "max_stress: 0.5e6")
        .replace(
            "snapshot_interval: 1.0e6",
            "snapshot_interval: 1.0e6\n  particles: false\n  contacts: false",
        );
    std::fs::write(dir.join("lean.yaml"), &lean).unwrap();
    let o = run_bin(&["sim", "lean.yaml", "--out", "o", "--threads", "1"], &dir);
    assert!(o.status.success(), "{}{}", stdout(&o), stderr(&o));
    let h5 = dir.join("o/lean.h5");
    let rows = io::read_series(&h5).unwrap();
    let header = io::read_header(&h5).unwrap();
    assert_eq!(header.snapshots, vec![0, 1]);
    let s = io::read_snapshot(&h5, 1).unwrap();
    assert!(s.particles.is_empty() && s.contacts.is_empty());
    assert_eq!(s.sizes.count.iter().sum::<u64>(), rows[0].n_particles);
    if h5py_available() {
        let o = pyenv::python()
            .arg(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/check_h5.py"))
            .arg(&h5)
            .env("HDF5_USE_FILE_LOCKING", "FALSE")
            .output()
            .unwrap();
        assert!(o.status.success(), "check_h5: {}{}", stdout(&o), stderr(&o));
    }
    // A bad scene file: key path in the message, nothing run.
    std::fs::write(dir.join("bad.yaml"), "sample:\n  diameter: -1\n").unwrap();
    let o = run_bin(&["sim", "bad.yaml"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("sample.diameter"), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_extended_campaign_continues_under_its_new_stop_limits() {
    let _g = serial();
    let dir = tmpdir("extend");
    let big = tiny_campaign("extend", "criteria: [fmax]\n");
    let small = big.replace("max_stress: 2.0e6", "max_stress: 1.0e6");
    assert_ne!(big, small);
    std::fs::write(dir.join("big.yaml"), &big).unwrap();
    std::fs::write(dir.join("small.yaml"), &small).unwrap();
    let o = run_bin(&["run", "big.yaml", "--out", "ref", "--log"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));

    // Start the 1 MPa campaign and kill it after its first checkpoint: unfinished.
    let out = dir.join("out");
    let mut cmd = bin();
    cmd.args(["run", "small.yaml", "--out", "out", "--log"])
        .current_dir(&dir);
    assert!(
        kill_when(cmd, || !ckpt_inodes(&out).is_empty()),
        "finished before the kill"
    );
    // The 2 MPa campaign is refused there without --extend ...
    let o = run_bin(&["run", "big.yaml", "--out", "out"], &dir);
    assert_eq!(o.status.code(), Some(2), "{}", stdout(&o));
    assert!(stderr(&o).contains("--extend"), "{}", stderr(&o));
    // ... and with --extend when anything but the stop limits changed (named in the error).
    let other = big.replace("stress_increment: 0.5e6", "stress_increment: 0.25e6");
    std::fs::write(dir.join("other.yaml"), &other).unwrap();
    let o = run_bin(&["run", "other.yaml", "--out", "out", "--extend"], &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("loading.stress_increment"),
        "{}",
        stderr(&o)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("campaign.yaml")).unwrap(),
        small
    );
    // Extended: the result is the uninterrupted 2 MPa run, bit for bit.
    let o = run_bin(
        &["run", "big.yaml", "--out", "out", "--extend", "--log"],
        &dir,
    );
    assert!(o.status.success(), "{}\n{}", stdout(&o), stderr(&o));
    assert!(
        stdout(&o).contains("resumed from checkpoint"),
        "{}",
        stdout(&o)
    );
    assert_eq!(
        std::fs::read_to_string(out.join("campaign.yaml")).unwrap(),
        big
    );
    let name = "fmax-m3.3-s1.h5";
    let (a, b) = (dir.join("ref").join(name), out.join(name));
    let (sa, sb) = (io::read_series(&a).unwrap(), io::read_series(&b).unwrap());
    assert_eq!(sa.len(), 4, "four 0.5 MPa stages to 2 MPa");
    assert_eq!(
        format!("{:?}", series_without_wall(&sa)),
        format!("{:?}", series_without_wall(&sb))
    );
    let (ha, hb) = (io::read_header(&a).unwrap(), io::read_header(&b).unwrap());
    assert_eq!(ha.snapshots, hb.snapshots);
    assert_eq!(
        ha.info.config_yaml, hb.info.config_yaml,
        "the new limits are recorded"
    );
    assert_eq!(hb.status, io::Status::Done);

    // A simulation that finished under the earlier limits is kept, and said so.
    let o = run_bin(&["run", "small.yaml", "--out", "done", "--log"], &dir);
    assert!(o.status.success(), "{}", stderr(&o));
    let before = std::fs::read(dir.join("done").join(name)).unwrap();
    let o = run_bin(
        &["run", "big.yaml", "--out", "done", "--extend", "--log"],
        &dir,
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("not continued"), "{}", stdout(&o));
    assert_eq!(std::fs::read(dir.join("done").join(name)).unwrap(), before);
    std::fs::remove_dir_all(&dir).ok();
}

/// A folder written by a dembreak that resolves the same campaign file to other scenes (its
/// manifest's hash is not what this binary makes of the folder's own campaign.yaml) is
/// refused with that reason, also under --extend; --restart takes it.
#[test]
fn a_folder_whose_campaign_another_binary_resolved_differently_is_refused_with_that_reason() {
    use dembreak::campaign::runner::check_folder;
    use dembreak::campaign::{Manifest, CAMPAIGN_COPY, MANIFEST};
    let dir = crate::common::scratch("campaign", "other-binary");
    let text = "name: other-binary
base:
  sample:
    n_particles: 100
criteria: [q]
seeds: [1]
weibull_moduli: [3.3]
";
    let file = dir.join("c.yaml");
    std::fs::write(&file, text).unwrap();
    let c = Campaign::load(&file).unwrap().0;
    std::fs::write(dir.join(CAMPAIGN_COPY), text).unwrap();
    let mut m = Manifest::of(&c);
    m.hash = "fnv1a64:0123456789abcdef".into();
    std::fs::write(dir.join(MANIFEST), serde_json::to_string(&m).unwrap()).unwrap();
    for extend in [false, true] {
        let e = check_folder(&c, &dir, false, extend)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("resolves the folder's campaign.yaml to other scenes")
                && e.contains("fnv1a64:0123456789abcdef")
                && e.contains(&c.hash()),
            "{e}"
        );
    }
    assert!(check_folder(&c, &dir, true, false).is_ok());
    // The manifest this binary writes is accepted.
    std::fs::write(
        dir.join(MANIFEST),
        serde_json::to_string(&Manifest::of(&c)).unwrap(),
    )
    .unwrap();
    assert!(check_folder(&c, &dir, false, false).is_ok());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_criterion_s_stop_limits_apply_to_its_simulations_alone_and_conflicts_are_refused() {
    let file = Path::new("stop-by-criterion.yaml");
    let text = |extra: &str| {
        format!(
            "name: stop-by-criterion
base:
  sample:
    n_particles: 200
  stop:
    max_stress: 45.0e6
criteria: [q, p]
seeds: [1, 2]
weibull_moduli: [3.3]
{extra}"
        )
    };
    let expand =
        |t: &str| CampaignSpec::parse(file, t).and_then(|spec| Campaign::from_spec(file, &spec));
    let c = expand(&text(
        "stop_by_criterion:\n  p: {max_stress: 20.0e6, max_particles: 9000}\n",
    ))
    .unwrap();
    for s in &c.simulations {
        let (stress, particles) = if s.criterion.name() == "p" {
            (20.0e6, 9000)
        } else {
            (
                45.0e6,
                dembreak::oedometer::SceneConfig::default()
                    .stop
                    .max_particles,
            )
        };
        assert_eq!(s.scene.stop.max_stress, stress, "{}", s.name);
        assert_eq!(s.scene.stop.max_particles, particles, "{}", s.name);
    }
    // The names and the other simulations are those without it.
    let plain = expand(&text("")).unwrap();
    let names = |c: &Campaign| {
        c.simulations
            .iter()
            .map(|s| s.name.clone())
            .collect::<Vec<_>>()
    };
    assert_eq!(names(&c), names(&plain));
    assert_eq!(c.simulations[0].scene, plain.simulations[0].scene);
    let refused = |extra: &str, path: &str, words: &str| {
        let e = expand(&text(extra)).unwrap_err();
        assert_eq!(e.path, path, "{e}");
        assert!(e.to_string().contains(words), "{e}");
    };
    refused(
        "stop_by_criterion:\n  sigma1: {max_stress: 2.0e7}\n",
        "stop_by_criterion",
        "one of the campaign's criteria (q, p)",
    );
    refused(
        "stop_by_criterion:\n  p: {max_strss: 2.0e7}\n",
        "stop_by_criterion.p",
        "max_strss",
    );
    refused(
        "stop_by_criterion:\n  p: {max_stress: -1.0}\n",
        "stop_by_criterion.p",
        "not allowed",
    );
    refused(
        "variants:\n  low: {stop.max_stress: 3.0e7}\nstop_by_criterion:\n  p: {max_stress: 2.0e7}\n",
        "stop_by_criterion.p.max_stress",
        "also set by variant low",
    );
}
