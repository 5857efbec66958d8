//! A short fixed run of benchmark scene (a) for instruction-count profiling:
//!
//!     cargo build --release -p dembreak-tools --bin perf_a
//!     valgrind --tool=callgrind --dump-instr=no target/release/perf_a
//!     callgrind_annotate callgrind.out.<pid>
//!
//! Builds `scenes::peer_oedometer(857)` (or 20000 with argument `b`), warms it up for 2 000
//! steps, then runs 3 000 steps on one thread (arguments: scene, warm-up steps, measured steps, threads). Prints a
//! fingerprint of the final state (platen force, sum of positions, touching pairs) so that
//! two builds can be compared. `SKIN_FACTOR=0.05` overrides the Verlet skin factor.

use dembreak::scenes;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n = match args.get(1).map(String::as_str) {
        Some("b") => 20000,
        _ => 857,
    };
    let warm: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let steps: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(3000);
    let threads: usize = args.get(4).and_then(|s| s.parse().ok()).unwrap_or(1);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let mut w = scenes::peer_oedometer(n).unwrap();
    if let Some(skin) = std::env::var("SKIN_FACTOR")
        .ok()
        .and_then(|s| s.parse().ok())
    {
        w.params.skin_factor = skin;
        w.rebuild_neighbours();
    }
    pool.install(|| w.run(warm)).unwrap();
    let t = std::time::Instant::now();
    pool.install(|| w.run(steps)).unwrap();
    let s = t.elapsed().as_secs_f64();
    let sx: f64 = w
        .particles
        .position
        .iter()
        .map(|x| x[0] + x[1] + x[2])
        .sum();
    // Bitwise fingerprint of positions, velocities and forces (FNV-1a over the f64 bits).
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let p = &w.particles;
    for v in [&p.position, &p.velocity, &p.omega, &p.force, &p.torque] {
        for x in v.iter().flatten() {
            hash = (hash ^ x.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
    }
    println!(
        "N = {n}: {steps} steps in {s:.3} s ({:.3e} particle-steps/s); platen Fz = {:.12e} N, \
         sum x = {sx:.15e} m, touching pairs {}, listed {}, rebuilds {}, state hash {hash:016x}",
        (n as f64 * steps as f64) / s,
        w.walls[1].force[2],
        w.pairs.n_touching(),
        w.pairs.len(),
        w.counters.rebuilds
    );
}
