//! One campaign folder shared by several processes (as by the array tasks of a Slurm job):
//! `dembreak run FILE --out DIR --sim K` runs one simulation beside others, a simulation that
//! another process holds is skipped, and the results equal a whole-campaign run bit for bit;
//! `dembreak slurm` writes one array task per simulation with the Slurm options passed
//! through, and refuses bad options naming them. (The run on a real Slurm: the
//! `slurm` module.)

use dembreak::io::{self, SeriesRow};
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use crate::common::{bin, serial, text};

fn tmpdir(tag: &str) -> PathBuf {
    crate::common::scratch("cluster", tag)
}

/// The tiny campaign with seed 1 only: q-m3.3-s1 (fast) and fmax-m3.3-s1 (slower).
fn campaign(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/tiny-campaign.yaml"
    ))
    .unwrap()
    .replace("seeds: [1, 2]", "seeds: [1]");
    let f = dir.join("c.yaml");
    std::fs::write(&f, text).unwrap();
    f
}

fn without_wall(rows: Vec<SeriesRow>) -> Vec<SeriesRow> {
    rows.into_iter()
        .map(|r| SeriesRow { wall_s: 0.0, ..r })
        .collect()
}

/// Series (except wall time) and every snapshot of `name` in folders `a` and `b`, as text
/// (bitwise: `{:?}` of f64 prints the shortest string that reads back to the same bits).
fn same_results(a: &Path, b: &Path, name: &str) {
    let (fa, fb) = (a.join(format!("{name}.h5")), b.join(format!("{name}.h5")));
    let (ra, rb) = (io::read_series(&fa).unwrap(), io::read_series(&fb).unwrap());
    assert_eq!(
        format!("{:?}", without_wall(ra)),
        format!("{:?}", without_wall(rb)),
        "{name}: series differ"
    );
    let ha = io::read_header(&fa).unwrap();
    assert_eq!(ha.snapshots, io::read_header(&fb).unwrap().snapshots);
    for &i in &ha.snapshots {
        let (sa, sb) = (
            io::read_snapshot(&fa, i).unwrap(),
            io::read_snapshot(&fb, i).unwrap(),
        );
        assert!(
            format!("{sa:?}") == format!("{sb:?}"),
            "{name}: snapshot {i} differs"
        );
    }
}

#[test]
fn simulations_run_by_separate_processes_into_one_folder_equal_a_whole_run() {
    let _g = serial();
    let dir = tmpdir("share");
    let f = campaign(&dir);
    let f = f.to_str().unwrap();
    let whole = bin()
        .args(["run", f, "--out", "whole", "--threads", "1", "--log"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(whole.status.success(), "{}", text(&whole));
    // Two processes, one simulation each (by name and by index), in one folder at once.
    let spawn = |sel: &str| {
        bin()
            .args([
                "run",
                f,
                "--out",
                "shared",
                "--threads",
                "1",
                "--log",
                "--sim",
                sel,
            ])
            .current_dir(&dir)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let slow = spawn("fmax-m3.3-s1");
    let fast = spawn("0");
    // While the slow one runs, a third process asking for it skips it.
    let ckpt = dir.join("shared/fmax-m3.3-s1.ckpt");
    let t0 = Instant::now();
    while !ckpt.exists() && t0.elapsed() < Duration::from_secs(120) {
        std::thread::sleep(Duration::from_millis(20));
    }
    let third = bin()
        .args([
            "run",
            f,
            "--out",
            "shared",
            "--threads",
            "1",
            "--log",
            "--sim",
            "1",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    let status = bin()
        .args(["status", "shared"])
        .current_dir(&dir)
        .output()
        .unwrap();
    let (slow, fast) = (
        slow.wait_with_output().unwrap(),
        fast.wait_with_output().unwrap(),
    );
    assert!(slow.status.success(), "{}", text(&slow));
    assert!(fast.status.success(), "{}", text(&fast));
    assert!(third.status.success(), "{}", text(&third));
    assert!(
        text(&third).contains("running in another process"),
        "{}",
        text(&third)
    );
    let st = text(&status);
    let line = st
        .lines()
        .find(|l| l.starts_with("fmax-m3.3-s1 "))
        .unwrap_or_default();
    assert!(line.contains(" running ") && line.contains("(by "), "{st}");
    assert!(
        text(&fast).contains("1 simulations, 0 already finished"),
        "{}",
        text(&fast)
    );
    for name in ["q-m3.3-s1", "fmax-m3.3-s1"] {
        same_results(&dir.join("whole"), &dir.join("shared"), name);
        assert!(dir.join(format!("shared/{name}.vtkhdf")).exists());
    }
    // The folder then works as a local one: status, and resume finds nothing left to do.
    let st = bin()
        .args(["status", "shared"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(text(&st).contains("2 simulations: 2 done"), "{}", text(&st));
    let r = bin()
        .args(["resume", "shared", "--log"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", text(&r));
    assert!(text(&r).contains("2 finished before"), "{}", text(&r));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_bad_simulation_selector_is_refused_with_the_campaign_s_range() {
    let _g = serial();
    let dir = tmpdir("sel");
    let f = campaign(&dir);
    let o = bin()
        .args(["run", f.to_str().unwrap(), "--out", "o", "--sim", "7"])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("--sim 7: campaign tiny has 2 simulations: give an index 0..=1"),
        "{}",
        text(&o)
    );
    assert!(!dir.join("o").exists(), "a refused run wrote its folder");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_slurm_script_has_one_array_task_per_simulation_and_the_options_given() {
    let _g = serial();
    let dir = tmpdir("sbatch");
    let f = campaign(&dir);
    let f = f.to_str().unwrap();
    let o = bin()
        .args([
            "slurm",
            f,
            "--out",
            "shared",
            "--partition",
            "short",
            "--time",
            "2:00:00",
            "--cpus-per-task",
            "3",
            "--mem",
            "2G",
            "--sbatch=--account=proj",
        ])
        .current_dir(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    let shared = dir.join("shared").canonicalize().unwrap();
    let script = std::fs::read_to_string(shared.join("tiny.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=0-1\n",
        "#SBATCH --partition=short\n",
        "#SBATCH --time=2:00:00\n",
        "#SBATCH --cpus-per-task=3\n",
        "#SBATCH --mem=2G\n",
        "#SBATCH --account=proj\n",
        "--sim \"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(script.contains(line), "{line} missing from\n{script}");
    }
    let run = format!(
        "run {}/campaign.yaml --out {}",
        shared.display(),
        shared.display()
    );
    assert!(script.contains(&run), "{script}");
    assert!(
        text(&o).contains(&format!("sbatch {}/tiny.sbatch", shared.display())),
        "{}",
        text(&o)
    );
    assert!(shared.join("manifest.json").exists() && shared.join("slurm-logs").is_dir());
    for (args, want) in [
        (vec!["--time", "2h"], "--time \"2h\": a Slurm time limit"),
        (vec!["--mem", "2GB"], "--mem \"2GB\": an integer"),
        (
            vec!["--cpus-per-task", "0"],
            "--cpus-per-task 0: must be >= 1",
        ),
    ] {
        let mut a = vec!["slurm", f, "--out", "other"];
        a.extend(args);
        let o = bin().args(&a).current_dir(&dir).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{}", text(&o));
        assert!(text(&o).contains(want), "{} (want {want})", text(&o));
    }
    std::fs::remove_dir_all(&dir).ok();
}
