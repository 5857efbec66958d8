//! Of the grains nearest to breaking in a checkpoint (characteristic stress / strength above a
//! threshold), how many are fragments whose sibling-overlap release is still active, and how
//! large a share of their largest contact force is the sibling contact.
//! Usage: cargo run --release -p dembreak-tools --bin release_share -- FILE.ckpt [THRESHOLD]
use dembreak::breakage::stress::principal_stresses;
use dembreak::oedometer::Simulation;
use std::collections::HashSet;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sim = Simulation::load_checkpoint(std::path::Path::new(&args[1])).unwrap();
    let thr: f64 = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(0.8);
    let w = &sim.world;
    let p = &w.particles;
    let in_release: HashSet<u64> = w.release.iter().flat_map(|r| [r.id_a, r.id_b]).collect();
    let loads = w.particle_loads();
    let crit = sim.config.breakage.criterion;
    let (mut near, mut near_rel) = (0, 0);
    for i in 0..p.len() {
        if !p.strength[i].is_finite() {
            continue;
        }
        let pr = principal_stresses(loads.stress[i]);
        let cs = crit.characteristic_stress(&pr.values, loads.fmax[i], 2.0 * p.radius[i]);
        if cs >= thr * p.strength[i] {
            near += 1;
            if in_release.contains(&p.id[i]) {
                near_rel += 1;
            }
        }
    }
    println!(
        "N {} in release {} ({:.1} %); cs/strength >= {thr}: {near}, of which in release {near_rel}",
        p.len(),
        in_release.len(),
        100.0 * in_release.len() as f64 / p.len() as f64
    );
}
