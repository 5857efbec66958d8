//! The `dembreak` command line in one place: [`Cli`] parses, [`run`] dispatches each
//! subcommand to the library, [`render`] turns what the library returns into text (the
//! benchmarks' tables: [`bench_tables`], beside the bench flags of [`bench`]), and the
//! [`Error`] of a failed command chooses the exit status by its kind: 0 success, 1 a
//! simulation failed or stopped on an error, 2 bad input or a refused folder
//! ([`crate::ErrorKind`]). The library itself prints nothing of its own here and returns
//! data: campaigns ([`crate::campaign`]), summaries ([`crate::analysis`]), timings
//! ([`crate::bench`]). `src/main.rs` only calls [`main`].

pub mod bench;
pub mod bench_tables;
pub mod render;

use crate::analysis;
use crate::campaign::{
    self, make_progress, run_campaign, run_simulation, runner, select_simulation, spec, Campaign,
    LogProgress, Outcome, RunOptions, RunSummary, SimResult, CAMPAIGN_COPY,
};
use crate::error::{Error, ErrorKind};
use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The command line.
#[derive(Parser)]
#[command(
    name = "dembreak",
    version,
    about = "DEM simulation of crushable granular materials"
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Run a campaign (checked first; finished simulations are skipped, interrupted ones
    /// continue from their checkpoints).
    Run {
        /// Campaign YAML file.
        file: PathBuf,
        /// Output folder [default: runs/<campaign name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads in all [default: all cores].
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Discard the folder's previous results (also of another campaign) and start over.
        #[arg(long, conflicts_with = "extend")]
        restart: bool,
        /// Continue the folder's campaign under this file's stop limits: the file may differ
        /// from the folder's campaign only in stop.* (e.g. a higher max_stress or
        /// max_particles); unfinished simulations continue from their checkpoints, finished
        /// ones are kept.
        #[arg(long)]
        extend: bool,
        /// Plain log lines instead of progress bars.
        #[arg(long)]
        log: bool,
        /// Run only this simulation, by its index (from 0, as `validate` lists them) or name,
        /// beside other processes running other simulations of the campaign in the same
        /// folder (a Slurm array task; see `dembreak slurm`).
        #[arg(long, value_name = "INDEX|NAME", conflicts_with = "restart")]
        sim: Option<String>,
    },
    /// Write an sbatch job-array script for a campaign (one array task per simulation) into
    /// its shared output folder, and print how to submit it.
    Slurm(SlurmArgs),
    /// Write the ParaView file (<name>.vtkhdf, VTKHDF) of every simulation of a folder, from
    /// its HDF5 file (finished or not).
    Export {
        /// Campaign or simulation output folder (its *.h5 files).
        dir: PathBuf,
    },
    /// Check a campaign file and list its simulations; writes nothing.
    Validate {
        /// Campaign YAML file.
        file: PathBuf,
    },
    /// One line per simulation of a campaign folder.
    Status {
        /// Campaign output folder.
        dir: PathBuf,
    },
    /// Continue the campaign of a folder (its campaign.yaml).
    Resume {
        /// Campaign output folder.
        dir: PathBuf,
        /// Worker threads in all [default: all cores].
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Plain log lines instead of progress bars.
        #[arg(long)]
        log: bool,
    },
    /// Times the benchmark oedometer scenes (see docs/benchmark.md).
    Bench(Box<bench::BenchArgs>),
    /// Metrics of every simulation of a campaign folder, or of one simulation file (see
    /// docs/analysis.md).
    Summary {
        /// Campaign output folder (its *.h5 files), or one simulation's HDF5 file.
        dir: PathBuf,
        /// A JSON array instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Per-particle measures of one snapshot of a simulation file, as JSON: the four
    /// criteria's characteristic stresses and nominal strengths, the minor principal axis
    /// (see docs/analysis.md).
    Particles {
        /// The simulation's HDF5 file.
        file: PathBuf,
        /// Snapshot number [default: the last].
        #[arg(long)]
        snapshot: Option<u32>,
    },
    /// Run one simulation of a scene YAML file, printing each stage.
    Sim {
        /// Scene YAML file (the schema of a campaign's `base`).
        scene: PathBuf,
        /// Write <DIR>/<scene file stem>.h5 (and a checkpoint while it runs).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Threads [default: all cores].
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
}

/// The flags of `dembreak slurm`.
#[derive(clap::Args, Debug)]
pub struct SlurmArgs {
    /// Campaign YAML file.
    pub file: PathBuf,
    /// Shared output folder, visible from every compute node (required).
    #[arg(long)]
    pub out: PathBuf,
    /// Slurm partition [default: the cluster's].
    #[arg(long)]
    pub partition: Option<String>,
    /// Time limit of each task: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS [default:
    /// the partition's].
    #[arg(long)]
    pub time: Option<String>,
    /// Cores per task (also the simulation's threads).
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// Memory per task, e.g. 4G or 500M [default: the cluster's].
    #[arg(long)]
    pub mem: Option<String>,
    /// Most array tasks running at once [default: no limit].
    #[arg(long)]
    pub max_running: Option<usize>,
    /// Job name [default: dembreak-<campaign name>].
    #[arg(long)]
    pub job_name: Option<String>,
    /// A further sbatch option written as `#SBATCH OPT` (repeatable), e.g. --sbatch=--account=proj.
    #[arg(long = "sbatch", value_name = "OPT", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// The dembreak executable the tasks run (absolute) [default: this one].
    #[arg(long)]
    pub dembreak: Option<PathBuf>,
}

/// What a command gives back when it succeeds: text to print, or the outcome of simulations
/// (printed, and failed ones give exit status 1).
pub enum Done {
    /// Text for standard output.
    Text(String),
    /// A campaign run.
    Campaign(RunSummary),
    /// One simulation (its stages were printed as it ran).
    Simulation(SimResult),
}

/// Parses the command line, runs the command, prints its result and returns the exit status.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let command_line = std::env::args().collect::<Vec<_>>().join(" ");
    match run(cli.command, &command_line) {
        Ok(Done::Text(s)) => {
            print!("{s}");
            ExitCode::SUCCESS
        }
        Ok(Done::Campaign(s)) => {
            println!("{}", render::run_summary(&s));
            success_if(s.all_ok())
        }
        Ok(Done::Simulation(r)) => {
            success_if(matches!(r.outcome, Outcome::Done(_) | Outcome::Skipped(_)))
        }
        Err(e) => {
            eprintln!("dembreak: {e}");
            ExitCode::from(e.kind().exit_status())
        }
    }
}

fn success_if(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(ErrorKind::Failed.exit_status())
    }
}

/// Runs one command; `command_line` is recorded by `bench --json-out`.
pub fn run(command: Command, command_line: &str) -> Result<Done, Error> {
    Ok(match command {
        Command::Run {
            file,
            out,
            threads,
            restart,
            extend,
            log,
            sim,
        } => Done::Campaign(run_file(
            &file,
            out,
            threads,
            restart,
            extend,
            log,
            sim.as_deref(),
        )?),
        Command::Slurm(a) => Done::Text(render::slurm_job(&campaign::slurm::write_job(
            &a.file,
            &a.out,
            &campaign::slurm::SlurmOptions {
                partition: a.partition,
                time: a.time,
                cpus_per_task: a.cpus_per_task,
                mem: a.mem,
                max_running: a.max_running,
                job_name: a.job_name,
                extra: a.sbatch,
                dembreak: a.dembreak,
            },
        )?)),
        Command::Export { dir } => {
            let report = campaign::paraview::export_folder(&dir)?;
            let text = render::export(&report);
            if report.failed.is_empty() {
                Done::Text(text)
            } else {
                return Err(Error::input(format!("{text}{}", report.failed.join("\n"))));
            }
        }
        Command::Resume { dir, threads, log } => Done::Campaign(resume(&dir, threads, log)?),
        Command::Validate { file } => {
            let (c, _) = Campaign::load(&file)?;
            Done::Text(render::validated(&file, &c))
        }
        Command::Status { dir } => Done::Text(render::status(&campaign::campaign_status(&dir)?)),
        Command::Summary { dir, json } => Done::Text(summary(&dir, json)?),
        Command::Particles { file, snapshot } => Done::Text(particles(&file, snapshot)?),
        Command::Bench(a) => {
            bench::run(&a, command_line)?;
            Done::Text(String::new())
        }
        Command::Sim {
            scene,
            out,
            threads,
        } => Done::Simulation(sim(&scene, out, threads)?),
    })
}

/// `dembreak run FILE [--out DIR] [--threads N] [--restart | --extend] [--sim K]`: checks the
/// whole campaign (nothing is written for a bad file), then runs it, or with `sim` only its
/// simulation of that index or name (see [`run_campaign`]).
pub fn run_file(
    file: &Path,
    out: Option<PathBuf>,
    threads: usize,
    restart: bool,
    extend: bool,
    log: bool,
    sim: Option<&str>,
) -> Result<RunSummary, Error> {
    let (c, text) = Campaign::load(file)?;
    let out = out.unwrap_or_else(|| campaign::default_out(&c));
    let only = sim.map(|s| select_simulation(&c, s)).transpose()?;
    let progress = make_progress(&c, log);
    let options = RunOptions {
        out,
        threads,
        restart,
        extend,
        only,
    };
    run_campaign(&c, &text, &options, progress.as_ref())
}

/// `dembreak resume DIR`: runs the campaign stored in `DIR/campaign.yaml` into `DIR`.
pub fn resume(dir: &Path, threads: usize, log: bool) -> Result<RunSummary, Error> {
    let file = dir.join(CAMPAIGN_COPY);
    if !file.exists() {
        return Err(Error::Input(format!(
            "{}: not a campaign folder (no {CAMPAIGN_COPY})",
            dir.display()
        )));
    }
    let (c, text) = Campaign::load(&file)?;
    let progress = make_progress(&c, log);
    let options = RunOptions {
        out: dir.to_path_buf(),
        threads,
        restart: false,
        extend: false,
        only: None,
    };
    run_campaign(&c, &text, &options, progress.as_ref())
}

/// `dembreak summary DIR [--json]`: the metrics of every simulation file of `DIR` and of each
/// group of seeds, as a JSON array or a table.
pub fn summary(dir: &Path, json: bool) -> Result<String, Error> {
    let sims = analysis::summarize_dir(dir)?;
    let groups = analysis::group_summaries(&sims);
    if json {
        return Ok(analysis::summary_json(&sims, &groups));
    }
    if sims.is_empty() {
        return Ok(format!("no simulation files (*.h5) in {}\n", dir.display()));
    }
    Ok(render::summary_table(&sims, &groups))
}

/// `dembreak particles FILE [--snapshot K]`: the per-particle measures of snapshot K (the
/// last by default) as one JSON object ([`analysis::ParticleMeasures`]).
pub fn particles(file: &Path, snapshot: Option<u32>) -> Result<String, Error> {
    let m = analysis::file_particle_measures(file, snapshot)?;
    let mut text = serde_json::to_string(&m)
        .map_err(|e| Error::failed(format!("particle measures as JSON: {e}")))?;
    text.push('\n');
    Ok(text)
}

/// `dembreak sim SCENE.yaml [--out DIR]`: one simulation of a scene file, one line per stage;
/// with `out`, also `<out>/<scene file stem>.h5` (continuing from its checkpoint if one of the
/// same scene is there).
pub fn sim(scene_file: &Path, out: Option<PathBuf>, threads: usize) -> Result<SimResult, Error> {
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
        std::fs::create_dir_all(d)
            .map_err(|e| Error::input(format!("{}: cannot create: {e}", d.display())))?;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(runner::thread_count(threads))
        .build()
        .map_err(|e| Error::Input(e.to_string()))?;
    let progress = LogProgress::default();
    Ok(pool.install(|| run_simulation(&name, &scene, out.as_deref(), &progress)))
}
