//! HDF5 output of a simulation: exact round trip, the h5py checker, consolidation and crash
//! safety (leftover temporary files, and a writer process killed with SIGKILL at arbitrary
//! moments).
//!
//! The files live in the system temporary folder while the tests run from the package root,
//! so every read through an external link checks that the link resolves against the main
//! file's folder, not the working directory (h5py is run from `/` for the same reason).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use dembreak::io::{
    read_header, read_series, read_snapshot, read_snapshot_file, wall_contact_id, wall_index_of,
    ContactSnapshot, ParticleSnapshot, RunInfo, SeriesRow, SimulationFile, SizeClasses, Snapshot,
    Status, NO_PARENT,
};

// The tests of this module that write files or spawn processes (python, the killed writer)
// hold the shared lock `serial()`: see `crate::common` for why.
use crate::common::{python as pyenv, serial};

/// A fresh, empty scratch folder for one test.
fn scratch(test: &str) -> PathBuf {
    crate::common::scratch("io", test)
}

/// Deterministic pseudo-random numbers in [0, 1) (splitmix64).
struct Rng(u64);

impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic but self-consistent snapshot with `n` particles, `m` contacts (the first one
/// with a wall) and size classes covering all particles. Entirely determined by
/// (index, step, n, m).
fn synthetic_snapshot(index: u32, step: u64, n: usize, m: usize) -> Snapshot {
    let mut rng = Rng(step.wrapping_mul(1_000_003) ^ u64::from(index));
    let v3 = |rng: &mut Rng, s: f64| [0.0; 3].map(|_: f64| s * (rng.uniform() - 0.5));
    let id: Vec<u64> = (0..n as u64).map(|i| 3 * i + 7).collect();
    let generation: Vec<u32> = (0..n).map(|i| (i % 3) as u32).collect();
    let parent = generation
        .iter()
        .enumerate()
        .map(|(i, &g)| if g == 0 { NO_PARENT } else { 1000 + i as u64 })
        .collect();
    let radius: Vec<f64> = generation
        .iter()
        .map(|&g| 1e-3 * 0.5f64.powi(g as i32) * (1.0 + 0.01 * rng.uniform()))
        .collect();
    let mut strength: Vec<f64> = (0..n).map(|_| 30e6 * (1.0 + rng.uniform())).collect();
    if n > 1 {
        strength[1] = f64::INFINITY; // an unbreakable particle
    }
    let particles = ParticleSnapshot {
        position: (0..n).map(|_| v3(&mut rng, 0.01)).collect(),
        velocity: (0..n).map(|_| v3(&mut rng, 1e-3)).collect(),
        stress: (0..n)
            .map(|_| [0.0; 6].map(|_: f64| 1e6 * rng.uniform()))
            .collect(),
        char_stress: (0..n).map(|_| 5e6 * rng.uniform()).collect(),
        coordination: (0..n).map(|i| (i % 7) as u32).collect(),
        id: id.clone(),
        radius,
        strength,
        parent,
        generation,
    };
    let contacts = ContactSnapshot {
        pair: (0..m)
            .map(|k| {
                let a = id[k % n] as i64;
                let b = if k == 0 {
                    wall_contact_id(1)
                } else {
                    id[(k * 5 + 1) % n] as i64
                };
                [a, b]
            })
            .collect(),
        normal_force: (0..m).map(|_| 10.0 * rng.uniform()).collect(),
        force: (0..m).map(|_| v3(&mut rng, 20.0)).collect(),
        overlap: (0..m).map(|_| 1e-6 * rng.uniform()).collect(),
    };
    // Size classes = generations (class g holds the particles of generation g).
    let k = 3.min(n);
    let count: Vec<u64> = (0..k)
        .map(|g| (0..n).filter(|i| i % 3 == g).count() as u64)
        .collect();
    let mass: Vec<f64> = (0..k)
        .map(|g| count[g] as f64 * 0.125f64.powi(g as i32))
        .collect();
    let total: f64 = mass.iter().sum();
    let sizes = SizeClasses {
        diameter: (0..k).map(|g| 2e-3 * 0.5f64.powi(g as i32)).collect(),
        count: count.clone(),
        mass_fraction: mass.iter().map(|x| x / total).collect(),
        mean_coordination: (0..k).map(|_| 6.0 * rng.uniform()).collect(),
        // The last class carries no load: no mean characteristic stress.
        mean_char_stress: (0..k)
            .map(|g| {
                if g + 1 == k && k > 1 {
                    f64::NAN
                } else {
                    4e6 * rng.uniform()
                }
            })
            .collect(),
        mean_strength: (0..k).map(|_| 40e6 * rng.uniform()).collect(),
    };
    Snapshot {
        index,
        sigma_v: 1e5 * f64::from(index + 1),
        void_ratio: 0.8 - 0.01 * f64::from(index),
        void_ratio_nominal: 0.81 - 0.01 * f64::from(index),
        height: 0.02 - 1e-4 * f64::from(index),
        cylinder_radius: 0.01,
        step,
        time: step as f64 * 1e-7,
        particles,
        contacts,
        sizes,
    }
}

/// Series row `i` of a synthetic run.
fn synthetic_row(i: usize) -> SeriesRow {
    let x = i as f64;
    SeriesRow {
        sigma_v: 1e5 * (x + 1.0) + 0.123,
        void_ratio: 0.8 - 0.01 * x,
        void_ratio_nominal: 0.81 - 0.01 * x,
        equilibrium: i % 5 != 3,
        axial_strain: 0.004 * x,
        n_particles: 857 + 3 * i as u64,
        n_broken: i as u64,
        mean_coordination: 4.5 + 0.1 * x,
        work_per_solid_volume: 1.5e3 * x * x,
        surface_area: 2.1e-2 + 1e-5 * x,
        time: 1e-3 * x,
        steps: 10_000 * i as u64,
        wall_s: 0.25 * x + 1e-9,
    }
}

fn run_info(name: &str) -> RunInfo {
    // A long configuration (> 64 KiB, beyond the compact attribute limit) with non-ASCII text.
    let mut yaml = String::from("# résumé: σ_v in Pa\nname: test\n");
    while yaml.len() < 100_000 {
        yaml.push_str(&format!(
            "key_{}: {}\n",
            yaml.len(),
            yaml.len() as f64 * 0.5
        ));
    }
    RunInfo {
        name: name.to_owned(),
        criterion: "octahedral".to_owned(),
        seed: u64::MAX - 12345, // above i64::MAX: must survive as u64
        weibull_modulus: 3.1,
        config_yaml: yaml,
    }
}

/// Exact comparison (bit for bit, NaN included): `{:?}` of f64 is a round-trip format.
fn assert_same<T: std::fmt::Debug>(got: &T, want: &T, what: &str) {
    let (g, w) = (format!("{got:?}"), format!("{want:?}"));
    assert!(g == w, "{what} differs after the round trip");
}

fn h5py_available() -> bool {
    pyenv::available("h5py, numpy")
}

/// Runs scripts/check_h5.py on `file` from working directory `cwd` (to check that relative
/// external links resolve against the main file's folder, not the working directory).
fn check_with_h5py(file: &Path, expect: &serde_json::Value, cwd: &Path) -> (bool, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_h5.py");
    let out = pyenv::python()
        .arg(&script)
        .arg(file)
        .arg("--expect-json")
        .arg(expect.to_string())
        .current_dir(cwd)
        .output()
        .expect("running scripts/python");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[test]
fn round_trip_linked_then_consolidated() {
    let _serial = serial();
    let dir = scratch("roundtrip");
    let info = run_info("run_a");
    let mut sim = SimulationFile::create(&dir, info.clone()).unwrap();
    let main = sim.main_path();
    assert_eq!(main, dir.join("run_a.h5"));

    let rows: Vec<SeriesRow> = (0..3).map(synthetic_row).collect();
    sim.write_main(&rows[..1], Status::Running, "", "").unwrap();
    let snap0 = synthetic_snapshot(0, 1000, 40, 25);
    sim.write_snapshot(&snap0).unwrap();
    sim.write_main(&rows[..2], Status::Running, "", "").unwrap();
    // Zero contacts and a single particle (one size class).
    let snap1 = synthetic_snapshot(1, 20_000, 1, 0);
    assert!(snap1.contacts.is_empty());
    sim.write_snapshot(&snap1).unwrap();
    sim.write_main(&rows, Status::Done, "reached 2 MPa", "target_stress")
        .unwrap();
    assert!(sim.snapshot_path(1).is_file());

    let check = |consolidated: bool| {
        let header = read_header(&main).unwrap();
        assert_eq!(header.info, info);
        assert_eq!(header.format_version, 1);
        assert_eq!(header.dembreak_version, env!("CARGO_PKG_VERSION"));
        assert_eq!(header.status, Status::Done);
        assert_eq!(header.status_message, "reached 2 MPa");
        assert_eq!(header.stop_reason, "target_stress");
        assert_eq!(header.snapshots, vec![0, 1]);
        assert_eq!(header.consolidated, consolidated);
        assert_eq!(read_series(&main).unwrap(), rows);
        assert_same(&read_snapshot(&main, 0).unwrap(), &snap0, "snapshot 0");
        assert_same(&read_snapshot(&main, 1).unwrap(), &snap1, "snapshot 1");
        assert!(read_snapshot(&main, 2).is_err());
    };
    check(false);
    assert_same(
        &read_snapshot_file(&sim.snapshot_path(0)).unwrap(),
        &snap0,
        "snapshot file 0",
    );
    assert_eq!(wall_index_of(snap0.contacts.pair[0][1]), Some(1));
    assert_eq!(wall_index_of(snap0.contacts.pair[0][0]), None);

    let mut expect = serde_json::json!({
        "rtol": 0.0,
        "status": "done",
        "stop_reason": "target_stress",
        "attrs": {"name": "run_a", "criterion": "octahedral", "seed": u64::MAX - 12345,
                  "weibull_modulus": 3.1},
        "series_rows": 3,
        "final": {"sigma_v": rows[2].sigma_v, "n_particles": rows[2].n_particles,
                  "n_broken": rows[2].n_broken, "wall_s": rows[2].wall_s},
        "snapshots": [0, 1],
        "snapshot_sizes": {"0": {"particles": 40, "contacts": 25, "sizes": 3},
                           "1": {"particles": 1, "contacts": 0, "sizes": 1}},
        "consolidated": false,
    });
    let python = h5py_available();
    if python {
        // From another working directory: the external links must still resolve.
        let (ok, text) = check_with_h5py(&main, &expect, Path::new("/"));
        println!("{text}");
        assert!(ok, "check_h5.py failed on the linked layout:\n{text}");
        // The checker must be able to fail: a wrong expectation is reported.
        let mut wrong = expect.clone();
        wrong["final"]["n_particles"] = serde_json::json!(rows[2].n_particles + 1);
        let (ok, text) = check_with_h5py(&main, &wrong, Path::new("/"));
        assert!(
            !ok && text.contains("n_particles"),
            "checker missed a wrong value:\n{text}"
        );
    }

    let side = sim.side_dir();
    let path = sim.consolidate().unwrap();
    assert_eq!(path, main);
    assert!(!side.exists(), "the side folder must be removed");
    check(true);
    if python {
        expect["consolidated"] = serde_json::json!(true);
        let (ok, text) = check_with_h5py(&main, &expect, &dir);
        println!("{text}");
        assert!(ok, "check_h5.py failed on the consolidated file:\n{text}");
    }
    // A finished (consolidated) run cannot be continued.
    assert!(SimulationFile::open_existing(&main).is_err());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn interrupted_snapshot_write_leaves_run_readable() {
    let _serial = serial();
    let dir = scratch("interrupted");
    let mut sim = SimulationFile::create(&dir, run_info("run_b")).unwrap();
    let main = sim.main_path();
    let rows: Vec<SeriesRow> = (0..2).map(synthetic_row).collect();
    let snap0 = synthetic_snapshot(0, 500, 30, 12);
    sim.write_snapshot(&snap0).unwrap();
    sim.write_main(&rows, Status::Running, "", "").unwrap();

    // A writer killed while writing snapshot 1 and the next main file leaves half-written
    // temporary files behind (here: truncated copies of complete files).
    let snap_bytes = std::fs::read(sim.snapshot_path(0)).unwrap();
    let main_bytes = std::fs::read(&main).unwrap();
    let snap_tmp = sim.side_dir().join(".snap-0001.h5.tmp");
    let main_tmp = dir.join(".run_b.h5.tmp");
    std::fs::write(&snap_tmp, &snap_bytes[..snap_bytes.len() / 2]).unwrap();
    std::fs::write(&main_tmp, &main_bytes[..main_bytes.len() / 3]).unwrap();

    let header = read_header(&main).unwrap();
    assert_eq!(header.snapshots, vec![0]);
    assert_eq!(header.status, Status::Running);
    assert_eq!(read_series(&main).unwrap(), rows);
    assert_same(&read_snapshot(&main, 0).unwrap(), &snap0, "snapshot 0");
    assert!(read_snapshot(&main, 1).is_err());
    assert!(
        read_snapshot_file(&snap_tmp).is_err(),
        "the truncated file is unreadable"
    );
    if h5py_available() {
        let expect = serde_json::json!({"status": "running", "series_rows": 2,
                                        "snapshots": [0], "consolidated": false});
        let (ok, text) = check_with_h5py(&main, &expect, Path::new("/"));
        println!("{text}");
        assert!(ok, "check_h5.py failed after an interrupted write:\n{text}");
    }

    // Resuming removes the leftovers and continues.
    let mut sim = SimulationFile::open_existing(&main).unwrap();
    assert!(!snap_tmp.exists() && !main_tmp.exists());
    assert_eq!(sim.series(), &rows[..]);
    assert_eq!(sim.snapshot_indices(), vec![0]);
    let snap1 = synthetic_snapshot(1, 900, 33, 0);
    sim.write_snapshot(&snap1).unwrap();
    assert_eq!(read_header(&main).unwrap().snapshots, vec![0, 1]);
    assert_same(&read_snapshot(&main, 1).unwrap(), &snap1, "snapshot 1");
    assert_eq!(
        read_series(&main).unwrap(),
        rows,
        "series kept by write_snapshot"
    );

    // A fresh run of the same name replaces the file and drops the old snapshots.
    let sim = SimulationFile::create(&dir, run_info("run_b")).unwrap();
    assert!(!sim.side_dir().exists());
    let header = read_header(&main).unwrap();
    assert!(header.snapshots.is_empty());
    assert!(read_series(&main).unwrap().is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn invalid_input_is_rejected() {
    let _serial = serial();
    let dir = scratch("invalid");
    for bad in ["", "a/b", "..", "x\0y"] {
        assert!(
            SimulationFile::create(&dir, run_info(bad)).is_err(),
            "name {bad:?}"
        );
    }
    let mut sim = SimulationFile::create(&dir, run_info("run_c")).unwrap();
    let mut snap = synthetic_snapshot(0, 1, 10, 4);
    snap.particles.radius.pop();
    let err = sim.write_snapshot(&snap).unwrap_err();
    assert!(err.message.contains("radius"), "{err}");
    assert!(read_header(&sim.main_path()).unwrap().snapshots.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// SIGKILL test: this test binary re-runs itself as a writer process that the test kills.
// ---------------------------------------------------------------------------------------

const CHILD_ENV: &str = "DEMBREAK_IO_KILL_TEST_DIR";
const KILL_SNAPSHOT_SLOTS: u32 = 5;

/// Particles and contacts of the snapshot written at stage `k` of the killed writer.
fn kill_test_sizes(k: u64) -> (usize, usize) {
    (300 + (k % 17) as usize * 20, (k % 3) as usize * 400)
}

/// Writer process of `sigkill_never_leaves_a_broken_file` (does nothing in a normal test run):
/// resumes the run if it exists, then forever appends a series row and writes a snapshot
/// (slot k mod 5, so that snapshots are also replaced).
#[test]
fn kill_test_writer_process() {
    let Some(dir) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let dir = PathBuf::from(dir);
    let main = dir.join("killed.h5");
    let mut sim = if main.exists() {
        SimulationFile::open_existing(&main).unwrap()
    } else {
        SimulationFile::create(&dir, run_info("killed")).unwrap()
    };
    let mut rows = sim.series().to_vec();
    loop {
        let k = rows.len() as u64;
        rows.push(synthetic_row(k as usize));
        let (n, m) = kill_test_sizes(k);
        sim.write_snapshot(&synthetic_snapshot(
            (k % u64::from(KILL_SNAPSHOT_SLOTS)) as u32,
            k,
            n,
            m,
        ))
        .unwrap();
        sim.write_main(&rows, Status::Running, "", "").unwrap();
    }
}

#[test]
fn sigkill_never_leaves_a_broken_file() {
    let _serial = serial();
    let dir = scratch("sigkill");
    let main = dir.join("killed.h5");
    let exe = std::env::current_exe().unwrap();
    // Kill delays, ms: spread so that kills land in every phase of the writes.
    let delays = [90u64, 140, 230, 115, 310, 170, 260, 125, 380, 200, 155, 290];
    let mut last_rows = 0;
    let mut verified_snapshots = 0;
    let start = Instant::now();
    // At least one pass over the delays, then more (up to 60 kills) on a slow disk until the
    // writer has recorded 10 stages.
    let mut round = 0;
    while round < delays.len() || (last_rows < 10 && round < 60) {
        let delay = delays[round % delays.len()];
        round += 1;
        let mut child = Command::new(&exe)
            .args([
                "--exact",
                "io_hdf5::kill_test_writer_process",
                "--nocapture",
                "--test-threads=1",
            ])
            .env(CHILD_ENV, &dir)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(Duration::from_millis(delay));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();

        if !main.exists() {
            assert_eq!(last_rows, 0, "round {round}: the main file disappeared");
            continue;
        }
        let header = read_header(&main).unwrap_or_else(|e| panic!("round {round}: {e}"));
        let rows = read_series(&main).unwrap_or_else(|e| panic!("round {round}: {e}"));
        assert!(rows.len() >= last_rows, "round {round}: series went back");
        for (i, row) in rows.iter().enumerate() {
            assert_eq!(*row, synthetic_row(i), "round {round}: row {i}");
        }
        last_rows = rows.len();
        for &index in &header.snapshots {
            let s = read_snapshot(&main, index)
                .unwrap_or_else(|e| panic!("round {round}: snapshot {index}: {e}"));
            let (n, m) = kill_test_sizes(s.step);
            assert_eq!(s.step % u64::from(KILL_SNAPSHOT_SLOTS), u64::from(index));
            assert_same(
                &s,
                &synthetic_snapshot(index, s.step, n, m),
                "killed snapshot",
            );
            verified_snapshots += 1;
        }
    }
    println!(
        "{round} kills in {:.1} s: {last_rows} series rows, {verified_snapshots} snapshot reads verified",
        start.elapsed().as_secs_f64()
    );
    assert!(
        last_rows >= 10,
        "the writer made too little progress to test anything"
    );
    if h5py_available() {
        let expect = serde_json::json!({"status": "running", "series_rows": last_rows});
        let (ok, text) = check_with_h5py(&main, &expect, Path::new("/"));
        println!("{text}");
        assert!(ok, "check_h5.py failed after SIGKILL:\n{text}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
