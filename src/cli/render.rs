//! Text of the commands' results, from the data the library returns.

use crate::analysis::{GroupSummary, SimulationSummary};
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

/// `dembreak summary`: the aligned text table of the summaries, one line per simulation, then
/// one per group (values mean±std).
pub fn summary_table(sims: &[SimulationSummary], groups: &[GroupSummary]) -> String {
    let mut rows: Vec<Vec<String>> = vec![COLUMNS.iter().map(|s| s.to_string()).collect()];
    for s in sims {
        if let Some(err) = &s.error {
            rows.push(vec![s.name.clone(), format!("error: {err}")]);
            continue;
        }
        rows.push(vec![
            s.name.clone(),
            s.criterion.clone().unwrap_or_default(),
            fmt_opt(s.weibull_modulus, 1.0, 2),
            s.seed.map_or("-".into(), |v| v.to_string()),
            s.status.clone().unwrap_or_default(),
            s.stop_reason
                .clone()
                .filter(|r| !r.is_empty())
                .unwrap_or("-".into()),
            s.n_particles.map_or("-".into(), |v| v.to_string()),
            s.n_broken.map_or("-".into(), |v| v.to_string()),
            fmt_opt(s.final_stress_pa, 1e-6, 2),
            fmt_opt(s.equilibrium_stress_pa, 1e-6, 2),
            fmt_opt(s.yield_stress_pa, 1e-6, 2),
            fmt_opt(s.yield_normalised_stress, 1.0, 3),
            fmt_opt(s.yield_mean_coordination, 1.0, 2),
            fmt_opt(s.ncl_slope, 1.0, 3),
            fmt_opt(s.ncl_law_slope, 1.0, 3),
            fmt_opt(s.ncl_r2, 1.0, 3),
            fmt_opt(s.fractal_dimension, 1.0, 2),
            match (s.fractal_d_min_m, s.fractal_d_max_m) {
                (Some(a), Some(b)) => format!("{:.3}-{:.3}", a * 1e3, b * 1e3),
                _ => "-".into(),
            },
            fmt_opt(s.final_void_ratio, 1.0, 4),
            fmt_opt(s.work_surface_slope_j_m2, 1.0, 1),
            fmt_opt(s.wall_s, 1.0, 0),
        ]);
    }
    for g in groups {
        rows.push(vec![
            format!("{} ({} seeds)", g.name, g.n_simulations),
            g.criterion.clone().unwrap_or_default(),
            fmt_opt(g.weibull_modulus, 1.0, 2),
            "mean±std".into(),
            String::new(),
            String::new(),
            fmt_mean_std(g, "n_particles", 1.0, 0),
            fmt_mean_std(g, "n_broken", 1.0, 0),
            fmt_mean_std(g, "final_stress_pa", 1e-6, 2),
            fmt_mean_std(g, "equilibrium_stress_pa", 1e-6, 2),
            fmt_mean_std(g, "yield_stress_pa", 1e-6, 2),
            fmt_mean_std(g, "yield_normalised_stress", 1.0, 3),
            fmt_mean_std(g, "yield_mean_coordination", 1.0, 2),
            fmt_mean_std(g, "ncl_slope", 1.0, 3),
            String::new(),
            fmt_mean_std(g, "ncl_r2", 1.0, 3),
            fmt_mean_std(g, "fractal_dimension", 1.0, 2),
            String::new(),
            fmt_mean_std(g, "final_void_ratio", 1.0, 4),
            fmt_mean_std(g, "work_surface_slope_j_m2", 1.0, 1),
            fmt_mean_std(g, "wall_s", 1.0, 0),
        ]);
    }
    let ncol = COLUMNS.len();
    let mut width = vec![0usize; ncol];
    for r in rows.iter().filter(|r| r.len() == ncol) {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let mut text = String::new();
    for r in &rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let w = if r.len() == ncol { width[i] } else { 0 };
                let pad = w.saturating_sub(c.chars().count());
                if i == 0 || r.len() != ncol {
                    format!("{c}{}", " ".repeat(pad))
                } else {
                    format!("{}{c}", " ".repeat(pad))
                }
            })
            .collect();
        text.push_str(line.join("  ").trim_end());
        text.push('\n');
    }
    text
}

/// Column headers of the summary table.
const COLUMNS: [&str; 21] = [
    "name",
    "crit",
    "m",
    "seed",
    "status",
    "stop",
    "N",
    "broken",
    "sigma_end_MPa",
    "sigma_eq_MPa",
    "sigma_y_MPa",
    "cs_y/s0",
    "Z_y",
    "ncl_slope",
    "law",
    "ncl_R2",
    "D",
    "D_range_mm",
    "e_end",
    "W/dS_J/m2",
    "wall_s",
];

/// `v` × `scale` with `decimals` decimals, `-` when absent or not finite.
fn fmt_opt(v: Option<f64>, scale: f64, decimals: usize) -> String {
    match v {
        Some(x) if x.is_finite() => format!("{:.*}", decimals, x * scale),
        _ => "-".into(),
    }
}

/// The mean±std of metric `key` of group `g` (× `scale`), or the mean alone without a std.
fn fmt_mean_std(g: &GroupSummary, key: &str, scale: f64, decimals: usize) -> String {
    let m = g.mean.get(key).copied().flatten();
    let s = g.std.get(key).copied().flatten();
    match (m, s) {
        (Some(_), Some(_)) => format!(
            "{}±{}",
            fmt_opt(m, scale, decimals),
            fmt_opt(s, scale, decimals)
        ),
        _ => fmt_opt(m, scale, decimals),
    }
}
