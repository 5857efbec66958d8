//! The text tables of `dembreak bench`, from what the benchmarks return ([`crate::bench`]):
//! the library returns data (the same results are printed as JSON lines with `--json` and
//! written with `--json-out`), the command line renders it here. Each function makes one
//! table, `\n`-terminated lines of aligned columns (the per-run row excepted), from the
//! results alone: it measures nothing, and computes only ratios, spreads and fits of what was
//! measured. Units are in the column headers (s, us, ns per particle-, contact- or pair-step,
//! MPa, MiB).

use crate::bench::{
    feature_spread, memory_fits, BenchResult, CrushResult, FeatureRun, FeatureVariant, MemoryPoint,
    Profile, Series, Spread,
};

/// Header of the aligned table printed by `dembreak bench` (see [`table_row`]).
pub fn table_header() -> String {
    format!(
        "{:<5} {:>6} {:>6} {:>4} {:>7} {:>9} {:>6} {:>12} {:>13} {:>11} {:>9} {:>9} {:>8}",
        "scene",
        "N",
        "dmax/d",
        "thr",
        "steps",
        "wall s",
        "cpu %",
        "p-steps/s",
        "p-steps/cpu-s",
        "contacts/s",
        "cont/part",
        "end MPa",
        "rebuilds"
    )
}

/// One aligned table row (`cpu %` = cpu_s / (threads × wall_s): the share of its cores the
/// run actually got).
pub fn table_row(r: &BenchResult) -> String {
    format!(
        "{:<5} {:>6} {:>6.1} {:>4} {:>7} {:>9.3} {:>6} {:>12.3e} {:>13} {:>11.3e} {:>9.2} {:>9.3} {:>8}",
        r.scene,
        r.particles,
        r.size_ratio,
        r.threads,
        r.steps,
        r.wall_s,
        r.cpu_s.map_or("-".to_string(), |c| format!(
            "{:.0}",
            100.0 * c / (r.wall_s * r.threads as f64)
        )),
        r.particle_steps_per_s,
        r.particle_steps_per_cpu_s
            .map_or("-".to_string(), |c| format!("{c:.3e}")),
        r.contacts_per_s,
        r.mean_contacts,
        r.end_stress_pa / 1e6,
        r.rebuilds
    )
}

/// The stage timers of a profiled run ([`Profile`]) as a multi-line table: per stage seconds,
/// microseconds per step, share of the wall time; `untimed_rate` (particle-steps/s of the
/// timed run at the same thread count) gives the overhead of the timers.
pub fn profile_table(p: &Profile, untimed_rate: Option<f64>) -> String {
    let c = &p.counters;
    let steps = p.steps.max(1) as f64;
    let mut stages = vec![
        ("integrate (kick, drift, walls)", c.integrate.seconds()),
        ("neighbour rebuild", c.neighbour_rebuild.seconds()),
        ("pair forces", c.pair_forces.seconds()),
        ("walls + second kick", c.gather.seconds()),
    ];
    let counted: f64 = stages.iter().map(|s| s.1).sum();
    stages.push(("other (outside the timers)", p.wall_s - counted));
    let mut out = format!(
        "stage timers, scene {} ({} particles), {} thread(s), {} steps, {:.3e} particle-steps/s with timers on",
        p.scene,
        p.particles,
        p.threads,
        p.steps,
        p.particle_steps_per_s()
    );
    if let Some(r) = untimed_rate {
        out.push_str(&format!(" ({r:.3e} in the timed run without timers)"));
    }
    out.push('\n');
    for (name, s) in stages {
        out.push_str(&format!(
            "  {name:<32} {s:>9.4} s {:>10.2} us/step {:>6.1} %  {:>7.1} ns/particle-step\n",
            s / steps * 1e6,
            s / p.wall_s * 100.0,
            s / (steps * p.particles as f64) * 1e9
        ));
    }
    let rb = c.rebuilds.max(1);
    out.push_str(&format!(
        "  neighbour rebuilds {} (one per {:.0} steps, {:.1} us each)\n",
        c.rebuilds,
        steps / rb as f64,
        c.neighbour_rebuild.seconds() / rb as f64 * 1e6
    ));
    out
}

/// A multi-line human report of one run.
pub fn crush_table(r: &CrushResult) -> String {
    let ph = &r.phases;
    let mut out = format!(
        "crush: {} thread(s){}: stages {:.3} -> {:.3} MPa ({}), {} rounds (at most {} in a stage), {} breakages, N {} -> {}, d_min {:.3} mm, generation <= {}, dt {:.3e} -> {:.3e} s\n",
        r.threads,
        if r.settings.is_empty() { String::new() } else { format!(" [{}]", r.settings.join(", ")) },
        r.start_target_pa / 1e6,
        r.end_target_pa / 1e6,
        r.stages,
        r.rounds,
        r.max_rounds_per_stage,
        r.breakages,
        r.particles_start,
        r.particles_end,
        r.d_min_end_m * 1e3,
        r.max_generation_end,
        r.dt_start_s,
        r.dt_end_s
    );
    out.push_str(&format!(
        "  wall {:.2} s, cpu {}, {} steps ({} equilibration, {} separation), {:.4e} particle-steps, {:.3e} particle-steps/s ({} per cpu-s), {} steps per breakage, {} rebuilds\n",
        r.wall_s,
        r.cpu_s.map_or("-".into(), |c| format!("{c:.2} s")),
        r.steps,
        r.equilibrate_steps,
        r.separation_steps,
        r.particle_steps as f64,
        r.particle_steps_per_s,
        r.particle_steps_per_cpu_s.map_or("-".into(), |c| format!("{c:.3e}")),
        r.steps_per_breakage.map_or("-".into(), |s| format!("{s:.1}")),
        r.rebuilds
    ));
    let pct = |s: f64| 100.0 * s / r.wall_s;
    for (name, s) in [
        ("equilibration", ph.equilibrate_s),
        ("separation steps", ph.separation_s),
        ("breakage checks", ph.breakage_check_s),
        ("fragmentation", ph.fragmentation_s),
        ("output", ph.output_s),
        ("other", ph.other_s),
        ("  of which neighbour rebuilds", ph.neighbour_rebuild_s),
        ("  of which pair forces", ph.pair_forces_s),
        ("    of which cross pairs", ph.pair_cross_s),
        ("  of which kick/drift/walls", ph.integrate_gather_s),
    ] {
        out.push_str(&format!("  {name:<30} {s:>9.3} s {:>6.1} %\n", pct(s)));
    }
    let sp = &r.pair_split;
    if sp.splits > 0 {
        let share = |x: Option<f64>| x.map_or("-".into(), |x| format!("{:.1} %", 100.0 * x));
        out.push_str(&format!(
            "  pair split: {} tasks, {} splits, cross pairs {} of the pairs, busiest segment {} of the internal pairs\n",
            sp.tasks,
            sp.splits,
            share(sp.cross_fraction),
            share(sp.busiest_share)
        ));
        out.push_str(&format!(
            "  pair tasks: cross phase slowest {:.3} s, balance {}; segment phase slowest {:.3} s, balance {} (mean task busy time / slowest)\n",
            sp.cross_slowest_s,
            share(sp.cross_balance),
            sp.segment_slowest_s,
            share(sp.segment_balance)
        ));
    }
    for g in r.searches.iter().flatten() {
        let m = |x: Option<f64>| x.map_or("-".into(), |x| format!("{x:.0}"));
        out.push_str(&format!(
            "  searches {:<11} {:>4}, {:>8} steps, median {:.0} (to stress {}, to unbalanced {}, KE peak at {:.0}); bound by stress {}, unbalanced {}, both {}, not reached {}; platen at its cap at {:.1} % of the checks\n",
            g.group,
            g.searches,
            g.steps,
            g.median_steps,
            m(g.median_steps_to_stress),
            m(g.median_steps_to_unbalanced),
            g.median_steps_to_ke_peak,
            g.bound_by_stress,
            g.bound_by_unbalanced,
            g.bound_by_both,
            g.not_reached,
            100.0 * g.speed_cap_share
        ));
    }
    out.push_str(&format!(
        "  end: sigma_v {:.3} MPa, e {:.4}; fingerprint {}\n",
        r.end_sigma_v_pa / 1e6,
        r.end_void_ratio,
        r.fingerprint
    ));
    out
}

/// The relative spread of `s`, in %, without decimals.
fn pct(s: &Spread) -> String {
    format!("{:.0}", 100.0 * s.relative())
}

/// The summary table of [`crate::bench::run_rounds`]: per scene × threads the medians over the rounds and
/// the relative spread (max - min) / median of the time per particle-step.
pub fn series_table(series: &[Series]) -> String {
    let mut out = format!(
        "{:<7} {:>7} {:>6} {:>4} {:>6} {:>9} {:>9} {:>11} {:>11} {:>9} {:>9} {:>9} {:>7} {:>5} {:>9} {:>8}\n",
        "scene",
        "N",
        "dmax/d",
        "thr",
        "rounds",
        "cont/part",
        "pairs/p",
        "p-steps/s",
        "contacts/s",
        "ns/p-step",
        "ns/c-step",
        "ns/pair",
        "spread%",
        "cpu%",
        "cpu ns/p",
        "spread%"
    );
    for s in series {
        out.push_str(&format!(
            "{:<7} {:>7} {:>6.1} {:>4} {:>6} {:>9.2} {:>9.2} {:>11.3e} {:>11.3e} {:>9.1} {:>9.1} {:>9.1} {:>7} {:>5.0} {:>9.1} {:>8}\n",
            s.scene,
            s.particles,
            s.size_ratio,
            s.threads,
            s.ns_per_particle_step.rounds,
            s.mean_contacts,
            s.listed_pairs_per_particle,
            s.particle_steps_per_s.median,
            s.contacts_per_s.median,
            s.ns_per_particle_step.median,
            s.ns_per_contact_step.median,
            s.ns_per_listed_pair_step.median,
            pct(&s.ns_per_particle_step),
            100.0 * s.cpu_share.median,
            s.cpu_ns_per_particle_step.median,
            pct(&s.cpu_ns_per_particle_step)
        ));
    }
    out
}

/// Scaling with N over the lattice scenes of `series` at thread count `threads`: per N the
/// ns per particle-step and per contact-step, and their ratio to the smallest N (1 = linear
/// cost). Empty if fewer than two lattice scenes ran.
pub fn scaling_table(series: &[Series], threads: usize) -> String {
    let mut l: Vec<&Series> = series
        .iter()
        .filter(|s| s.scene.starts_with('n') && s.threads == threads)
        .collect();
    if l.len() < 2 {
        return String::new();
    }
    l.sort_by_key(|s| s.particles);
    let (p0, c0, q0) = (
        l[0].ns_per_particle_step.median,
        l[0].ns_per_contact_step.median,
        l[0].cpu_ns_per_particle_step.median,
    );
    let mut out = format!(
        "scaling with N ({threads} thread(s), medians; range = min..max over the rounds; rel = over the smallest N; cpu = CPU time)\n{:>8} {:>9} {:>11} {:>11} {:>9} {:>13} {:>9} {:>8} {:>8} {:>9} {:>9} {:>8}\n",
        "N", "cont/part", "p-steps/s", "contacts/s", "ns/p-step", "range", "ns/c-step", "rel p", "rel c", "cpu ns/p", "cpu ns/c", "rel cpu"
    );
    for s in l {
        let p = &s.ns_per_particle_step;
        out.push_str(&format!(
            "{:>8} {:>9.2} {:>11.3e} {:>11.3e} {:>9.1} {:>13} {:>9.1} {:>8.3} {:>8.3} {:>9.1} {:>9.1} {:>8.3}\n",
            s.particles,
            s.mean_contacts,
            s.particle_steps_per_s.median,
            s.contacts_per_s.median,
            p.median,
            format!("{:.1}..{:.1}", p.min, p.max),
            s.ns_per_contact_step.median,
            p.median / p0,
            s.ns_per_contact_step.median / c0,
            s.cpu_ns_per_particle_step.median,
            s.cpu_ns_per_contact_step.median,
            s.cpu_ns_per_particle_step.median / q0
        ));
    }
    out
}

/// Cost per contact against the size range, at thread count `threads`: per scene ns per
/// contact-step, per particle-step and per listed pair, with the ratio of the ns per
/// contact-step to that of the 1:1 reference (scene b if it ran, else the first monodisperse
/// scene). Empty without a monodisperse and a polydisperse scene.
pub fn size_range_table(series: &[Series], threads: usize) -> String {
    let s: Vec<&Series> = series.iter().filter(|s| s.threads == threads).collect();
    let mono = s
        .iter()
        .find(|s| s.scene == "b")
        .or_else(|| s.iter().find(|s| s.size_ratio < 1.0 + 1e-9));
    let (Some(mono), true) = (mono, s.iter().any(|s| s.size_ratio > 1.0 + 1e-9)) else {
        return String::new();
    };
    let (c0, q0) = (
        mono.ns_per_contact_step.median,
        mono.cpu_ns_per_contact_step.median,
    );
    let mut out = format!(
        "cost per contact against the size range ({threads} thread(s), medians; reference 1:1 = scene {}; cpu = CPU time)\n{:<7} {:>7} {:>6} {:>9} {:>9} {:>9} {:>13} {:>9} {:>9} {:>9} {:>9}\n",
        mono.scene, "scene", "N", "dmax/d", "cont/part", "ns/p-step", "ns/c-step", "range", "ns/pair", "c / 1:1", "cpu ns/c", "cpu / 1:1"
    );
    for x in s {
        let c = &x.ns_per_contact_step;
        out.push_str(&format!(
            "{:<7} {:>7} {:>6.1} {:>9.2} {:>9.1} {:>9.1} {:>13} {:>9.1} {:>9.3} {:>9.1} {:>9.3}\n",
            x.scene,
            x.particles,
            x.size_ratio,
            x.mean_contacts,
            x.ns_per_particle_step.median,
            c.median,
            format!("{:.1}..{:.1}", c.min, c.max),
            x.ns_per_listed_pair_step.median,
            c.median / c0,
            x.cpu_ns_per_contact_step.median,
            x.cpu_ns_per_contact_step.median / q0
        ));
    }
    out
}

/// Speed-up of each thread count over one thread, per scene: median wall time per step at 1
/// thread over that at t threads, and the range of the per-round ratios (round k at 1 thread
/// against round k at t threads). Empty if no scene ran at 1 and at more threads.
pub fn speedup_table(series: &[Series]) -> String {
    let mut out = String::new();
    for one in series.iter().filter(|s| s.threads == 1) {
        for many in series
            .iter()
            .filter(|s| s.scene == one.scene && s.threads > 1)
        {
            if out.is_empty() {
                out.push_str(&format!(
                    "speed-up over one thread (median wall time per step at 1 thread / at t threads; range of the per-round ratios; cpu% = share of its t cores the t-thread run got; per-cpu = CPU time per step at 1 thread / at t threads)\n{:<7} {:>7} {:>4} {:>11} {:>11} {:>8} {:>13} {:>11} {:>5} {:>8}\n",
                    "scene", "N", "thr", "p-steps/s 1", "p-steps/s t", "speed-up", "range", "efficiency", "cpu%", "per-cpu"
                ));
            }
            let per_round: Vec<f64> = one
                .runs
                .iter()
                .zip(&many.runs)
                .map(|(a, b)| b.particle_steps_per_s / a.particle_steps_per_s)
                .collect();
            let r = Spread::of(&per_round);
            let sp = many.particle_steps_per_s.median / one.particle_steps_per_s.median;
            out.push_str(&format!(
                "{:<7} {:>7} {:>4} {:>11.3e} {:>11.3e} {:>8.2} {:>13} {:>10.0}% {:>5.0} {:>8.3}\n",
                one.scene,
                one.particles,
                many.threads,
                one.particle_steps_per_s.median,
                many.particle_steps_per_s.median,
                sp,
                format!("{:.2}..{:.2}", r.min, r.max),
                100.0 * sp / many.threads as f64,
                100.0 * many.cpu_share.median,
                one.cpu_ns_per_particle_step.median / many.cpu_ns_per_particle_step.median
            ));
        }
    }
    out
}

/// The table of [`crate::bench::run_features`]: every variant's median wall and CPU ns per particle-step
/// with their spreads, then per feature the OFF time over the numerically-zero ON time
/// (median of the per-round ratios, and their range; CPU time and wall time): below 1,
/// switching the feature off removes work. The OFF path is the kernel compiled without the
/// feature's code, i.e. what a build without the feature would run.
pub fn features_table(runs: &[FeatureRun]) -> String {
    let rounds = runs.iter().map(|r| r.round).max().map_or(0, |m| m + 1);
    let mut out = format!(
        "features: ns per particle-step, median of {rounds} round(s) (cpu = CPU time of the process, wall = wall clock)\n{:<34} {:>9} {:>13} {:>8} {:>9} {:>13} {:>8}\n",
        "variant", "cpu ns/p", "range", "spread%", "wall ns/p", "range", "spread%"
    );
    for v in FeatureVariant::ALL {
        let c = feature_spread(runs, v, |r| r.cpu_ns_per_particle_step);
        let s = feature_spread(runs, v, |r| r.ns_per_particle_step);
        out.push_str(&format!(
            "{:<34} {:>9.1} {:>13} {:>8} {:>9.1} {:>13} {:>8}\n",
            v.label(),
            c.median,
            format!("{:.1}..{:.1}", c.min, c.max),
            pct(&c),
            s.median,
            format!("{:.1}..{:.1}", s.min, s.max),
            pct(&s)
        ));
    }
    out.push_str(&format!(
        "\n{:<18} {:<28} {:<32} {:>9} {:>11} {:>9} {:>11}\n",
        "feature", "OFF", "ON, numerically zero", "cpu OFF/ON", "range", "wall OFF/ON", "range"
    ));
    for (name, off, on) in FeatureVariant::PAIRS {
        let ratios = |f: &dyn Fn(&FeatureRun) -> f64| {
            Spread::of(
                &(0..rounds)
                    .filter_map(|k| {
                        let a = runs.iter().find(|r| r.round == k && r.variant == off)?;
                        let b = runs.iter().find(|r| r.round == k && r.variant == on)?;
                        Some(f(a) / f(b))
                    })
                    .collect::<Vec<_>>(),
            )
        };
        let c = ratios(&|r| r.cpu_ns_per_particle_step);
        let s = ratios(&|r| r.wall_s);
        out.push_str(&format!(
            "{:<18} {:<28} {:<32} {:>9.3} {:>11} {:>9.3} {:>11}\n",
            name,
            off.label(),
            on.label(),
            c.median,
            format!("{:.3}..{:.3}", c.min, c.max),
            s.median,
            format!("{:.3}..{:.3}", s.min, s.max)
        ));
    }
    out
}

/// Table of the memory points, then the fits over the lattice scenes; every scene's peak
/// RSS above the fitted intercept is also given per particle.
pub fn memory_table(points: &[MemoryPoint]) -> String {
    let fits = memory_fits(points);
    let base = fits.map_or(0.0, |f| f.per_particle.intercept);
    let mut out = format!(
        "memory: peak RSS (VmHWM) of one process per scene\n{:<7} {:>8} {:>9} {:>9} {:>11} {:>11} {:>14}\n",
        "scene", "N", "contacts", "pairs", "VmHWM MiB", "VmRSS MiB", "(HWM-c0)/N B"
    );
    for p in points {
        out.push_str(&format!(
            "{:<7} {:>8} {:>9} {:>9} {:>11.1} {:>11.1} {:>14.0}\n",
            p.scene,
            p.particles,
            p.contacts,
            p.listed_pairs,
            p.vm_hwm_kib as f64 / 1024.0,
            p.vm_rss_kib as f64 / 1024.0,
            (p.vm_hwm_kib as f64 * 1024.0 - base) / p.particles as f64
        ));
    }
    if let Some(f) = fits {
        out.push_str(&format!(
            "fit over the lattice scenes: peak RSS = {:.1} MiB + {:.0} B x N (R^2 = {:.5}) = {:.1} MiB + {:.0} B x contacts = {:.1} MiB + {:.0} B x listed pairs\n",
            f.per_particle.intercept / 1048576.0,
            f.per_particle.slope,
            f.per_particle.r2,
            f.per_contact.intercept / 1048576.0,
            f.per_contact.slope,
            f.per_listed_pair.intercept / 1048576.0,
            f.per_listed_pair.slope
        ));
    }
    out
}
