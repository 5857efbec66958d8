//! Reproduces a failed stage of a campaign simulation and traces the particle that failed.
//! Usage: cargo run --release -p dembreak-tools --bin escape -- CAMPAIGN.yaml SIM_NAME TARGET_MPA ID
//! Runs SIM_NAME to the recorded stage at TARGET_MPA (checkpoint escape-<SIM>.ckpt in the
//! system's temporary folder, reused when present), then replays the next stage round by round (equilibrium, breakage,
//! separation) and prints particle ID's state every 20 steps of the round in which it fails.
use dembreak::campaign::Campaign;
use dembreak::oedometer::sample::WALL_CYLINDER;
use dembreak::oedometer::Simulation;

fn trace(sim: &Simulation, id: u64, tag: &str) {
    let w = &sim.world;
    let p = &w.particles;
    let Some(k) = p.id.iter().position(|&x| x == id) else {
        println!("{tag}: particle {id} not present (N {})", p.len());
        return;
    };
    let x = p.position[k];
    let v = p.velocity[k];
    let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
    let rc = 0.5 * sim.config.sample.cylinder_diameter;
    let vr = (x[0] * v[0] + x[1] * v[1]) / rho.max(1e-30);
    let f = p.force[k];
    let rel: Vec<String> = w
        .release
        .iter()
        .filter(|r| r.id_a == id || r.id_b == id)
        .map(|r| {
            format!(
                "ramp {:.3e} allow {:.3e} cap {:.3e}",
                r.ramp, r.allowance, r.force_cap
            )
        })
        .collect();
    println!(
        "{tag}: step {} r {:.4e} rho {:.6e} wall overlap/r {:.4} v_r {:.3e} |v| {:.3e} F {:?} gen {} parent {} rel {:?} wall force {:.3e}",
        w.steps,
        p.radius[k],
        rho,
        (rho + p.radius[k] - rc) / p.radius[k],
        vr,
        (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt(),
        f,
        p.generation[k],
        p.parent[k],
        rel,
        w.walls[WALL_CYLINDER].force.iter().map(|a| a * a).sum::<f64>().sqrt()
    );
}

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (c, _) = Campaign::load(std::path::Path::new(&a[1])).unwrap();
    let spec = c.simulations.iter().find(|s| s.name == a[2]).unwrap();
    let target: f64 = a[3].parse::<f64>().unwrap() * 1e6;
    let id: u64 = a[4].parse().unwrap();
    let ck = std::env::temp_dir().join(format!("escape-{}.ckpt", a[2]));
    let mut sim = if ck.exists() {
        Simulation::load_checkpoint(&ck).unwrap()
    } else {
        let mut s = Simulation::new(spec.scene.clone()).unwrap();
        while s.series.last().is_none_or(|r| r.target < target - 1.0) {
            let r = s.run_stage().expect("no failure").clone();
            println!("stage target {:.3} MPa N {}", r.target / 1e6, r.n_particles);
        }
        s.save_checkpoint(&ck).unwrap();
        s
    };
    sim.target += sim.config.loading.stress_increment;
    let sep = sim.config.breakage.separation_steps;
    for round in 1.. {
        let before = sim.clone();
        if let Err(e) = sim.equilibrate(None) {
            println!("round {round}: failed in equilibrium: {e}");
            break;
        }
        let broken = sim.find_breaking();
        println!(
            "round {round}: {} breaking, N {}",
            broken.len(),
            sim.world.particles.len()
        );
        if broken.is_empty() {
            println!("stage ends without failure");
            return;
        }
        let slots: Vec<usize> = broken.iter().map(|b| b.0).collect();
        sim.break_particles(&broken);
        let mut failed = None;
        let mut done = 0;
        while done < sep {
            if let Err(e) = sim.servo_steps(1) {
                failed = Some(e);
                break;
            }
            done += 1;
        }
        if let Some(e) = failed {
            println!("round {round}: failed after {done} separation steps: {e}; replaying it");
            let mut s = before;
            s.equilibrate(None).unwrap();
            let b2 = s.find_breaking();
            for &(slot, axis, fmax) in &b2 {
                let p = &s.world.particles;
                let x = p.position[slot];
                let rho = (x[0] * x[0] + x[1] * x[1]).sqrt();
                println!(
                    "  breaks id {} r {:.4e} rho {:.5e} z {:.4e} axis {:?} fmax {:.3e} next_id {}",
                    p.id[slot], p.radius[slot], rho, x[2], axis, fmax, p.next_id
                );
            }
            let _ = slots;
            s.break_particles(&b2);
            trace(&s, id, "after breakage");
            for k in 0..done + 1 {
                if let Err(e) = s.servo_steps(1) {
                    trace(&s, id, "at failure");
                    println!("{e}");
                    return;
                }
                if k % 20 == 0 || k + 5 > done {
                    trace(&s, id, &format!("sep {k}"));
                }
            }
            return;
        }
    }
}
