use dembreak::scenes;
fn main() {
    let mut w = scenes::peer_oedometer(857).unwrap();
    let t = std::time::Instant::now();
    w.counters.enabled = std::env::var("COUNT").is_ok();
    for k in 0..10 {
        w.run(5000).unwrap();
        let a = std::f64::consts::PI * 0.01f64.powi(2);
        println!(
            "step {} sigma_top {:.3} MPa bottom {:.3} MPa contacts/particle {:.2} ke {:.3e}",
            w.steps,
            -w.walls[1].force[2] / a / 1e6,
            -(w.walls[0].force[2] / a / 1e6),
            w.mean_contacts(),
            w.particles.kinetic_energy()
        );
        let _ = k;
    }
    let s = t.elapsed().as_secs_f64();
    println!(
        "{:.3e} particle-steps/s; {}",
        857.0 * 50000.0 / s,
        w.counters.summary()
    );
}
