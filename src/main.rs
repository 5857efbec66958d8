//! The `dembreak` command line: campaigns of oedometer simulations (`run`, `validate`,
//! `status`, `resume`, `summary`, `slurm`), ParaView files (`export`), single simulations
//! (`sim`) and the benchmark (`bench`). Thin: the work
//! is done by [`dembreak::campaign`] and [`dembreak::bench`]. Exit status: 0 success, 1 a simulation failed or stopped on an
//! error, 2 bad input or a refused folder.

use clap::{Parser, Subcommand};
use dembreak::bench::{self, BenchOptions, Scene};
use dembreak::campaign::{self, Outcome};
use dembreak::scenes;
use dembreak::{Error, ErrorKind};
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
    Bench(Box<BenchArgs>),
    /// Metrics of every simulation of a campaign folder (see docs/analysis.md).
    Summary {
        /// Campaign output folder (its *.h5 files).
        dir: PathBuf,
        /// A JSON array instead of a table.
        #[arg(long)]
        json: bool,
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

#[derive(clap::Args, Debug)]
struct SlurmArgs {
    /// Campaign YAML file.
    file: PathBuf,
    /// Shared output folder, visible from every compute node (required).
    #[arg(long)]
    out: PathBuf,
    /// Slurm partition [default: the cluster's].
    #[arg(long)]
    partition: Option<String>,
    /// Time limit of each task: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM or D-HH:MM:SS [default:
    /// the partition's].
    #[arg(long)]
    time: Option<String>,
    /// Cores per task (also the simulation's threads).
    #[arg(long, default_value_t = 1)]
    cpus_per_task: usize,
    /// Memory per task, e.g. 4G or 500M [default: the cluster's].
    #[arg(long)]
    mem: Option<String>,
    /// Most array tasks running at once [default: no limit].
    #[arg(long)]
    max_running: Option<usize>,
    /// Job name [default: dembreak-<campaign name>].
    #[arg(long)]
    job_name: Option<String>,
    /// A further sbatch option written as `#SBATCH OPT` (repeatable), e.g. --sbatch=--account=proj.
    #[arg(long = "sbatch", value_name = "OPT", allow_hyphen_values = true)]
    sbatch: Vec<String>,
    /// The dembreak executable the tasks run (absolute) [default: this one].
    #[arg(long)]
    dembreak: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
struct BenchArgs {
    /// One JSON object per line per scene × thread count (stage timers go to stderr).
    #[arg(long)]
    json: bool,
    /// Scenes: a (857 spheres), b (20 000 spheres), c (polydisperse 16:1), d (polydisperse
    /// 32:1), nN (generated lattice box of N spheres, e.g. n1e4), all (a,b,c), scaling
    /// (n1e3,n1e4,n1e5), sizes (b,n1e4,c,d), or a list `a,c` [default: all; with --memory
    /// scaling; with --features a]; or `crush` alone: the crushing benchmark (stages with
    /// breakage from data/checkpoints/crush.ckpt, one thread unless --threads-list).
    #[arg(long)]
    scene: Option<String>,
    /// Thread counts, comma-separated (default: 1 and the number of cores).
    #[arg(long, value_delimiter = ',')]
    threads_list: Option<Vec<usize>>,
    /// Timed steps of every scene (default: a 50 000, b, c, d 5 000, nN 2e7/N in 200..50 000;
    /// with --features the scene's default / 5; with --memory 100).
    #[arg(long)]
    steps: Option<u64>,
    /// Untimed warm-up steps of every scene (default: a 5 000, b 5 000, c, d 2 000, nN 1 000).
    #[arg(long)]
    warmup: Option<u64>,
    /// Skip the untimed stage-timer run.
    #[arg(long)]
    no_profile: bool,
    /// Repeat the timed runs in R alternating rounds (each scene warmed once) and print the
    /// medians and spreads, the scaling with N, the cost per contact against the size range
    /// and the speed-up over one thread.
    #[arg(long, value_name = "R")]
    rounds: Option<usize>,
    /// Time the step with each feature (gravity, viscous damping, local damping, friction,
    /// per-step output) off against on but numerically zero, on the first scene, first thread
    /// count, in --rounds rounds (default 3).
    #[arg(long)]
    features: bool,
    /// Peak resident memory of each scene, each in a fresh process, and the fit of bytes per
    /// particle and per contact over the lattice scenes.
    #[arg(long)]
    memory: bool,
    /// (internal) Measure the memory of one scene in this process and print it as JSON.
    #[arg(long, hide = true, value_name = "SCENE")]
    memory_child: Option<String>,
    /// Also write everything measured as one JSON document to this file.
    #[arg(long, value_name = "FILE")]
    json_out: Option<PathBuf>,
    /// Instead of timing, regenerate a packing (only `poly16`) and write it to --out-dir.
    #[arg(long, value_name = "NAME")]
    make_packing: Option<String>,
    /// Directory the generated packing is written to (default: data/packings of the source
    /// tree; for --make-checkpoint data/checkpoints).
    #[arg(long)]
    out_dir: Option<PathBuf>,
    /// Instead of timing, regenerate the crushing benchmark's checkpoint (only `crush`) and
    /// write it to --out-dir.
    #[arg(long, value_name = "NAME")]
    make_checkpoint: Option<String>,
    /// Crushing benchmark (--scene crush): a scene setting applied to the stored state,
    /// KEY=VALUE (numerics.*, loading.*, breakage.separation_steps, breakage.release.*),
    /// repeatable, e.g. --set numerics.fines_inertia_diameter=0.5e-3.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Crushing benchmark: stages to run from the checkpoint [default: 8].
    #[arg(long)]
    stages: Option<u32>,
    /// Crushing benchmark: the checkpoint to start from [default: data/checkpoints/crush.ckpt].
    #[arg(long, value_name = "FILE")]
    checkpoint: Option<PathBuf>,
}

fn one_scene(list: &str) -> Result<Scene, Error> {
    let s = Scene::parse_list(list)?;
    if s.len() != 1 {
        return Err(Error::Input(format!("`{list}`: expected a single scene")));
    }
    Ok(s[0])
}

fn write_json_out(path: &Option<PathBuf>, doc: serde_json::Value) -> Result<(), Error> {
    if let Some(p) = path {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?;
        std::fs::write(p, text + "\n").map_err(|e| format!("{}: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn bench_cmd(a: BenchArgs) -> Result<(), Error> {
    if let Some(name) = a.make_packing {
        if name != "poly16" {
            return Err(Error::Input(format!(
                "--make-packing {name}: only poly16 can be generated"
            )));
        }
        let spec = scenes::PolyPackingSpec::poly16();
        let t0 = std::time::Instant::now();
        let pk = scenes::make_poly_packing(&spec, |l| {
            eprintln!("[{:7.1} s] {l}", t0.elapsed().as_secs_f64())
        })?;
        let dir = a.out_dir.unwrap_or_else(scenes::packing_dir);
        scenes::write_packing(&dir, &name, &pk)?;
        eprintln!(
            "wrote {}/{name}.xyzr.gz and {name}.ztop ({} spheres, z_top = {:.6e} m)",
            dir.display(),
            pk.spheres.len(),
            pk.z_top
        );
        return Ok(());
    }
    let args: Vec<String> = std::env::args().collect();
    let command = args.join(" ");
    if let Some(name) = a.make_checkpoint {
        if name != "crush" {
            return Err(Error::Input(format!(
                "--make-checkpoint {name}: only crush can be generated"
            )));
        }
        let t0 = std::time::Instant::now();
        let dir = a.out_dir.unwrap_or_else(bench::checkpoint_dir);
        let path = bench::make_crush_checkpoint(&dir, |l| {
            eprintln!("[{:7.1} s] {l}", t0.elapsed().as_secs_f64())
        })?;
        eprintln!("wrote {}", path.display());
        return Ok(());
    }
    if a.scene.as_deref().map(str::trim) == Some("crush") {
        return crush_cmd(a, &command);
    }
    if let Some(key) = a.memory_child {
        let p = bench::memory_child(one_scene(&key)?, a.steps.unwrap_or(100))?;
        println!("{}", serde_json::to_string(&p).expect("serialisable point"));
        return Ok(());
    }
    if let Some(t) = &a.threads_list {
        if t.contains(&0) {
            return Err("--threads-list: thread counts must be >= 1".into());
        }
    }
    if a.memory {
        let list = Scene::parse_list(a.scene.as_deref().unwrap_or("scaling"))?;
        let exe = std::env::current_exe().map_err(|e| format!("current_exe: {e}"))?;
        let steps = a.steps.unwrap_or(100);
        let pts = bench::memory_run(&exe, &list, steps, |p| {
            eprintln!(
                "{}: N = {}, VmHWM = {} KiB",
                p.scene, p.particles, p.vm_hwm_kib
            )
        })?;
        print!("{}", bench::memory_table(&pts));
        return write_json_out(
            &a.json_out,
            serde_json::json!({
                "command": command,
                "memory": pts,
                "fits": bench::memory_fits(&pts),
            }),
        );
    }
    if a.features {
        let scene = one_scene(a.scene.as_deref().unwrap_or("a"))?;
        let threads = a.threads_list.as_ref().map_or(1, |t| t[0]);
        let steps = a.steps.unwrap_or(scene.timed_steps() / 5);
        let warm = a.warmup.unwrap_or(scene.warmup_steps());
        let rounds = a.rounds.unwrap_or(3);
        println!(
            "features on scene {} ({}), {threads} thread(s), {steps} timed steps per run, {rounds} round(s)",
            scene.key(),
            scene.description()
        );
        let runs = bench::run_features(scene, threads, steps, warm, rounds, |r| {
            eprintln!(
                "round {} {:<34} {:>9.1} ns/particle-step",
                r.round, r.label, r.ns_per_particle_step
            )
        })?;
        print!("{}", bench::features_table(&runs));
        return write_json_out(
            &a.json_out,
            serde_json::json!({"command": command, "scene": scene.key(), "threads": threads, "features": runs}),
        );
    }
    let opts = BenchOptions {
        scenes: Scene::parse_list(a.scene.as_deref().unwrap_or("all"))?,
        threads: a.threads_list.unwrap_or_else(bench::default_threads),
        steps: a.steps,
        warmup: a.warmup,
        profile: !a.no_profile,
    };
    let json = a.json;
    if let Some(rounds) = a.rounds {
        if !json {
            println!("{}", bench::table_header());
        }
        let series = bench::run_rounds(&opts, rounds, |k, r| {
            if json {
                println!("{}", serde_json::to_string(r).expect("serialisable result"));
            } else {
                println!("{} (round {k})", bench::table_row(r));
            }
        })?;
        let mut text = format!("\n{}", bench::series_table(&series));
        for t in &opts.threads {
            for tab in [
                bench::scaling_table(&series, *t),
                bench::size_range_table(&series, *t),
            ] {
                if !tab.is_empty() {
                    text.push_str(&format!("\n{tab}"));
                }
            }
        }
        let sp = bench::speedup_table(&series);
        if !sp.is_empty() {
            text.push_str(&format!("\n{sp}"));
        }
        if json {
            eprint!("{text}");
        } else {
            print!("{text}");
        }
        return write_json_out(
            &a.json_out,
            serde_json::json!({"command": command, "rounds": rounds, "series": series}),
        );
    }
    if !json {
        println!("{}", bench::table_header());
    }
    let mut profiles = Vec::new();
    let report = bench::run_bench(
        &opts,
        |r| {
            if json {
                println!("{}", serde_json::to_string(r).expect("serialisable result"));
            } else {
                println!("{}", bench::table_row(r));
            }
        },
        |p, base| {
            let t = p.table(base);
            if json {
                eprint!("{t}");
            } else {
                profiles.push(t);
            }
        },
    )?;
    for t in profiles {
        print!("\n{t}");
    }
    write_json_out(
        &a.json_out,
        serde_json::json!({"command": command, "results": report.results}),
    )
}

/// `dembreak bench --scene crush`: the crushing benchmark at each thread count.
fn crush_cmd(a: BenchArgs, command: &str) -> Result<(), Error> {
    let settings = a
        .set
        .iter()
        .map(|s| bench::parse_setting(s))
        .collect::<Result<Vec<_>, _>>()?;
    let threads = a.threads_list.unwrap_or_else(|| vec![1]);
    if threads.contains(&0) {
        return Err("--threads-list: thread counts must be >= 1".into());
    }
    let mut results = Vec::new();
    for &t in &threads {
        let mut opts = bench::CrushOptions {
            threads: t,
            settings: settings.clone(),
            ..bench::CrushOptions::default()
        };
        if let Some(n) = a.stages {
            opts.stages = n;
        }
        if let Some(c) = &a.checkpoint {
            opts.checkpoint = c.clone();
        }
        let r = bench::run_crush(&opts, |l| eprintln!("{l}"))?;
        if a.json {
            println!(
                "{}",
                serde_json::to_string(&r).expect("serialisable result")
            );
            eprint!("{}", bench::crush_table(&r));
        } else {
            print!("{}", bench::crush_table(&r));
        }
        results.push(r);
    }
    write_json_out(
        &a.json_out,
        serde_json::json!({"command": command, "crush": results}),
    )
}

/// Prints an error; its kind chooses the exit status (2 bad input, 1 a failed simulation).
fn failed(e: Error) -> ExitCode {
    eprintln!("dembreak: {e}");
    ExitCode::from(e.kind().exit_status())
}

/// Prints a command's text, or its error.
fn printed<E: Into<Error>>(r: Result<String, E>) -> ExitCode {
    match r {
        Ok(s) => {
            print!("{s}");
            ExitCode::SUCCESS
        }
        Err(e) => failed(e.into()),
    }
}

fn report(r: Result<campaign::RunSummary, Error>) -> ExitCode {
    match r {
        Ok(s) => {
            println!("{}", campaign::summary_text(&s));
            if s.all_ok() {
                ExitCode::SUCCESS
            } else {
                ExitCode::from(ErrorKind::Failed.exit_status())
            }
        }
        Err(e) => failed(e),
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
            extend,
            log,
            sim,
        } => report(campaign::cmd_run(
            &file,
            out,
            threads,
            restart,
            extend,
            log,
            sim.as_deref(),
        )),
        Command::Slurm(a) => printed(campaign::slurm::cmd_slurm(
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
        )),
        Command::Export { dir } => printed(dembreak::io::vtkhdf::cmd_export(&dir)),
        Command::Resume { dir, threads, log } => report(campaign::cmd_resume(&dir, threads, log)),
        Command::Validate { file } => printed(campaign::cmd_validate(&file)),
        Command::Status { dir } => printed(campaign::cmd_status(&dir)),
        Command::Summary { dir, json } => printed(dembreak::analysis::summary_main(&dir, json)),
        Command::Bench(a) => printed(bench_cmd(*a).map(|()| String::new())),
        Command::Sim {
            scene,
            out,
            threads,
        } => match campaign::cmd_sim(&scene, out, threads) {
            Ok(r) => match r.outcome {
                Outcome::Done(_) | Outcome::Skipped(_) => ExitCode::SUCCESS,
                _ => ExitCode::from(ErrorKind::Failed.exit_status()),
            },
            Err(e) => failed(e),
        },
    }
}
