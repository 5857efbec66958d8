//! Campaigns: many oedometer simulations from one YAML file, run on a thread pool, each
//! writing its HDF5 file and checkpoints, resumable after any interruption.
//!
//! - [`spec`]: the campaign file schema and strict parsing (errors name file and key path);
//! - [`expand`]: expansion into simulations (criteria x moduli x seeds x sweeps), names, hash;
//! - [`runner`]: the output folder, manifest, worker pools, one simulation's files, resume;
//! - [`status`]: the state of each simulation of a folder;
//! - [`progress`]: progress bars or plain log lines;
//! - [`slurm`]: the sbatch job-array script of a campaign (one array task per simulation).
//!
//! The `dembreak` subcommands are thin wrappers of the `cmd_*` functions here. The file
//! format is documented in `docs/campaign.md`.

pub mod expand;
pub mod progress;
pub mod runner;
pub mod slurm;
pub mod spec;
pub mod status;

pub use expand::{Campaign, SimSpec};
pub use progress::{BarProgress, LogProgress, NoProgress, Outcome, Progress};
pub use runner::{
    run_campaign, run_simulation, Manifest, RunOptions, RunSummary, SimResult, CAMPAIGN_COPY,
    MANIFEST,
};
pub use spec::{CampaignSpec, SpecError};
pub use status::{campaign_status, checkpoint_stage, SimState, SimStatus, StageInProgress};

use crate::error::Error;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Folder of the default output folders, git-ignored: the committed `results/` are made
/// with an explicit `--out`.
pub const RUNS_DIR: &str = "runs";

/// Default output folder of a campaign: `runs/<name>`.
pub fn default_out(c: &Campaign) -> PathBuf {
    Path::new(RUNS_DIR).join(&c.name)
}

/// The simulation of `c` that `sel` names: its index in expansion order (as `validate` lists
/// them, from 0) or its name.
pub fn select_simulation(c: &Campaign, sel: &str) -> Result<usize, String> {
    let n = c.simulations.len();
    if let Some(i) = c.simulations.iter().position(|s| s.name == sel) {
        return Ok(i);
    }
    match sel.parse::<usize>() {
        Ok(i) if i < n => Ok(i),
        _ => Err(format!(
            "--sim {sel}: campaign {} has {n} simulations: give an index 0..={} or a name \
             (`dembreak validate` lists them), e.g. {}",
            c.name,
            n.saturating_sub(1),
            c.simulations
                .iter()
                .take(3)
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )),
    }
}

/// Progress bars on a terminal (unless `log`), plain flushed lines otherwise.
pub fn make_progress(c: &Campaign, log: bool) -> Box<dyn Progress> {
    if !log && std::io::stdout().is_terminal() {
        let sims: Vec<(String, f64)> = c
            .simulations
            .iter()
            .map(|s| (s.name.clone(), s.scene.stop.max_stress))
            .collect();
        Box::new(BarProgress::new(&sims))
    } else {
        Box::new(LogProgress::default())
    }
}

/// `dembreak validate FILE`: parses, expands and checks the campaign; returns a report (the
/// simulations and the hash) or the first error.
pub fn cmd_validate(file: &Path) -> Result<String, Error> {
    let (c, _) = Campaign::load(file)?;
    let mut s = format!(
        "{}: OK: campaign {}, {} simulations, hash {}\n",
        file.display(),
        c.name,
        c.simulations.len(),
        c.hash()
    );
    for sim in &c.simulations {
        s.push_str(&format!(
            "  {:<28} criterion {:<6} m {:<5} seed {:<4} {} grains, to {:.3} MPa\n",
            sim.name,
            sim.criterion.name(),
            sim.weibull_modulus,
            sim.seed,
            sim.scene.sample.n_particles,
            sim.scene.stop.max_stress / 1e6
        ));
    }
    Ok(s)
}

/// One line summing up a run.
pub fn summary_text(s: &RunSummary) -> String {
    let done = s.count(|o| matches!(o, Outcome::Done(_)));
    let failed = s.count(|o| matches!(o, Outcome::Failed(_)));
    let errors = s.count(|o| matches!(o, Outcome::Error(_)));
    let skipped = s.count(|o| matches!(o, Outcome::Skipped(_)));
    format!(
        "{}: {done} done, {failed} failed, {errors} stopped on errors, {skipped} finished before",
        s.out.display()
    )
}

/// `dembreak run FILE [--out DIR] [--threads N] [--restart | --extend] [--sim K]`: checks the
/// whole campaign (nothing is written for a bad file), then runs it, or with `sim` only its
/// simulation of that index or name (see [`run_campaign`]).
pub fn cmd_run(
    file: &Path,
    out: Option<PathBuf>,
    threads: usize,
    restart: bool,
    extend: bool,
    log: bool,
    sim: Option<&str>,
) -> Result<RunSummary, Error> {
    let (c, text) = Campaign::load(file)?;
    let out = out.unwrap_or_else(|| default_out(&c));
    let only = sim.map(|s| select_simulation(&c, s)).transpose()?;
    let progress = make_progress(&c, log);
    Ok(run_campaign(
        &c,
        &text,
        &RunOptions {
            out,
            threads,
            restart,
            extend,
            only,
        },
        progress.as_ref(),
    )?)
}

/// `dembreak resume DIR`: runs the campaign stored in `DIR/campaign.yaml` into `DIR`.
pub fn cmd_resume(dir: &Path, threads: usize, log: bool) -> Result<RunSummary, Error> {
    let file = dir.join(CAMPAIGN_COPY);
    if !file.exists() {
        return Err(Error::Input(format!(
            "{}: not a campaign folder (no {CAMPAIGN_COPY})",
            dir.display()
        )));
    }
    let (c, text) = Campaign::load(&file)?;
    let progress = make_progress(&c, log);
    Ok(run_campaign(
        &c,
        &text,
        &RunOptions {
            out: dir.to_path_buf(),
            threads,
            restart: false,
            extend: false,
            only: None,
        },
        progress.as_ref(),
    )?)
}

/// `dembreak status DIR`: one line per simulation.
pub fn cmd_status(dir: &Path) -> Result<String, Error> {
    let st = campaign_status(dir)?;
    let mut s = String::new();
    for x in &st {
        s.push_str(&x.to_string());
        s.push('\n');
    }
    let count = |w: &str| st.iter().filter(|x| x.state.word() == w).count();
    s.push_str(&format!(
        "{} simulations: {} done, {} failed, {} running, {} interrupted, {} pending\n",
        st.len(),
        count("done"),
        count("failed"),
        count("running"),
        count("interrupted"),
        count("pending")
    ));
    Ok(s)
}

/// `dembreak sim SCENE.yaml [--out DIR]`: one simulation of a scene file, one line per stage;
/// with `out`, also `<out>/<scene file stem>.h5` (continuing from its checkpoint if one of the
/// same scene is there).
pub fn cmd_sim(
    scene_file: &Path,
    out: Option<PathBuf>,
    threads: usize,
) -> Result<SimResult, Error> {
    let scene = spec::load_scene(scene_file)?;
    let stem = scene_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "sim".into());
    let name: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.' | '+') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if let Some(d) = &out {
        std::fs::create_dir_all(d).map_err(|e| format!("{}: cannot create: {e}", d.display()))?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(runner::thread_count(threads))
        .build()
        .map_err(|e| Error::Input(e.to_string()))?;
    let progress = LogProgress::default();
    Ok(pool.install(|| run_simulation(&name, &scene, out.as_deref(), &progress)))
}
