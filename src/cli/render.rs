//! Text of the commands' results, from the data the library returns.

use crate::campaign::{Campaign, Outcome, RunSummary, SimStatus};
use std::path::Path;

/// `dembreak validate`: the campaign, its hash and one line per simulation.
pub fn validated(file: &Path, c: &Campaign) -> String {
    let mut s = format!(
        "{}: OK: campaign {}, {} simulations, hash {}\n",
        file.display(),
        c.name,
        c.simulations.len(),
        c.hash()
    );
    for sim in &c.simulations {
        s.push_str(&format!(
            "  {:<28} criterion {:<6} m {:<5} seed {:<4} {} grains, to {:.3} MPa\n",
            sim.name,
            sim.criterion.name(),
            sim.weibull_modulus,
            sim.seed,
            sim.scene.sample.n_particles,
            sim.scene.stop.max_stress / 1e6
        ));
    }
    s
}

/// One line summing up a run.
pub fn run_summary(s: &RunSummary) -> String {
    let done = s.count(|o| matches!(o, Outcome::Done(_)));
    let failed = s.count(|o| matches!(o, Outcome::Failed(_)));
    let errors = s.count(|o| matches!(o, Outcome::Error(_)));
    let skipped = s.count(|o| matches!(o, Outcome::Skipped(_)));
    format!(
        "{}: {done} done, {failed} failed, {errors} stopped on errors, {skipped} finished before",
        s.out.display()
    )
}

/// `dembreak status`: one line per simulation, then the counts of each state.
pub fn status(st: &[SimStatus]) -> String {
    let mut s = String::new();
    for x in st {
        s.push_str(&x.to_string());
        s.push('\n');
    }
    let count = |w: &str| st.iter().filter(|x| x.state.word() == w).count();
    s.push_str(&format!(
        "{} simulations: {} done, {} failed, {} running, {} interrupted, {} pending\n",
        st.len(),
        count("done"),
        count("failed"),
        count("running"),
        count("interrupted"),
        count("pending")
    ));
    s
}
