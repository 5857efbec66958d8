//! The project's Python for the tests that cross-check files with h5py or VTK: always
//! `scripts/python`, the virtual environment made by `scripts/setup.sh` (the one place that
//! defines it is `scripts/venv.sh`). Under CI (`CI=true`) a missing interpreter or module
//! fails the test; elsewhere the check is skipped with a notice.
#![allow(dead_code)]

use std::io::Write;
use std::process::Command;

/// A command running the project's Python (`scripts/python ARGS...`), with `DEMBREAK_BIN`
/// set to the binary under test: the scripts that call dembreak (criteria_compare.py reads
/// `summary --json`) would otherwise look for target/release/dembreak, which a clean clone
/// whose tests built only the test profile's binary (target/debug) does not have.
pub fn python() -> Command {
    let mut c = Command::new(concat!(env!("CARGO_MANIFEST_DIR"), "/scripts/python"));
    c.env("DEMBREAK_BIN", env!("CARGO_BIN_EXE_dembreak"));
    c
}

/// Whether the project's Python imports `modules` (e.g. `"h5py, numpy"`). When it does not:
/// panics under CI, and elsewhere writes a notice and returns false. The notice goes straight
/// to the process's standard error, past the test harness's capture, so that `cargo test`
/// shows the skipped check even when the test passes.
pub fn available(modules: &str) -> bool {
    let ok = python()
        .args(["-c", &format!("import {modules}")])
        .output()
        .map(|o| o.status.success())
        .unwrap_or(false);
    if !ok {
        let msg = format!(
            "the project's Python (scripts/python) cannot import {modules}: run bash scripts/setup.sh"
        );
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("{msg} (required under CI)");
        }
        let _ = writeln!(std::io::stderr(), "NOTICE: {msg}; skipping this check");
    }
    ok
}
