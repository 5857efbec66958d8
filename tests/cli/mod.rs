//! Helpers of the tests that drive the `dembreak` binary: the command, its output as text and
//! a fresh scratch folder.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// The `dembreak` binary built for the tests, with HDF5 file locking off and no stdin.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dembreak"));
    c.env("HDF5_USE_FILE_LOCKING", "FALSE").stdin(Stdio::null());
    c
}

/// Standard output then standard error of a finished command, as text.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// An empty folder `dembreak-<suite>-<tag>-<pid>` in the temporary directory.
pub fn tmpdir(suite: &str, tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dembreak-{suite}-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
