//! A campaign on a Slurm cluster: `dembreak slurm FILE --out DIR` prepares the shared output
//! folder and writes an sbatch job-array script with one array task per simulation; each task
//! runs `dembreak run DIR/campaign.yaml --out DIR --sim $SLURM_ARRAY_TASK_ID`.
//!
//! Invariants: array task k runs simulation k of the expansion order (as `dembreak validate`
//! lists them) and nothing else; the tasks share the folder safely through the per-simulation
//! locks of [`super::lock`] and the writer-unique atomic manifest writes of
//! [`super::manifest`]; a task killed
//! (scancel, time limit, failed node) leaves its checkpoint, and resubmitting that task
//! (`sbatch --array=k SCRIPT`) resumes it; a finished simulation's task does nothing.
//! The script reads the campaign from the folder's copy, so editing the original file after
//! submission cannot change a running campaign.

use super::expand::Campaign;
use super::manifest::{check_folder, Manifest, CAMPAIGN_COPY, MANIFEST};
use crate::error::{Error, InvalidFlag};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Slurm settings of the job array; each is passed to sbatch as written (`None`: the
/// cluster's default).
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmOptions {
    /// `--partition`: partition name(s), letters, digits, `_`, `-`, `.`, comma-separated.
    /// Default: none (the cluster's default partition).
    pub partition: Option<String>,
    /// `--time`: time limit of each array task, Slurm syntax `MM`, `MM:SS`, `HH:MM:SS`,
    /// `D-HH`, `D-HH:MM` or `D-HH:MM:SS`. Default: none (the partition's limit). A task that
    /// reaches it is killed and resumes from its checkpoint when resubmitted.
    pub time: Option<String>,
    /// `--cpus-per-task`: cores of each task, >= 1; also the simulation's `--threads`.
    /// Default 1.
    pub cpus_per_task: usize,
    /// `--mem`: memory of each task, an integer with an optional unit `K`, `M`, `G` or `T`
    /// (Slurm's default unit is MB). Default: none. Budget about 1 KiB per particle plus
    /// 11 MiB (docs/benchmark.md).
    pub mem: Option<String>,
    /// `%N` of `--array`: most tasks running at once, >= 1. Default: none (no limit).
    pub max_running: Option<usize>,
    /// `--job-name`. Default: `dembreak-<campaign name>`.
    pub job_name: Option<String>,
    /// Further `#SBATCH` options, each written as given (e.g. `--account=proj`).
    pub extra: Vec<String>,
    /// The dembreak executable the tasks run (absolute path, visible from the compute
    /// nodes). Default: this executable.
    pub dembreak: Option<PathBuf>,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        Self {
            partition: None,
            time: None,
            cpus_per_task: 1,
            mem: None,
            max_running: None,
            job_name: None,
            extra: Vec::new(),
            dembreak: None,
        }
    }
}

fn all_digits(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// Whether `t` is a Slurm time limit: `MM`, `MM:SS`, `HH:MM:SS`, `D-HH`, `D-HH:MM`,
/// `D-HH:MM:SS` (integers).
pub fn valid_time(t: &str) -> bool {
    let (days, rest) = match t.split_once('-') {
        Some((d, r)) => (Some(d), r),
        None => (None, t),
    };
    if days.is_some_and(|d| !all_digits(d)) {
        return false;
    }
    let parts: Vec<&str> = rest.split(':').collect();
    parts.iter().all(|p| all_digits(p)) && (1..=3).contains(&parts.len())
}

impl SlurmOptions {
    /// Checks every field; the error names the option, the value and what is allowed.
    pub fn validate(&self) -> Result<(), InvalidFlag> {
        if let Some(p) = &self.partition {
            let ok = !p.is_empty()
                && p.split(',').all(|x| {
                    !x.is_empty()
                        && x.chars()
                            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
                });
            if !ok {
                return Err(InvalidFlag::new(
                    "--partition",
                    format!("{p:?}"),
                    "a partition name (letters, digits, _, -, .), or several \
                     separated by commas",
                ));
            }
        }
        if let Some(t) = &self.time {
            if !valid_time(t) {
                return Err(InvalidFlag::new(
                    "--time",
                    format!("{t:?}"),
                    "a Slurm time limit: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or \
                     D-HH:MM:SS",
                ));
            }
        }
        if self.cpus_per_task == 0 {
            return Err(InvalidFlag::new("--cpus-per-task", 0, "must be >= 1"));
        }
        if let Some(m) = &self.mem {
            let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
            if !all_digits(digits) || m.len() > digits.len() + 1 {
                return Err(InvalidFlag::new(
                    "--mem",
                    format!("{m:?}"),
                    "an integer with an optional unit K, M, G or T (e.g. 4G, 500M)",
                ));
            }
        }
        if self.max_running == Some(0) {
            return Err(InvalidFlag::new("--max-running", 0, "must be >= 1"));
        }
        if let Some(j) = &self.job_name {
            if j.is_empty() || j.chars().any(|c| c.is_whitespace() || c.is_control()) {
                return Err(InvalidFlag::new(
                    "--job-name",
                    format!("{j:?}"),
                    "a non-empty name without spaces",
                ));
            }
        }
        for x in &self.extra {
            if !x.starts_with("--") || x.contains('\n') {
                return Err(InvalidFlag::new(
                    "--sbatch",
                    format!("{x:?}"),
                    "one sbatch option starting with -- (e.g. --account=proj)",
                ));
            }
        }
        if let Some(d) = &self.dembreak {
            if !d.is_absolute() {
                return Err(InvalidFlag::new(
                    "--dembreak",
                    d.display(),
                    "must be an absolute path (the compute nodes run it)",
                ));
            }
        }
        Ok(())
    }
}

/// `s` quoted for a POSIX shell (single quotes).
pub fn shell_quote(s: &str) -> String {
    if !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '/' | '.' | '_' | '-' | '+' | '='))
    {
        return s.to_string();
    }
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The sbatch script of campaign `c` (of `n` simulations) in the absolute folder `out`.
pub fn sbatch_script(c: &Campaign, out: &Path, exe: &Path, o: &SlurmOptions) -> String {
    let n = c.simulations.len();
    let out_s = out.to_string_lossy();
    let mut s = String::new();
    let _ = writeln!(s, "#!/bin/bash");
    let _ = writeln!(
        s,
        "# dembreak campaign {} on Slurm: one array task per simulation ({n}).",
        c.name
    );
    let _ = writeln!(
        s,
        "# Written by `dembreak slurm`. Submit: sbatch {}; resubmit task K: sbatch --array=K {}",
        shell_quote(&script_path(c, out).to_string_lossy()),
        shell_quote(&script_path(c, out).to_string_lossy())
    );
    let job = o
        .job_name
        .clone()
        .unwrap_or_else(|| format!("dembreak-{}", c.name));
    let _ = writeln!(s, "#SBATCH --job-name={job}");
    let array = match o.max_running {
        Some(m) => format!("0-{}%{m}", n - 1),
        None => format!("0-{}", n - 1),
    };
    let _ = writeln!(s, "#SBATCH --array={array}");
    let _ = writeln!(s, "#SBATCH --ntasks=1");
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", o.cpus_per_task);
    if let Some(p) = &o.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    if let Some(t) = &o.time {
        let _ = writeln!(s, "#SBATCH --time={t}");
    }
    if let Some(m) = &o.mem {
        let _ = writeln!(s, "#SBATCH --mem={m}");
    }
    // The log path must not be quoted inside #SBATCH lines; sbatch takes the rest of the line.
    let _ = writeln!(s, "#SBATCH --output={out_s}/slurm-logs/%x-%A_%a.out");
    let _ = writeln!(s, "#SBATCH --open-mode=append");
    for x in &o.extra {
        let _ = writeln!(s, "#SBATCH {x}");
    }
    let _ = writeln!(s, "set -euo pipefail");
    let _ = writeln!(
        s,
        "exec {} run {} --out {} --sim \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --log",
        shell_quote(&exe.to_string_lossy()),
        shell_quote(&out.join(CAMPAIGN_COPY).to_string_lossy()),
        shell_quote(&out_s),
        o.cpus_per_task
    );
    s
}

/// Path of the sbatch script of campaign `c` in `out`: `<out>/<name>.sbatch`.
pub fn script_path(c: &Campaign, out: &Path) -> PathBuf {
    out.join(format!("{}.sbatch", c.name))
}

/// What [`write_job`] wrote: the sbatch script, the shared folder, and the simulations in
/// array-task order.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmJob {
    /// The sbatch script, `<out>/<name>.sbatch`.
    pub script: PathBuf,
    /// The shared output folder (canonical path).
    pub out: PathBuf,
    /// Simulation names; array task K runs entry K.
    pub tasks: Vec<String>,
}

/// `dembreak slurm FILE --out DIR [options]`: checks the campaign and the folder (a folder of
/// another campaign is refused), writes `DIR/campaign.yaml`, `DIR/manifest.json`,
/// `DIR/slurm-logs/` and the script `DIR/<name>.sbatch`, and says what it wrote (the command
/// line renders how to submit, watch and resubmit).
pub fn write_job(file: &Path, out: &Path, o: &SlurmOptions) -> Result<SlurmJob, Error> {
    o.validate()?;
    let (c, text) = Campaign::load(file)?;
    check_folder(&c, out, false, false)?;
    std::fs::create_dir_all(out.join("slurm-logs"))
        .map_err(|e| Error::input(format!("{}: cannot create: {e}", out.display())))?;
    let out = out.canonicalize().map_err(|e| Error::io(out, e))?;
    let exe = match &o.dembreak {
        Some(p) => p.clone(),
        None => {
            std::env::current_exe().map_err(|e| Error::input(format!("current executable: {e}")))?
        }
    };
    let manifest =
        serde_json::to_string_pretty(&Manifest::of(&c)).map_err(|e| Error::input(e.to_string()))?;
    crate::io_util::write_atomic_shared(&out.join(CAMPAIGN_COPY), text.as_bytes())?;
    crate::io_util::write_atomic_shared(&out.join(MANIFEST), manifest.as_bytes())?;
    let script = script_path(&c, &out);
    crate::io_util::write_atomic_shared(&script, sbatch_script(&c, &out, &exe, o).as_bytes())?;
    Ok(SlurmJob {
        script,
        out,
        tasks: c.simulations.iter().map(|s| s.name.clone()).collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slurm_time_limits_follow_the_sbatch_syntax() {
        for ok in ["30", "30:00", "2:00:00", "1-0", "1-12:00", "1-12:00:00"] {
            assert!(valid_time(ok), "{ok}");
        }
        for bad in ["", "1h", "1:2:3:4", "-1", "a-1", "1-", "1:"] {
            assert!(!valid_time(bad), "{bad}");
        }
    }

    #[test]
    fn bad_slurm_options_are_refused_with_the_option_named() {
        let bad = [
            SlurmOptions {
                cpus_per_task: 0,
                ..Default::default()
            },
            SlurmOptions {
                mem: Some("4GB".into()),
                ..Default::default()
            },
            SlurmOptions {
                time: Some("2h".into()),
                ..Default::default()
            },
            SlurmOptions {
                partition: Some("a b".into()),
                ..Default::default()
            },
            SlurmOptions {
                extra: vec!["account=x".into()],
                ..Default::default()
            },
        ];
        let names = [
            "--cpus-per-task",
            "--mem",
            "--time",
            "--partition",
            "--sbatch",
        ];
        for (o, n) in bad.iter().zip(names) {
            let e = o.validate().unwrap_err();
            assert_eq!(e.flag, n, "{e}");
            assert!(e.to_string().starts_with(n), "{e}");
        }
        assert!(SlurmOptions {
            mem: Some("4G".into()),
            time: Some("1-00:00:00".into()),
            partition: Some("short,long".into()),
            ..Default::default()
        }
        .validate()
        .is_ok());
    }

    #[test]
    fn shell_quoting_survives_spaces_and_quotes() {
        assert_eq!(shell_quote("/a/b-c.d"), "/a/b-c.d");
        assert_eq!(shell_quote("a b"), "'a b'");
        assert_eq!(shell_quote("it's"), "'it'\\''s'");
    }
}
