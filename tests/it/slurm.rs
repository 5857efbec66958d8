//! A campaign on a real Slurm: `scripts/slurm-check.sh` starts a one-node cluster (Debian's
//! slurm-wlm and munge, installed if missing), runs the tiny campaign as a job array of
//! `dembreak slurm` and checks it bitwise against the same campaign run locally, then kills
//! one array task mid-run with scancel, resubmits it and checks again.
//!
//! Ignored by a plain `cargo test` (it installs packages and starts daemons as root);
//! `scripts/test.sh` runs it with `cargo test --test it slurm:: -- --ignored --nocapture`. Where
//! the daemons cannot start (not root, no apt), it says so plainly and passes.

use std::process::Command;

use crate::common::serial;

#[test]
#[ignore = "starts Slurm daemons; run by scripts/test.sh"]
fn a_campaign_as_a_slurm_job_array_equals_the_local_run_also_with_a_task_killed_and_resubmitted() {
    let _g = serial();
    let root = env!("CARGO_MANIFEST_DIR");
    let t0 = std::time::Instant::now();
    let o = Command::new("bash")
        .arg(format!("{root}/scripts/slurm-check.sh"))
        .env("DEMBREAK_BIN", env!("CARGO_BIN_EXE_dembreak"))
        .env("HDF5_USE_FILE_LOCKING", "FALSE")
        .output()
        .expect("bash runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    println!("{text}slurm-check.sh: {:.0} s", t0.elapsed().as_secs_f64());
    match o.status.code() {
        Some(0) => assert!(text.contains("slurm-check: PASSED"), "{text}"),
        Some(3) => println!(
            "NOTICE: THE SLURM CHECK DID NOT RUN on this machine (see the reason above); it \
             is not a pass"
        ),
        c => panic!("scripts/slurm-check.sh failed (exit {c:?})"),
    }
}
