//! The `dembreak` command line: campaigns of oedometer simulations (`run`, `validate`,
//! `status`, `resume`) and single simulations (`sim`). Thin: the work is done by
//! [`dembreak::campaign`]. Exit status: 0 success, 1 a simulation failed or stopped on an
//! error, 2 bad input or a refused folder.

use clap::{Parser, Subcommand};
use dembreak::campaign::{self, Outcome};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dembreak",
    version,
    about = "DEM simulation of crushable granular materials"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a campaign (checked first; finished simulations are skipped, interrupted ones
    /// continue from their checkpoints).
    Run {
        /// Campaign YAML file.
        file: PathBuf,
        /// Output folder [default: results/<campaign name>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads in all [default: all cores].
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Discard the folder's previous results (also of another campaign) and start over.
        #[arg(long)]
        restart: bool,
        /// Plain log lines instead of progress bars.
        #[arg(long)]
        log: bool,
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

fn report(r: Result<campaign::RunSummary, String>) -> ExitCode {
    match r {
        Ok(s) => {
            println!("{}", campaign::summary_text(&s));
            if s.all_ok() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(1)
            }
        }
        Err(e) => {
            eprintln!("dembreak: {e}");
            ExitCode::from(2)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            file,
            out,
            threads,
            restart,
            log,
        } => report(campaign::cmd_run(&file, out, threads, restart, log)),
        Command::Resume { dir, threads, log } => report(campaign::cmd_resume(&dir, threads, log)),
        Command::Validate { file } => match campaign::cmd_validate(&file) {
            Ok(s) => {
                print!("{s}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("dembreak: {e}");
                ExitCode::from(2)
            }
        },
        Command::Status { dir } => match campaign::cmd_status(&dir) {
            Ok(s) => {
                print!("{s}");
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("dembreak: {e}");
                ExitCode::from(2)
            }
        },
        Command::Sim {
            scene,
            out,
            threads,
        } => match campaign::cmd_sim(&scene, out, threads) {
            Ok(r) => match r.outcome {
                Outcome::Done(_) | Outcome::Skipped(_) => ExitCode::SUCCESS,
                _ => ExitCode::from(1),
            },
            Err(e) => {
                eprintln!("dembreak: {e}");
                ExitCode::from(2)
            }
        },
    }
}
