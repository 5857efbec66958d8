//! Results do not depend on the number of threads: the parallel passes run over fixed chunks
//! and every sum is taken in a fixed order, so one and two threads give bitwise identical
//! states.
//!
//! Run with `cargo test --release --test it core_determinism:: -- --nocapture`.

use dembreak::{scenes, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const STEPS: u64 = 1000;

fn run_with_threads(mut w: World, threads: usize) -> World {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| w.run(STEPS)).unwrap();
    w
}

fn bits(v: &[[f64; 3]]) -> Vec<[u64; 3]> {
    v.iter().map(|x| x.map(f64::to_bits)).collect()
}

/// The peers' benchmark oedometer of `n` spheres (dense packing at about 2 MPa, grain
/// friction 0.5, viscous damping for restitution 0.5, gravity, top platen moving down at
/// 1 /s), with local damping 0.7 switched on, random velocities (components up to 0.1 m/s)
/// and spins (up to 100 rad/s) so that contacts slide, open and close, and a Verlet skin of
/// 0.005 d so that the neighbour list is rebuilt during the run. Runs it for 1000 steps on one
/// and on two threads and compares the states bit for bit.
fn check_scene(n: usize) {
    let mut w = scenes::peer_oedometer(n).unwrap();
    w.params.local_damping = 0.7;
    w.params.skin_factor = 0.005;
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    for v in w.particles.velocity.iter_mut() {
        *v = [0, 1, 2].map(|_| rng.gen_range(-0.1..0.1));
    }
    for o in w.particles.omega.iter_mut() {
        *o = [0, 1, 2].map(|_| rng.gen_range(-100.0..100.0));
    }
    w.rebuild_neighbours();
    w.compute_forces().unwrap();
    assert!(w.has_friction() && w.law.damping_c > 0.0 && w.params.local_damping > 0.0);
    let c0 = w.mean_contacts();
    let rebuilds0 = w.counters.rebuilds;
    let x0 = w.particles.position.clone();
    let t = std::time::Instant::now();
    let a = run_with_threads(w.clone(), 1);
    let t1 = t.elapsed().as_secs_f64();
    let b = run_with_threads(w, 2);
    let t2 = t.elapsed().as_secs_f64() - t1;
    // The run did something: grains moved by more than 1 um.
    let moved = a
        .particles
        .position
        .iter()
        .zip(&x0)
        .filter(|(x, y)| (0..3).any(|k| (x[k] - y[k]).abs() > 1e-6))
        .count();
    println!(
        "N = {n}, {STEPS} steps: {} neighbour rebuilds, mean contacts {c0:.2} -> {:.2}, {} touching \
         pairs, {moved} grains moved by > 1 um; 1 thread {t1:.2} s, 2 threads {t2:.2} s",
        a.counters.rebuilds - rebuilds0,
        a.mean_contacts(),
        a.pairs.n_touching()
    );
    assert!(
        a.counters.rebuilds > rebuilds0,
        "the neighbour list was never rebuilt"
    );
    assert!(a.mean_contacts() > 4.0, "the packing did not stay dense");
    assert!(moved > n / 4, "only {moved} grains moved");
    assert_eq!(a.steps, b.steps);
    let (pa, pb) = (&a.particles, &b.particles);
    assert_eq!(pa.id, pb.id);
    assert!(bits(&pa.position) == bits(&pb.position), "positions differ");
    assert!(
        bits(&pa.velocity) == bits(&pb.velocity),
        "velocities differ"
    );
    assert!(bits(&pa.omega) == bits(&pb.omega), "spins differ");
    assert!(bits(&pa.force) == bits(&pb.force), "forces differ");
    assert!(bits(&pa.torque) == bits(&pb.torque), "torques differ");
    assert!(a.pairs.keys == b.pairs.keys, "neighbour lists differ");
    assert!(
        bits(&a.pairs.shear) == bits(&b.pairs.shear),
        "contact histories differ"
    );
    assert!(
        bits(&a.wall_shear) == bits(&b.wall_shear),
        "wall contact histories differ"
    );
    for (wa, wb) in a.walls.iter().zip(&b.walls) {
        assert!(
            bits(&[wa.force, wa.moment]) == bits(&[wb.force, wb.moment]),
            "wall loads differ"
        );
    }
}

/// The 857-sphere benchmark: its 4 particle chunks and few pair chunks are each one parallel
/// task, so this mainly covers the broad phase (searched in parallel chunks of 512).
#[test]
fn one_and_two_threads_identical_857() {
    check_scene(857);
}

/// The 20 000-sphere benchmark: about 80 particle chunks and 60 pair chunks, so every pass of
/// the step (integration, pair forces, gather with wall sums, broad phase) is split between
/// the two threads.
#[test]
fn one_and_two_threads_identical_20000() {
    check_scene(20000);
}
