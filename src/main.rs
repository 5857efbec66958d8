//! The `dembreak` command line: a thin layer that parses arguments and calls the library.

use clap::{Parser, Subcommand};
use dembreak::bench::{self, BenchOptions, Scene};
use dembreak::scenes;
use std::path::PathBuf;
use std::process::ExitCode;

/// Discrete-element simulation of crushable granular materials.
#[derive(Parser, Debug)]
#[command(name = "dembreak", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Times the benchmark oedometer scenes (see docs/benchmark.md).
    Bench(BenchArgs),
}

#[derive(clap::Args, Debug)]
struct BenchArgs {
    /// One JSON object per line per scene × thread count (stage timers go to stderr).
    #[arg(long)]
    json: bool,
    /// Scenes: a (857 spheres), b (20 000 spheres), c (polydisperse 16:1), all, or a list `a,c`.
    #[arg(long, default_value = "all")]
    scene: String,
    /// Thread counts, comma-separated (default: 1 and the number of cores).
    #[arg(long, value_delimiter = ',')]
    threads_list: Option<Vec<usize>>,
    /// Timed steps of every scene (default: a 50 000, b 5 000, c 5 000).
    #[arg(long)]
    steps: Option<u64>,
    /// Untimed warm-up steps of every scene (default: a 5 000, b 5 000, c 2 000).
    #[arg(long)]
    warmup: Option<u64>,
    /// Skip the untimed stage-timer run.
    #[arg(long)]
    no_profile: bool,
    /// Instead of timing, regenerate a packing (only `poly16`) and write it to --out-dir.
    #[arg(long, value_name = "NAME")]
    make_packing: Option<String>,
    /// Directory the generated packing is written to (default: data/packings of the source tree).
    #[arg(long)]
    out_dir: Option<PathBuf>,
}

fn bench_cmd(a: BenchArgs) -> Result<(), String> {
    if let Some(name) = a.make_packing {
        if name != "poly16" {
            return Err(format!(
                "--make-packing {name}: only poly16 can be generated"
            ));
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
    let opts = BenchOptions {
        scenes: Scene::parse_list(&a.scene)?,
        threads: a.threads_list.unwrap_or_else(bench::default_threads),
        steps: a.steps,
        warmup: a.warmup,
        profile: !a.no_profile,
    };
    if opts.threads.contains(&0) {
        return Err("--threads-list: thread counts must be >= 1".into());
    }
    let json = a.json;
    if !json {
        println!("{}", bench::table_header());
    }
    let mut profiles = Vec::new();
    bench::run_bench(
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
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Bench(a) => bench_cmd(a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dembreak: {e}");
            ExitCode::FAILURE
        }
    }
}
