//! Counts the breakages that hit a particle whose sibling release is still active (ramp
//! left, or squeezed beyond its force cap), stage by stage, for one simulation of a campaign.
//! Usage: cargo run --release -p dembreak-tools --bin release_hits -- CAMPAIGN.yaml SIM_NAME MAX_MPA
//! Prints one line per stage with breakages and a total. The simulation's own stage loop is
//! replayed (equilibrium, breakage check, fragments, separation steps), as `run_stage` does.
use dembreak::campaign::Campaign;
use dembreak::oedometer::Simulation;
use std::collections::HashMap;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 4 {
        eprintln!("usage: release_hits CAMPAIGN.yaml SIM_NAME MAX_MPA");
        std::process::exit(2);
    }
    let (c, _) = Campaign::load(std::path::Path::new(&a[1])).expect("campaign");
    let spec = c
        .simulations
        .iter()
        .find(|s| s.name == a[2])
        .expect("simulation name");
    let max: f64 = a[3].parse::<f64>().expect("MAX_MPA") * 1e6;
    let mut sim = Simulation::new(spec.scene.clone()).expect("scene");
    let sep = sim.config.breakage.separation_steps;
    let (mut total, mut in_ramp, mut at_cap, mut inherited) = (0usize, 0usize, 0usize, 0usize);
    // Ratio of the release's force cap to the broken fragment's largest contact force.
    let mut cap_ratio = Vec::new();
    while sim.target + sim.config.loading.stress_increment <= max {
        sim.target += sim.config.loading.stress_increment;
        let (mut st, mut sr, mut sc) = (0, 0, 0);
        loop {
            sim.equilibrate(None).expect("equilibrium");
            let broken = sim.find_breaking();
            if broken.is_empty() {
                break;
            }
            let w = &sim.world;
            let mut rel: HashMap<u64, (bool, f64, bool)> = HashMap::new();
            let parent: HashMap<u64, u64> = w
                .particles
                .id
                .iter()
                .zip(&w.particles.parent)
                .map(|(&i, &p)| (i, p))
                .collect();
            for r in &w.release {
                // A sibling release (the two fragments of one parent) or an inherited one.
                let sib = r.id_a.abs_diff(r.id_b) == 1
                    && parent.contains_key(&r.id_a)
                    && parent.get(&r.id_a) == parent.get(&r.id_b);
                for id in [r.id_a, r.id_b] {
                    let e = rel.entry(id).or_insert((false, r.force_cap, true));
                    e.0 |= r.allowance > 0.0 && r.ramp <= 0.0;
                    e.2 &= sib;
                }
            }
            for &(slot, _, fmax) in &broken {
                st += 1;
                if let Some(&(capped, cap, sib)) = rel.get(&w.particles.id[slot]) {
                    if !sib {
                        inherited += 1;
                    }
                    if capped {
                        sc += 1;
                    } else {
                        sr += 1;
                    }
                    cap_ratio.push(cap / fmax.max(1e-12));
                }
            }
            sim.break_particles(&broken);
            let mut done = 0;
            while done < sep {
                let n = 100.min(sep - done);
                sim.servo_steps(n).expect("separation");
                done += n;
            }
            if sim.world.particles.len() > sim.config.stop.max_particles {
                break;
            }
        }
        if st > 0 {
            println!(
                "stage {:.3} MPa: {st} breakages, {} under an active release ({sr} ramping, {sc} held at the cap), N {}",
                sim.target / 1e6,
                sr + sc,
                sim.world.particles.len()
            );
        }
        total += st;
        in_ramp += sr;
        at_cap += sc;
        if sim.world.particles.len() > sim.config.stop.max_particles {
            println!("particle limit");
            break;
        }
    }
    cap_ratio.sort_by(f64::total_cmp);
    let q = |f: f64| {
        cap_ratio
            .get(((cap_ratio.len() as f64 - 1.0) * f).round() as usize)
            .copied()
            .unwrap_or(f64::NAN)
    };
    println!(
        "total: {total} breakages, {} under an active release ({in_ramp} ramping, {at_cap} held at the cap; {inherited} under an inherited release only); cap / own largest force of those: median {:.2}, 10 % {:.2}, 90 % {:.2}",
        in_ramp + at_cap,
        q(0.5),
        q(0.1),
        q(0.9)
    );
}
