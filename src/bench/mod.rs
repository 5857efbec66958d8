//! Benchmarks (see `dembreak bench` and `docs/benchmark.md`): fixed oedometer scenes timed
//! over fixed numbers of steps, one rayon pool per thread count.
//!
//! For each scene the world is built and warmed up (untimed), then for each thread count t a
//! clone of the warmed world runs the timed steps inside
//! `rayon::ThreadPoolBuilder::new().num_threads(t)` via `pool.install(|| world.run(n))`.
//! The timed steps are split into a few equal chunks; only the `run` calls are timed, and the
//! contacts are counted between chunks (outside the timing). Reported:
//! - particle-steps per second = N × timed steps / wall seconds of the timed runs;
//! - contacts per second = mean contacts × timed steps / wall seconds, where a contact is a
//!   touching sphere pair or a sphere touching a wall, averaged over the chunk ends;
//! - mean contacts per particle = (2 × touching pairs + wall contacts) / N, same average;
//! - the platen stress at the end, Pa (a sanity check of the mechanics).
//!
//! The stage timers of [`crate::counters::Counters`] are collected in a separate, shorter,
//! untimed run on one thread ([`profile_scene`]).

use crate::counters::Counters;
use crate::error::Error;
use crate::pipeline::{StepError, World};
use crate::scenes;
use serde::Serialize;
use std::time::{Duration, Instant};

mod crush;
mod features;
mod memory;
mod rounds;

pub use crush::*;
pub use features::*;
pub use memory::*;
pub use rounds::*;

/// A benchmark scene.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scene {
    /// (a) The peers' oedometer of 857 monodisperse 2 mm spheres ([`scenes::peer_oedometer`]).
    Peer857,
    /// (b) The same oedometer scaled to 20 000 spheres.
    Peer20000,
    /// (c) About 20 000 polydisperse spheres, 2 mm to 0.125 mm (16:1), fractal counts D = 2.5
    /// ([`scenes::poly_oedometer`]).
    Poly16,
    /// (d) Scene c plus 10 000 finer grains down to 0.0625 mm (32:1)
    /// ([`scenes::poly32_oedometer`]).
    Poly32,
    /// (nN) A generated jittered simple-cubic box of N monodisperse 2 mm spheres
    /// ([`scenes::lattice_box`] of [`scenes::LatticeSpec::benchmark`]).
    Lattice(usize),
}

/// The scenes of the scaling benchmark: lattice boxes of 1e3, 1e4 and 1e5 spheres.
pub const SCALING_SCENES: [Scene; 3] = [
    Scene::Lattice(1_000),
    Scene::Lattice(10_000),
    Scene::Lattice(100_000),
];

/// The scenes of the size-range benchmark: 1:1 (b and the 1e4 lattice), 16:1 (c), 32:1 (d).
pub const SIZE_RANGE_SCENES: [Scene; 4] = [
    Scene::Peer20000,
    Scene::Lattice(10_000),
    Scene::Poly16,
    Scene::Poly32,
];

impl Scene {
    /// The stored scenes a, b, c (the default of `dembreak bench`).
    pub const ALL: [Scene; 3] = [Scene::Peer857, Scene::Peer20000, Scene::Poly16];

    /// Parses a comma-separated list of `a`, `b`, `c`, `d`, `nN` (a lattice box of N spheres,
    /// N an integer such as `n10000` or `n1e4`), `all` (a, b, c), `scaling` (n1e3, n1e4,
    /// n1e5) and `sizes` (b, n1e4, c, d). Duplicates are dropped.
    pub fn parse_list(s: &str) -> Result<Vec<Scene>, Error> {
        let mut out = Vec::new();
        for t in s.split(',').map(str::trim).filter(|t| !t.is_empty()) {
            match t {
                "a" => out.push(Scene::Peer857),
                "b" => out.push(Scene::Peer20000),
                "c" => out.push(Scene::Poly16),
                "d" => out.push(Scene::Poly32),
                "all" => out.extend_from_slice(&Scene::ALL),
                "scaling" => out.extend_from_slice(&SCALING_SCENES),
                "sizes" => out.extend_from_slice(&SIZE_RANGE_SCENES),
                _ => {
                    let n = t
                        .strip_prefix('n')
                        .and_then(|v| v.parse::<f64>().ok())
                        .filter(|v| v.fract() == 0.0 && *v >= 1.0 && *v <= 1e8)
                        .ok_or_else(|| {
                            Error::input(format!(
                                "scene `{t}`: expected a, b, c, d, nN (e.g. n1e4), all, scaling or sizes"
                            ))
                        })?;
                    out.push(Scene::Lattice(n as usize));
                }
            }
        }
        if out.is_empty() {
            return Err(Error::input(
                "no scene given: expected a, b, c, d, nN, all, scaling or sizes",
            ));
        }
        let mut seen = Vec::new();
        out.retain(|s| {
            let new = !seen.contains(s);
            seen.push(*s);
            new
        });
        Ok(out)
    }

    /// The key used in outputs (`a`, `b`, `c`, `d`, `n1000`, ...).
    pub fn key(self) -> String {
        match self {
            Scene::Peer857 => "a".into(),
            Scene::Peer20000 => "b".into(),
            Scene::Poly16 => "c".into(),
            Scene::Poly32 => "d".into(),
            Scene::Lattice(n) => format!("n{n}"),
        }
    }

    /// A short human description.
    pub fn description(self) -> String {
        match self {
            Scene::Peer857 => "peer oedometer, 857 x 2 mm".into(),
            Scene::Peer20000 => "peer oedometer, 20000 x 2 mm".into(),
            Scene::Poly16 => "polydisperse 2-0.125 mm, D = 2.5".into(),
            Scene::Poly32 => "polydisperse 2-0.0625 mm (c + 10000 fines)".into(),
            Scene::Lattice(n) => format!("jittered cubic lattice box, {n} x 2 mm"),
        }
    }

    /// Builds the scene at its starting state (static, stressed packing).
    pub fn build(self) -> Result<World, Error> {
        Ok(match self {
            Scene::Peer857 => scenes::peer_oedometer(857)?,
            Scene::Peer20000 => scenes::peer_oedometer(20000)?,
            Scene::Poly16 => scenes::poly_oedometer()?,
            Scene::Poly32 => scenes::poly32_oedometer()?,
            Scene::Lattice(n) => scenes::lattice_box(&scenes::LatticeSpec::benchmark(n)?)?,
        })
    }

    /// Untimed warm-up steps before the timed phase (the peers' protocol for a and b; 1 000
    /// for a lattice box, over which its jitter relaxes).
    pub fn warmup_steps(self) -> u64 {
        match self {
            Scene::Peer857 | Scene::Peer20000 => 5_000,
            Scene::Poly16 | Scene::Poly32 => 2_000,
            Scene::Lattice(_) => 1_000,
        }
    }

    /// Timed steps (the peers' protocol for a and b; for a lattice box of N spheres
    /// 2e7 / N particle-steps, clamped to 200..50 000 steps).
    pub fn timed_steps(self) -> u64 {
        match self {
            Scene::Peer857 => 50_000,
            Scene::Peer20000 | Scene::Poly16 | Scene::Poly32 => 5_000,
            Scene::Lattice(n) => (2e7 / n.max(1) as f64).clamp(200.0, 50_000.0) as u64,
        }
    }

    /// Steps of the untimed stage-timer run.
    pub fn profile_steps(self) -> u64 {
        match self {
            Scene::Peer857 => 5_000,
            Scene::Peer20000 | Scene::Poly16 | Scene::Poly32 => 500,
            Scene::Lattice(n) => (2e6 / n.max(1) as f64).clamp(50.0, 5_000.0) as u64,
        }
    }

    /// Timed chunks (contacts are counted between them): 20 for scene a, 10 otherwise.
    pub fn chunks(self) -> u64 {
        if self == Scene::Peer857 {
            20
        } else {
            10
        }
    }
}

/// One timed run: a scene at one thread count.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchResult {
    /// Scene key (`a`, `b`, `c`).
    pub scene: String,
    /// Human description of the scene.
    pub description: String,
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Number of particles N.
    pub particles: usize,
    /// Largest over smallest particle diameter.
    pub size_ratio: f64,
    /// Untimed warm-up steps run before.
    pub warmup_steps: u64,
    /// Timed steps.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Wall-clock seconds of the timed steps.
    pub wall_s: f64,
    /// N × steps / wall_s.
    pub particle_steps_per_s: f64,
    /// Mean contacts (touching pairs + sphere–wall contacts) × steps / wall_s.
    pub contacts_per_s: f64,
    /// Mean contacts per particle, (2 touching pairs + wall contacts) / N, averaged over the
    /// timed phase.
    pub mean_contacts: f64,
    /// CPU seconds (user + system, all threads of the process) used during the timed steps,
    /// from `/proc/self/stat` (Linux; `null` elsewhere). On a quiet machine it is close to
    /// threads × wall_s; less means other processes took the cores.
    pub cpu_s: Option<f64>,
    /// N × steps / cpu_s: throughput per CPU second, a fairer figure than
    /// `particle_steps_per_s` when the machine is shared (`null` without `cpu_s`).
    pub particle_steps_per_cpu_s: Option<f64>,
    /// Mean number of listed (Verlet) pairs over the timed phase.
    pub listed_pairs: f64,
    /// Neighbour-list rebuilds during the timed phase.
    pub rebuilds: u64,
    /// Top-platen stress at the start of the timed phase, Pa (compression positive).
    pub start_stress_pa: f64,
    /// Top-platen stress at the end of the timed phase, Pa (compression positive).
    pub end_stress_pa: f64,
}

/// What [`run_bench`] runs.
#[derive(Clone, Debug, PartialEq)]
pub struct BenchOptions {
    /// Scenes, in order.
    pub scenes: Vec<Scene>,
    /// Thread counts, in order.
    pub threads: Vec<usize>,
    /// Overrides the timed steps of every scene.
    pub steps: Option<u64>,
    /// Overrides the warm-up steps of every scene.
    pub warmup: Option<u64>,
    /// Collect the stage timers in a separate untimed run (see [`profile_scene`]).
    pub profile: bool,
}

impl Default for BenchOptions {
    /// All scenes, thread counts 1 and the number of available cores (if more than one),
    /// the scenes' own step counts, stage timers on.
    fn default() -> Self {
        Self {
            scenes: Scene::ALL.to_vec(),
            threads: default_threads(),
            steps: None,
            warmup: None,
            profile: true,
        }
    }
}

/// Thread counts 1 and `std::thread::available_parallelism()` (when above 1).
pub fn default_threads() -> Vec<usize> {
    let n = std::thread::available_parallelism().map_or(1, |n| n.get());
    if n > 1 {
        vec![1, n]
    } else {
        vec![1]
    }
}

/// Contacts now: touching sphere pairs plus sphere–wall contacts (from the last force
/// evaluation).
pub fn contact_count(world: &World) -> usize {
    world.pairs.n_touching() + world.walls.iter().map(|w| w.n_contacts).sum::<usize>()
}

/// Largest over smallest particle radius (1 for a monodisperse scene).
pub fn size_ratio(world: &World) -> f64 {
    world.particles.max_radius() / world.particles.min_radius()
}

/// CPU time (user + system) of the whole process so far, s: fields 14 and 15 of
/// `/proc/self/stat`, in clock ticks of 1/100 s (Linux's USER_HZ). `None` where unavailable.
pub fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) is parenthesised and may hold spaces: split after it.
    let rest = &stat[stat.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // rest starts at field 3, so fields 14 and 15 are at indices 11 and 12.
    let ut: f64 = f.get(11)?.parse().ok()?;
    let st: f64 = f.get(12)?.parse().ok()?;
    Some((ut + st) / 100.0)
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, Error> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Input(format!("thread pool of {threads}: {e}")))
}

/// Runs `steps` untimed steps in a pool of `threads` threads.
pub fn warm_up(world: &mut World, threads: usize, steps: u64) -> Result<(), Error> {
    Ok(pool(threads)?.install(|| world.run(steps))?)
}

/// Times `steps` steps of `world` in a pool of `threads` threads, in `chunks` equal runs
/// (contacts are counted after each, outside the timing).
pub fn time_scene(
    scene: Scene,
    world: &mut World,
    threads: usize,
    steps: u64,
    warmup_steps: u64,
    chunks: u64,
) -> Result<BenchResult, Error> {
    let pool = pool(threads)?;
    let chunks = chunks.clamp(1, steps.max(1));
    let start_stress = scenes::platen_stress(world);
    let rebuilds0 = world.counters.rebuilds;
    let (mut contacts, mut listed, mut touching_ends) = (0.0f64, 0.0f64, 0.0f64);
    let mut wall = Duration::ZERO;
    let mut cpu = Some(0.0);
    let n = world.particles.len();
    pool.install(|| -> Result<(), StepError> {
        let mut done = 0;
        for c in 0..chunks {
            let m = (steps * (c + 1)) / chunks - done;
            let c0 = process_cpu_seconds();
            let t0 = Instant::now();
            world.run(m)?;
            wall += t0.elapsed();
            cpu = match (cpu, c0, process_cpu_seconds()) {
                (Some(c), Some(a), Some(b)) => Some(c + (b - a)),
                _ => None,
            };
            done += m;
            let pairs = world.pairs.n_touching();
            let wallc: usize = world.walls.iter().map(|w| w.n_contacts).sum();
            contacts += (pairs + wallc) as f64;
            touching_ends += (2 * pairs + wallc) as f64;
            listed += world.pairs.len() as f64;
        }
        Ok(())
    })?;
    let k = chunks as f64;
    let wall_s = wall.as_secs_f64();
    Ok(BenchResult {
        scene: scene.key(),
        description: scene.description(),
        threads,
        particles: n,
        size_ratio: size_ratio(world),
        warmup_steps,
        steps,
        dt_s: world.dt,
        wall_s,
        particle_steps_per_s: n as f64 * steps as f64 / wall_s,
        contacts_per_s: contacts / k * steps as f64 / wall_s,
        mean_contacts: touching_ends / k / n as f64,
        cpu_s: cpu,
        particle_steps_per_cpu_s: cpu.map(|c| n as f64 * steps as f64 / c),
        listed_pairs: listed / k,
        rebuilds: world.counters.rebuilds - rebuilds0,
        start_stress_pa: start_stress,
        end_stress_pa: scenes::platen_stress(world),
    })
}

/// Stage timers of a separate untimed run.
#[derive(Clone, Debug)]
pub struct Profile {
    /// Scene key.
    pub scene: String,
    /// Threads of the pool.
    pub threads: usize,
    /// Particles.
    pub particles: usize,
    /// Steps run.
    pub steps: u64,
    /// Wall seconds of the whole run (with the timers on).
    pub wall_s: f64,
    /// The stage timers.
    pub counters: Counters,
}

impl Profile {
    /// Particle-steps per second of the profiled run (timers on).
    pub fn particle_steps_per_s(&self) -> f64 {
        self.particles as f64 * self.steps as f64 / self.wall_s
    }
}

/// Runs `steps` steps of a clone of `world` on `threads` threads with the stage timers on.
pub fn profile_scene(
    scene: Scene,
    world: &World,
    threads: usize,
    steps: u64,
) -> Result<Profile, Error> {
    let mut w = world.clone();
    w.counters = Counters {
        enabled: true,
        ..Counters::default()
    };
    let pool = pool(threads)?;
    let t0 = Instant::now();
    pool.install(|| w.run(steps))?;
    let wall_s = t0.elapsed().as_secs_f64();
    Ok(Profile {
        scene: scene.key(),
        threads,
        particles: w.particles.len(),
        steps,
        wall_s,
        counters: w.counters,
    })
}

/// Everything [`run_bench`] measured.
#[derive(Clone, Debug, Default)]
pub struct BenchReport {
    /// One result per scene × thread count, in run order.
    pub results: Vec<BenchResult>,
    /// One stage-timer profile per scene (one thread).
    pub profiles: Vec<Profile>,
}

/// Runs the benchmark: per scene, build, warm up (on the largest thread count, untimed),
/// then time a clone of the warmed world at each thread count, then (if asked) profile one
/// thread. `on_result` / `on_profile` are called as results arrive.
pub fn run_bench(
    opts: &BenchOptions,
    mut on_result: impl FnMut(&BenchResult),
    mut on_profile: impl FnMut(&Profile, Option<f64>),
) -> Result<BenchReport, Error> {
    let mut report = BenchReport::default();
    let max_t = opts.threads.iter().copied().max().unwrap_or(1).max(1);
    for &scene in &opts.scenes {
        let mut world = scene.build()?;
        let warm = opts.warmup.unwrap_or(scene.warmup_steps());
        let steps = opts.steps.unwrap_or(scene.timed_steps());
        warm_up(&mut world, max_t, warm)?;
        let chunks = scene.chunks();
        for &t in &opts.threads {
            let mut w = world.clone();
            let r = time_scene(scene, &mut w, t.max(1), steps, warm, chunks)?;
            on_result(&r);
            report.results.push(r);
        }
        if opts.profile {
            let p = profile_scene(scene, &world, 1, scene.profile_steps().min(steps.max(1)))?;
            let base = report
                .results
                .iter()
                .find(|r| r.scene == scene.key() && r.threads == 1)
                .map(|r| r.particle_steps_per_s);
            on_profile(&p, base);
            report.profiles.push(p);
        }
    }
    Ok(report)
}

impl BenchResult {
    /// Wall nanoseconds per particle-step, 1e9 / `particle_steps_per_s`.
    pub fn ns_per_particle_step(&self) -> f64 {
        1e9 / self.particle_steps_per_s
    }

    /// Wall nanoseconds per contact-step, 1e9 / `contacts_per_s` (a contact being a touching
    /// pair or a sphere–wall contact, each counted once).
    pub fn ns_per_contact_step(&self) -> f64 {
        1e9 / self.contacts_per_s
    }

    /// CPU nanoseconds (all threads) per particle-step, cpu_s × 1e9 / (N × steps): on a shared
    /// machine a steadier figure than the wall time for one thread (NaN without `cpu_s`).
    pub fn cpu_ns_per_particle_step(&self) -> f64 {
        self.cpu_s.map_or(f64::NAN, |c| {
            c * 1e9 / (self.particles as f64 * self.steps as f64)
        })
    }

    /// CPU nanoseconds per contact-step, cpu_s × 1e9 / (contacts × steps) (NaN without `cpu_s`).
    pub fn cpu_ns_per_contact_step(&self) -> f64 {
        self.cpu_ns_per_particle_step() * self.particle_steps_per_s / self.contacts_per_s
    }

    /// Wall nanoseconds per listed-pair-step, wall_s × 1e9 / (listed pairs × steps).
    pub fn ns_per_listed_pair_step(&self) -> f64 {
        self.wall_s * 1e9 / (self.listed_pairs * self.steps as f64)
    }
}
