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

/// `dembreak slurm`: the script written and how to submit, watch and resubmit it.
pub fn slurm_job(job: &crate::campaign::slurm::SlurmJob) -> String {
    use crate::campaign::slurm::shell_quote;
    let q = |p: &Path| shell_quote(&p.to_string_lossy());
    let mut s = format!(
        "wrote {} ({} array tasks, one per simulation)\n",
        job.script.display(),
        job.tasks.len()
    );
    s.push_str(&format!("submit:        sbatch {}\n", q(&job.script)));
    s.push_str(&format!(
        "watch:         squeue --me; dembreak status {}\n",
        q(&job.out)
    ));
    s.push_str(&format!(
        "resubmit task: sbatch --array=K {}   (a killed task resumes from its checkpoint)\n",
        q(&job.script)
    ));
    s.push_str(&format!(
        "when done:     dembreak summary {}\n",
        q(&job.out)
    ));
    for (k, name) in job.tasks.iter().enumerate() {
        s.push_str(&format!("  task {k:<4} {name}\n"));
    }
    s
}

/// `dembreak export`: one line per ParaView file written.
pub fn export(report: &crate::campaign::paraview::ExportReport) -> String {
    report
        .written
        .iter()
        .map(|(p, n)| format!("wrote {} ({n} time steps)\n", p.display()))
        .collect()
}
