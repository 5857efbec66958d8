//! Campaigns: many oedometer simulations from one YAML file, run on a thread pool, each
//! writing its HDF5 file and checkpoints, resumable after any interruption.
//!
//! - [`spec`]: the campaign file schema and strict parsing (errors name file and key path);
//! - [`expand`]: expansion into simulations (criteria x moduli x seeds x sweeps), names, hash;
//! - [`runner`]: the output folder, manifest, worker pools, one simulation's files, resume;
//! - [`status`]: the state of each simulation of a folder;
//! - [`progress`]: progress bars or plain log lines.
//!
//! The `dembreak` subcommands are thin wrappers of the `cmd_*` functions here. The file
//! format is documented in `docs/campaign.md`.

pub mod expand;
pub mod progress;
pub mod runner;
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

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Default output folder of a campaign: `results/<name>`.
pub fn default_out(c: &Campaign) -> PathBuf {
    Path::new("results").join(&c.name)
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
pub fn cmd_validate(file: &Path) -> Result<String, String> {
    let (c, _) = Campaign::load(file).map_err(|e| e.to_string())?;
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

/// `dembreak run FILE [--out DIR] [--threads N] [--restart | --extend]`: checks the whole campaign
/// (nothing is written for a bad file), then runs it (see [`run_campaign`]).
pub fn cmd_run(
    file: &Path,
    out: Option<PathBuf>,
    threads: usize,
    restart: bool,
    extend: bool,
    log: bool,
) -> Result<RunSummary, String> {
    let (c, text) = Campaign::load(file).map_err(|e| e.to_string())?;
    let out = out.unwrap_or_else(|| default_out(&c));
    let progress = make_progress(&c, log);
    run_campaign(
        &c,
        &text,
        &RunOptions {
            out,
            threads,
            restart,
            extend,
        },
        progress.as_ref(),
    )
}

/// `dembreak resume DIR`: runs the campaign stored in `DIR/campaign.yaml` into `DIR`.
pub fn cmd_resume(dir: &Path, threads: usize, log: bool) -> Result<RunSummary, String> {
    let file = dir.join(CAMPAIGN_COPY);
    if !file.exists() {
        return Err(format!(
            "{}: not a campaign folder (no {CAMPAIGN_COPY})",
            dir.display()
        ));
    }
    let (c, text) = Campaign::load(&file).map_err(|e| e.to_string())?;
    let progress = make_progress(&c, log);
    run_campaign(
        &c,
        &text,
        &RunOptions {
            out: dir.to_path_buf(),
            threads,
            restart: false,
            extend: false,
        },
        progress.as_ref(),
    )
}

/// `dembreak status DIR`: one line per simulation.
pub fn cmd_status(dir: &Path) -> Result<String, String> {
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
) -> Result<SimResult, String> {
    let scene = spec::load_scene(scene_file).map_err(|e| e.to_string())?;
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
        .map_err(|e| e.to_string())?;
    let progress = LogProgress::default();
    Ok(pool.install(|| run_simulation(&name, &scene, out.as_deref(), &progress)))
}
