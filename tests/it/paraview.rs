//! The ParaView file (`<name>.vtkhdf`, `dembreak::io::vtkhdf`) opened with VTK's own reader
//! (vtkHDFReader, the one ParaView uses, from the `vtk` package of the project's Python):
//! one time step per snapshot, the particle points and arrays equal to the HDF5 snapshot's,
//! the contacts as lines with their normal forces (`scripts/check_vtkhdf.py`). Both ways of
//! making it: at the end of each simulation of a campaign, and `dembreak export DIR` on the
//! files of a killed run.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::common::python as pyenv;
use crate::common::{bin, serial, text};

fn tmpdir(tag: &str) -> PathBuf {
    crate::common::scratch("paraview", tag)
}

/// The tiny campaign (tests/data/tiny-campaign.yaml) cut to its first `n` simulations.
fn campaign(dir: &Path, criteria: &str) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/tiny-campaign.yaml"
    ))
    .unwrap()
    .replace("criteria: [q, fmax]", &format!("criteria: [{criteria}]"))
    .replace("seeds: [1, 2]", "seeds: [1]");
    let f = dir.join("c.yaml");
    std::fs::write(&f, text).unwrap();
    f
}

/// `dembreak run CAMPAIGN --out o --threads 1 --log` in `dir`, to be run or spawned.
fn run_campaign(dir: &Path, campaign: &Path) -> std::process::Command {
    let mut c = bin();
    c.args([
        "run",
        campaign.to_str().unwrap(),
        "--out",
        "o",
        "--threads",
        "1",
        "--log",
    ])
    .current_dir(dir);
    c
}

fn check_with_vtk(h5: &Path) -> (bool, String) {
    let o = pyenv::python()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scripts/check_vtkhdf.py"
        ))
        .arg(h5)
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .unwrap();
    (o.status.success(), text(&o))
}

#[test]
fn each_finished_simulation_has_a_paraview_file_that_vtk_reads_as_its_snapshots() {
    let _g = serial();
    let dir = tmpdir("done");
    let f = campaign(&dir, "q");
    let o = run_campaign(&dir, &f).output().unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let h5 = dir.join("o/q-m3.3-s1.h5");
    let vtk = dir.join("o/q-m3.3-s1.vtkhdf");
    assert!(
        vtk.exists(),
        "no ParaView file written at the end of the simulation"
    );
    let n_snap = dembreak::io::read_header(&h5).unwrap().snapshots.len();
    assert!(n_snap >= 3, "{n_snap} snapshots");
    if pyenv::available("h5py, numpy, vtk") {
        let (ok, out) = check_with_vtk(&h5);
        println!("{out}");
        assert!(ok, "check_vtkhdf.py: {out}");
        assert!(out.contains(&format!("{n_snap} time steps")), "{out}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn export_of_a_killed_run_opens_with_every_finished_snapshot() {
    let _g = serial();
    let dir = tmpdir("killed");
    let f = campaign(&dir, "fmax");
    // Loading on to 4 MPa (and up to 5000 particles), so that the run has seconds of stages
    // left after its 1 MPa snapshot: the kill below cannot come after its end, however fast
    // the machine. It is killed long before 4 MPa, so the longer schedule costs nothing.
    let yaml = std::fs::read_to_string(&f)
        .unwrap()
        .replace("max_stress: 1.5e6", "max_stress: 4.0e6")
        .replace("max_particles: 400", "max_particles: 5000");
    assert!(yaml.contains("max_stress: 4.0e6") && yaml.contains("max_particles: 5000"));
    std::fs::write(&f, yaml).unwrap();
    let log = std::fs::File::create(dir.join("run.log")).unwrap();
    let mut child = run_campaign(&dir, &f)
        .stdout(Stdio::null())
        .stderr(log)
        .spawn()
        .unwrap();
    // Kill it once its second snapshot (1 MPa) is in place and before it finishes.
    let side = dir.join("o/fmax-m3.3-s1.h5.d");
    let t0 = Instant::now();
    while !side.join("snap-0001.h5").exists() && t0.elapsed() < Duration::from_secs(120) {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    // The main file refers to a snapshot just after its file is renamed into place.
    std::thread::sleep(Duration::from_millis(300));
    let finished = child.try_wait().unwrap().is_some();
    child.kill().ok();
    child.wait().unwrap();
    let log = std::fs::read_to_string(dir.join("run.log")).unwrap_or_default();
    assert!(!finished, "the run ended before it could be killed:\n{log}");
    std::thread::sleep(Duration::from_millis(100));
    let h5 = dir.join("o/fmax-m3.3-s1.h5");
    let header = dembreak::io::read_header(&h5).unwrap();
    assert_eq!(header.status, dembreak::io::Status::Running);
    // Killed after the 1 MPa snapshot and before the last (4 MPa); how many of the 2 and
    // 3 MPa ones it wrote in between depends on the machine's speed.
    assert!(
        header.snapshots.len() >= 2
            && header.snapshots.len() < 5
            && header.snapshots[..2] == [0, 1],
        "killed between the 1 MPa and the last snapshot: {:?}\n{log}",
        header.snapshots
    );
    let o = bin()
        .args(["export", "o"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let want = format!("({} time steps)", header.snapshots.len());
    assert!(text(&o).contains(&want), "{} (want {want})", text(&o));
    if pyenv::available("h5py, numpy, vtk") {
        let (ok, out) = check_with_vtk(&h5);
        println!("{out}");
        assert!(ok, "check_vtkhdf.py: {out}");
    }
    // Nothing to export is an error that names the folder.
    let o = bin()
        .args(["export", "."])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o).contains("no simulation files"), "{}", text(&o));
    std::fs::remove_dir_all(&dir).ok();
}
