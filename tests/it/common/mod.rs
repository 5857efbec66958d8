//! What the test modules share: the one lock of the tests that write HDF5 files in this
//! process or spawn processes, scratch folders, the `dembreak` binary as a child process, and
//! (submodules) the Hertz impact theory and materials ([`physics`]) and the project's Python
//! ([`python`]).
//!
//! All the former test files now run in one process, in parallel threads: whatever one test
//! does to the process (files it holds open, children it spawns) the others see. HDF5 opens
//! files without `O_CLOEXEC`, so a child spawned by one test while another test has an HDF5
//! file open inherits that descriptor, and with it the file's lock, until the child exits; the
//! test that reopens its file then fails to lock it. Hence [`serial`]: every test that opens
//! HDF5 files for writing in this process, or spawns a child process (the `dembreak` binary,
//! Python, a writer to kill), holds it for its whole run. Tests that only step worlds in
//! memory (the physics modules) do not need it. No test changes the environment or the
//! working directory of the process: children get theirs through `Command`.

pub mod physics;
pub mod python;

use dembreak::oedometer::SceneConfig;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::{Mutex, MutexGuard};

static SERIAL: Mutex<()> = Mutex::new(());

/// The lock of the tests that write HDF5 files in this process or spawn processes (see the
/// module's documentation). A test that panicked while holding it does not poison it.
pub fn serial() -> MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// An empty folder `dembreak-<suite>-<tag>-<pid>` in the temporary directory (`suite`: the
/// test module, so that the names of different modules never meet in one process).
pub fn scratch(suite: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dembreak-{suite}-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `dembreak` binary built for the tests, with HDF5 file locking off and no stdin.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dembreak"));
    c.env("HDF5_USE_FILE_LOCKING", "FALSE").stdin(Stdio::null());
    c
}

/// Runs the `dembreak` binary with `args` in the working directory `cwd`, to its end.
pub fn run_bin(args: &[&str], cwd: &Path) -> Output {
    bin()
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("dembreak runs")
}

/// Standard output then standard error of a finished command, as text.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The tests' small oedometer sample: 150 grains of 2 mm in a 12 mm cylinder (about 10 mm
/// high), with density scaling 100 (time step x10) to keep the tests short; the procedure is
/// that of the full scene.
pub fn small_sample() -> SceneConfig {
    let mut c = SceneConfig::default();
    c.sample.n_particles = 150;
    c.sample.cylinder_diameter = 0.012;
    c.sample.prep_platen_speed = 2.0;
    c.numerics.density_scale = 100.0;
    c
}
