//! `dembreak bench`: its flags, the mode they choose (resolved once, [`BenchMode::resolve`]),
//! and the run and rendering of each mode. The timing itself is [`crate::bench`]'s, the
//! tables [`super::bench_tables`]'s.

use super::bench_tables;
use crate::bench::{self, BenchOptions, CrushOptions, Scene};
use crate::error::Error;
use crate::scenes;
use std::path::PathBuf;

/// The flags of `dembreak bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// One JSON object per line per scene × thread count (stage timers go to stderr).
    #[arg(long)]
    pub json: bool,
    /// Scenes: a (857 spheres), b (20 000 spheres), c (polydisperse 16:1), d (polydisperse
    /// 32:1), nN (generated lattice box of N spheres, e.g. n1e4), all (a,b,c), scaling
    /// (n1e3,n1e4,n1e5), sizes (b,n1e4,c,d), or a list `a,c` [default: all; with --memory
    /// scaling; with --features a]; or `crush` alone: the crushing benchmark (stages with
    /// breakage from data/checkpoints/crush.ckpt, one thread unless --threads-list).
    #[arg(long)]
    pub scene: Option<String>,
    /// Thread counts, comma-separated (default: 1 and the number of cores).
    #[arg(long, value_delimiter = ',')]
    pub threads_list: Option<Vec<usize>>,
    /// Timed steps of every scene (default: a 50 000, b, c, d 5 000, nN 2e7/N in 200..50 000;
    /// with --features the scene's default / 5; with --memory 100).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Untimed warm-up steps of every scene (default: a 5 000, b 5 000, c, d 2 000, nN 1 000).
    #[arg(long)]
    pub warmup: Option<u64>,
    /// Skip the untimed stage-timer run.
    #[arg(long)]
    pub no_profile: bool,
    /// Repeat the timed runs in R alternating rounds (each scene warmed once) and print the
    /// medians and spreads, the scaling with N, the cost per contact against the size range
    /// and the speed-up over one thread.
    #[arg(long, value_name = "R")]
    pub rounds: Option<usize>,
    /// Time the step with each feature (gravity, viscous damping, local damping, friction,
    /// per-step output) off against on but numerically zero, on the first scene, first thread
    /// count, in --rounds rounds (default 3).
    #[arg(long)]
    pub features: bool,
    /// Peak resident memory of each scene, each in a fresh process, and the fit of bytes per
    /// particle and per contact over the lattice scenes.
    #[arg(long)]
    pub memory: bool,
    /// (internal) Measure the memory of one scene in this process and print it as JSON.
    #[arg(long, hide = true, value_name = "SCENE")]
    pub memory_child: Option<String>,
    /// Also write everything measured as one JSON document to this file.
    #[arg(long, value_name = "FILE")]
    pub json_out: Option<PathBuf>,
    /// Instead of timing, regenerate a packing (only `poly16`) and write it to --out-dir.
    #[arg(long, value_name = "NAME")]
    pub make_packing: Option<String>,
    /// Directory the generated packing is written to (default: data/packings of the source
    /// tree; for --make-checkpoint data/checkpoints).
    #[arg(long)]
    pub out_dir: Option<PathBuf>,
    /// Instead of timing, regenerate the crushing benchmark's checkpoint (only `crush`) and
    /// write it to --out-dir.
    #[arg(long, value_name = "NAME")]
    pub make_checkpoint: Option<String>,
    /// Crushing benchmark (--scene crush): a scene setting applied to the stored state,
    /// KEY=VALUE (numerics.*, loading.*, breakage.separation_steps, breakage.release.*),
    /// repeatable, e.g. --set numerics.fines_inertia_diameter=0.5e-3.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Crushing benchmark: stages to run from the checkpoint [default: 8].
    #[arg(long)]
    pub stages: Option<u32>,
    /// Crushing benchmark: the checkpoint to start from [default: data/checkpoints/crush.ckpt].
    #[arg(long, value_name = "FILE")]
    pub checkpoint: Option<PathBuf>,
    /// Crushing benchmark: split the pair-force pass into N segments whatever the thread
    /// count (default: one per thread). The results are the same; with more segments than
    /// threads the tasks run in turn, which times the two-phase scheme's own cost on one core.
    #[arg(long, value_name = "N")]
    pub segments: Option<usize>,
    /// Crushing benchmark: record where the equilibrium searches' steps go (steps to the
    /// stress and the unbalanced-force tolerances, to the kinetic energy's peak, which
    /// tolerance binds, the platen at its speed cap), by kind of search. Changes neither the
    /// results nor the steps.
    #[arg(long)]
    pub search_trace: bool,
}

/// What `dembreak bench` does. The flags choose one mode, the first that applies in the order
/// of the variants (a generation flag, then `--scene crush`, the memory child, `--memory`,
/// `--features`, `--rounds`, else one timing of each scene).
#[derive(Clone, Debug, PartialEq)]
pub enum BenchMode {
    /// `--make-packing poly16`: regenerate the packing into `dir`.
    MakePacking {
        /// Packing name (only `poly16`).
        name: String,
        /// Folder written to.
        dir: PathBuf,
    },
    /// `--make-checkpoint crush`: regenerate the crushing benchmark's checkpoint into `dir`.
    MakeCheckpoint {
        /// Folder written to.
        dir: PathBuf,
    },
    /// `--scene crush`: the crushing benchmark, one run per thread count.
    Crush {
        /// One run each, in order.
        runs: Vec<CrushOptions>,
    },
    /// `--memory-child SCENE` (internal): this process's peak memory over `steps` steps.
    MemoryChild {
        /// The scene.
        scene: Scene,
        /// Steps run.
        steps: u64,
    },
    /// `--memory`: the peak memory of each scene, each in a child process.
    Memory {
        /// The scenes.
        scenes: Vec<Scene>,
        /// Steps each child runs.
        steps: u64,
    },
    /// `--features`: each feature off against on but zero.
    Features {
        /// The scene.
        scene: Scene,
        /// Threads.
        threads: usize,
        /// Timed steps per run.
        steps: u64,
        /// Warm-up steps.
        warmup: u64,
        /// Rounds.
        rounds: usize,
    },
    /// `--rounds R`: the timings in R alternating rounds, with medians and spreads.
    Rounds {
        /// What is timed.
        options: BenchOptions,
        /// Rounds.
        rounds: usize,
    },
    /// One timing of each scene × thread count, with the stage timers.
    Once {
        /// What is timed.
        options: BenchOptions,
    },
}

fn one_scene(list: &str) -> Result<Scene, Error> {
    let s = Scene::parse_list(list)?;
    if s.len() != 1 {
        return Err(Error::Input(format!("`{list}`: expected a single scene")));
    }
    Ok(s[0])
}

fn check_threads(threads: &[usize]) -> Result<(), Error> {
    if threads.contains(&0) {
        return Err(Error::input("--threads-list: thread counts must be >= 1"));
    }
    Ok(())
}

impl BenchMode {
    /// The mode the flags choose, with every default filled in; bad flags are refused here,
    /// before anything runs.
    pub fn resolve(a: &BenchArgs) -> Result<Self, Error> {
        if let Some(name) = &a.make_packing {
            if name != "poly16" {
                return Err(Error::Input(format!(
                    "--make-packing {name}: only poly16 can be generated"
                )));
            }
            let dir = a.out_dir.clone().unwrap_or_else(scenes::packing_dir);
            return Ok(Self::MakePacking {
                name: name.clone(),
                dir,
            });
        }
        if let Some(name) = &a.make_checkpoint {
            if name != "crush" {
                return Err(Error::Input(format!(
                    "--make-checkpoint {name}: only crush can be generated"
                )));
            }
            let dir = a.out_dir.clone().unwrap_or_else(bench::checkpoint_dir);
            return Ok(Self::MakeCheckpoint { dir });
        }
        if a.scene.as_deref().map(str::trim) == Some("crush") {
            return Self::crush(a);
        }
        if let Some(n) = a.segments {
            return Err(Error::Input(format!(
                "--segments {n}: applies to the crushing benchmark only (--scene crush)"
            )));
        }
        if a.search_trace {
            return Err(Error::Input(
                "--search-trace: applies to the crushing benchmark only (--scene crush)".into(),
            ));
        }
        if let Some(key) = &a.memory_child {
            return Ok(Self::MemoryChild {
                scene: one_scene(key)?,
                steps: a.steps.unwrap_or(100),
            });
        }
        if let Some(t) = &a.threads_list {
            check_threads(t)?;
        }
        if a.memory {
            return Ok(Self::Memory {
                scenes: Scene::parse_list(a.scene.as_deref().unwrap_or("scaling"))?,
                steps: a.steps.unwrap_or(100),
            });
        }
        if a.features {
            let scene = one_scene(a.scene.as_deref().unwrap_or("a"))?;
            return Ok(Self::Features {
                scene,
                threads: a.threads_list.as_ref().map_or(1, |t| t[0]),
                steps: a.steps.unwrap_or(scene.timed_steps() / 5),
                warmup: a.warmup.unwrap_or(scene.warmup_steps()),
                rounds: a.rounds.unwrap_or(3),
            });
        }
        let options = BenchOptions {
            scenes: Scene::parse_list(a.scene.as_deref().unwrap_or("all"))?,
            threads: a
                .threads_list
                .clone()
                .unwrap_or_else(bench::default_threads),
            steps: a.steps,
            warmup: a.warmup,
            profile: !a.no_profile,
        };
        Ok(match a.rounds {
            Some(rounds) => Self::Rounds { options, rounds },
            None => Self::Once { options },
        })
    }

    fn crush(a: &BenchArgs) -> Result<Self, Error> {
        let settings = a
            .set
            .iter()
            .map(|s| bench::parse_setting(s))
            .collect::<Result<Vec<_>, _>>()?;
        let threads = a.threads_list.clone().unwrap_or_else(|| vec![1]);
        check_threads(&threads)?;
        if a.segments == Some(0) {
            return Err(Error::Input(
                "--segments 0: the pair pass needs at least 1 segment".to_string(),
            ));
        }
        let runs = threads
            .iter()
            .map(|&t| {
                let mut o = CrushOptions {
                    threads: t,
                    settings: settings.clone(),
                    ..CrushOptions::default()
                };
                if let Some(n) = a.stages {
                    o.stages = n;
                }
                if let Some(c) = &a.checkpoint {
                    o.checkpoint = c.clone();
                }
                o.segments = a.segments;
                o.search_trace = a.search_trace;
                o
            })
            .collect();
        Ok(Self::Crush { runs })
    }
}

fn write_json_out(path: &Option<PathBuf>, doc: serde_json::Value) -> Result<(), Error> {
    if let Some(p) = path {
        let text = serde_json::to_string_pretty(&doc).map_err(|e| Error::input(e.to_string()))?;
        std::fs::write(p, text + "\n").map_err(|e| Error::io(p, e))?;
        eprintln!("wrote {}", p.display());
    }
    Ok(())
}

fn json_line<T: serde::Serialize>(r: &T) -> String {
    serde_json::to_string(r).expect("serialisable result")
}

/// Runs `dembreak bench` with flags `a`; `command` is the command line, recorded in the JSON
/// document of `--json-out`.
pub fn run(a: &BenchArgs, command: &str) -> Result<(), Error> {
    let log = |t0: std::time::Instant| {
        move |l: &str| eprintln!("[{:7.1} s] {l}", t0.elapsed().as_secs_f64())
    };
    let json = a.json;
    match BenchMode::resolve(a)? {
        BenchMode::MakePacking { name, dir } => {
            let spec = scenes::PolyPackingSpec::poly16();
            let pk = scenes::make_poly_packing(&spec, log(std::time::Instant::now()))?;
            scenes::write_packing(&dir, &name, &pk)?;
            eprintln!(
                "wrote {}/{name}.xyzr.gz and {name}.ztop ({} spheres, z_top = {:.6e} m)",
                dir.display(),
                pk.spheres.len(),
                pk.z_top
            );
            Ok(())
        }
        BenchMode::MakeCheckpoint { dir } => {
            let path = bench::make_crush_checkpoint(&dir, log(std::time::Instant::now()))?;
            eprintln!("wrote {}", path.display());
            Ok(())
        }
        BenchMode::Crush { runs } => {
            let mut results = Vec::new();
            for opts in &runs {
                let r = bench::run_crush(opts, |l| eprintln!("{l}"))?;
                if json {
                    println!("{}", json_line(&r));
                    eprint!("{}", bench_tables::crush_table(&r));
                } else {
                    print!("{}", bench_tables::crush_table(&r));
                }
                results.push(r);
            }
            write_json_out(
                &a.json_out,
                serde_json::json!({"command": command, "crush": results}),
            )
        }
        BenchMode::MemoryChild { scene, steps } => {
            let p = bench::memory_child(scene, steps)?;
            println!("{}", json_line(&p));
            Ok(())
        }
        BenchMode::Memory { scenes, steps } => {
            let exe =
                std::env::current_exe().map_err(|e| Error::input(format!("current_exe: {e}")))?;
            let pts = bench::memory_run(&exe, &scenes, steps, |p| {
                eprintln!(
                    "{}: N = {}, VmHWM = {} KiB",
                    p.scene, p.particles, p.vm_hwm_kib
                )
            })?;
            print!("{}", bench_tables::memory_table(&pts));
            write_json_out(
                &a.json_out,
                serde_json::json!({
                    "command": command,
                    "memory": pts,
                    "fits": bench::memory_fits(&pts),
                }),
            )
        }
        BenchMode::Features {
            scene,
            threads,
            steps,
            warmup,
            rounds,
        } => {
            println!(
                "features on scene {} ({}), {threads} thread(s), {steps} timed steps per run, {rounds} round(s)",
                scene.key(),
                scene.description()
            );
            let runs = bench::run_features(scene, threads, steps, warmup, rounds, |r| {
                eprintln!(
                    "round {} {:<34} {:>9.1} ns/particle-step",
                    r.round, r.label, r.ns_per_particle_step
                )
            })?;
            print!("{}", bench_tables::features_table(&runs));
            write_json_out(
                &a.json_out,
                serde_json::json!({"command": command, "scene": scene.key(), "threads": threads, "features": runs}),
            )
        }
        BenchMode::Rounds { options, rounds } => {
            if !json {
                println!("{}", bench_tables::table_header());
            }
            let series = bench::run_rounds(&options, rounds, |k, r| {
                if json {
                    println!("{}", json_line(r));
                } else {
                    println!("{} (round {k})", bench_tables::table_row(r));
                }
            })?;
            let text = rounds_text(&series, &options.threads);
            if json {
                eprint!("{text}");
            } else {
                print!("{text}");
            }
            write_json_out(
                &a.json_out,
                serde_json::json!({"command": command, "rounds": rounds, "series": series}),
            )
        }
        BenchMode::Once { options } => {
            if !json {
                println!("{}", bench_tables::table_header());
            }
            let mut profiles = Vec::new();
            let report = bench::run_bench(
                &options,
                |r| {
                    if json {
                        println!("{}", json_line(r));
                    } else {
                        println!("{}", bench_tables::table_row(r));
                    }
                },
                |p, base| {
                    let t = bench_tables::profile_table(p, base);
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
    }
}

/// The tables after the rounds: series, scaling and size range per thread count, speed-up.
fn rounds_text(series: &[bench::Series], threads: &[usize]) -> String {
    let mut text = format!("\n{}", bench_tables::series_table(series));
    for t in threads {
        for tab in [
            bench_tables::scaling_table(series, *t),
            bench_tables::size_range_table(series, *t),
        ] {
            if !tab.is_empty() {
                text.push_str(&format!("\n{tab}"));
            }
        }
    }
    let sp = bench_tables::speedup_table(series);
    if !sp.is_empty() {
        text.push_str(&format!("\n{sp}"));
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(clap::Parser)]
    struct Wrap {
        #[command(flatten)]
        a: BenchArgs,
    }

    fn mode(args: &[&str]) -> Result<BenchMode, Error> {
        let w = Wrap::try_parse_from(std::iter::once("bench").chain(args.iter().copied()))
            .expect("flags parse");
        BenchMode::resolve(&w.a)
    }

    #[test]
    fn the_flags_choose_one_mode_in_a_fixed_order() {
        assert!(matches!(
            mode(&["--make-packing", "poly16", "--scene", "crush"]),
            Ok(BenchMode::MakePacking { .. })
        ));
        assert!(matches!(
            mode(&["--scene", "crush", "--memory"]),
            Ok(BenchMode::Crush { runs }) if runs.len() == 1 && runs[0].threads == 1
        ));
        assert!(matches!(
            mode(&["--memory", "--features"]),
            Ok(BenchMode::Memory { steps: 100, .. })
        ));
        assert!(matches!(
            mode(&["--features", "--rounds", "2"]),
            Ok(BenchMode::Features {
                rounds: 2,
                threads: 1,
                ..
            })
        ));
        assert!(matches!(
            mode(&["--rounds", "2"]),
            Ok(BenchMode::Rounds { rounds: 2, .. })
        ));
        assert!(matches!(mode(&[]), Ok(BenchMode::Once { .. })));
    }

    #[test]
    fn bad_flags_are_refused_before_anything_runs() {
        let e = mode(&["--threads-list", "0,1"]).unwrap_err();
        assert!(e.to_string().contains(">= 1"), "{e}");
        assert_eq!(e.kind().exit_status(), 2);
        let e = mode(&["--make-checkpoint", "x"]).unwrap_err();
        assert!(e.to_string().contains("only crush"), "{e}");
        let e = mode(&["--features", "--scene", "a,b"]).unwrap_err();
        assert!(e.to_string().contains("single scene"), "{e}");
        let e = mode(&["--scene", "crush", "--segments", "0"]).unwrap_err();
        assert!(e.to_string().contains("at least 1 segment"), "{e}");
        let e = mode(&["--scene", "c", "--segments", "2"]).unwrap_err();
        assert!(e.to_string().contains("--scene crush"), "{e}");
        assert!(matches!(
            mode(&["--scene", "crush", "--segments", "2"]),
            Ok(BenchMode::Crush { runs }) if runs[0].segments == Some(2)
        ));
    }
}
