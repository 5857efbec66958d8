//! Campaigns: many oedometer simulations from one YAML file, run on a thread pool, each
//! writing its HDF5 file and checkpoints, resumable after any interruption.
//!
//! - [`spec`]: the campaign file schema and strict parsing (errors name file and key path);
//! - [`expand`]: expansion into simulations (criteria x moduli x seeds x sweeps), names, hash;
//! - `hashed_scene`: the resolved scene as the hash reads it (settings added later left out
//!   at their old values, so older folders keep their hash);
//! - [`runner`]: the output folder, worker pools, one simulation's files, resume;
//! - [`manifest`]: the folder's manifest and campaign copy, and its check against a campaign;
//! - [`lock`]: the folder lock of a whole-campaign run and the lock of each simulation;
//! - [`paraview`]: the ParaView files of a folder's simulations, with their scene's cylinder;
//! - [`status`]: the state of each simulation of a folder;
//! - [`progress`]: progress bars or plain log lines;
//! - [`slurm`]: the sbatch job-array script of a campaign (one array task per simulation).
//!
//! The `dembreak` subcommands over these are in [`crate::cli`]. The file format is documented
//! in `docs/campaign.md`.

pub mod expand;
mod hashed_scene;
pub mod lock;
pub mod manifest;
pub mod paraview;
pub mod progress;
pub mod runner;
pub mod slurm;
pub mod spec;
pub mod status;

pub use expand::{Campaign, SimSpec};
pub use manifest::{Manifest, CAMPAIGN_COPY, MANIFEST};
pub use progress::{BarProgress, LogProgress, NoProgress, Outcome, Progress};
pub use runner::{run_campaign, run_simulation, RunOptions, RunSummary, SimResult};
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
pub fn select_simulation(c: &Campaign, sel: &str) -> Result<usize, Error> {
    let n = c.simulations.len();
    if let Some(i) = c.simulations.iter().position(|s| s.name == sel) {
        return Ok(i);
    }
    match sel.parse::<usize>() {
        Ok(i) if i < n => Ok(i),
        _ => Err(Error::input(format!(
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
        ))),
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
