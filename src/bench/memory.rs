//! Peak memory (resident set) per scene, each measured in its own process, and the fits of
//! bytes per particle, per contact and per listed pair.

use super::*;

/// A `kB` field of `/proc/self/status` (e.g. `VmHWM`, the peak resident set, or `VmRSS`),
/// in KiB; `None` where unavailable (not Linux).
pub fn proc_status_kib(field: &str) -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| {
        l.strip_prefix(field)
            .is_some_and(|rest| rest.starts_with(':'))
    })?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// Memory of one scene, measured in a process of its own ([`memory_child`]).
#[derive(Clone, Debug, PartialEq, Serialize, serde::Deserialize)]
pub struct MemoryPoint {
    /// Scene key.
    pub scene: String,
    /// Particles N.
    pub particles: usize,
    /// Contacts (touching pairs + sphere–wall contacts, each once) at the end.
    pub contacts: usize,
    /// Listed (Verlet) pairs at the end.
    pub listed_pairs: usize,
    /// Steps run after the build.
    pub steps: u64,
    /// Peak resident set of the process (build and steps), KiB (`VmHWM`).
    pub vm_hwm_kib: u64,
    /// Resident set at the end, KiB (`VmRSS`).
    pub vm_rss_kib: u64,
}

/// In this process: builds `scene`, runs `steps` steps on one thread and reads the peak and
/// current resident sets. Meant for a fresh process (peak RSS is process-wide).
pub fn memory_child(scene: Scene, steps: u64) -> Result<MemoryPoint, Error> {
    let mut w = scene.build()?;
    warm_up(&mut w, 1, steps)?;
    let hwm =
        proc_status_kib("VmHWM").ok_or_else(|| Error::input("no VmHWM in /proc/self/status"))?;
    let rss =
        proc_status_kib("VmRSS").ok_or_else(|| Error::input("no VmRSS in /proc/self/status"))?;
    Ok(MemoryPoint {
        scene: scene.key(),
        particles: w.particles.len(),
        contacts: contact_count(&w),
        listed_pairs: w.pairs.len(),
        steps,
        vm_hwm_kib: hwm,
        vm_rss_kib: rss,
    })
}

/// Runs [`memory_child`] for each scene in a process of its own: `exe bench --memory-child
/// KEY --steps STEPS` (its last stdout line is the JSON [`MemoryPoint`]).
pub fn memory_run(
    exe: &std::path::Path,
    scenes: &[Scene],
    steps: u64,
    mut on_point: impl FnMut(&MemoryPoint),
) -> Result<Vec<MemoryPoint>, Error> {
    let mut out = Vec::new();
    for s in scenes {
        let o = std::process::Command::new(exe)
            .args([
                "bench",
                "--memory-child",
                &s.key(),
                "--steps",
                &steps.to_string(),
            ])
            .output()
            .map_err(|e| Error::io(exe, e))?;
        if !o.status.success() {
            return Err(Error::Failed(format!(
                "memory child for scene {}: {}",
                s.key(),
                String::from_utf8_lossy(&o.stderr)
            )));
        }
        let text = String::from_utf8_lossy(&o.stdout);
        let line = text.lines().last().unwrap_or("");
        let p: MemoryPoint = serde_json::from_str(line)
            .map_err(|e| Error::input(format!("memory child output `{line}`: {e}")))?;
        on_point(&p);
        out.push(p);
    }
    Ok(out)
}

/// Least-squares line y = intercept + slope x.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinearFit {
    /// Slope dy/dx.
    pub slope: f64,
    /// Value at x = 0.
    pub intercept: f64,
    /// Coefficient of determination R^2.
    pub r2: f64,
}

impl LinearFit {
    /// The least-squares line through (`x`, `y`) (NaN fields for fewer than two distinct x).
    pub fn of(x: &[f64], y: &[f64]) -> Self {
        let n = x.len().min(y.len()) as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
        let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let syy: f64 = y.iter().map(|b| (b - my).powi(2)).sum();
        let slope = sxy / sxx;
        Self {
            slope,
            intercept: my - slope * mx,
            r2: if syy > 0.0 {
                sxy * sxy / (sxx * syy)
            } else {
                1.0
            },
        }
    }
}

/// The memory fits over the lattice scenes (also shown by
/// [`crate::cli::bench_tables::memory_table`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MemoryFits {
    /// Peak RSS (bytes) against N over the lattice scenes: slope = bytes per particle.
    pub per_particle: LinearFit,
    /// Peak RSS (bytes) against contacts over the lattice scenes: slope = bytes per contact.
    pub per_contact: LinearFit,
    /// Peak RSS (bytes) against listed pairs over the lattice scenes: bytes per listed pair.
    pub per_listed_pair: LinearFit,
}

/// Fits of the peak RSS over the lattice points (`n...` scenes; None for fewer than two).
pub fn memory_fits(points: &[MemoryPoint]) -> Option<MemoryFits> {
    let l: Vec<&MemoryPoint> = points.iter().filter(|p| p.scene.starts_with('n')).collect();
    if l.len() < 2 {
        return None;
    }
    let y: Vec<f64> = l.iter().map(|p| p.vm_hwm_kib as f64 * 1024.0).collect();
    let col = |f: &dyn Fn(&MemoryPoint) -> usize| l.iter().map(|p| f(p) as f64).collect::<Vec<_>>();
    Some(MemoryFits {
        per_particle: LinearFit::of(&col(&|p| p.particles), &y),
        per_contact: LinearFit::of(&col(&|p| p.contacts), &y),
        per_listed_pair: LinearFit::of(&col(&|p| p.listed_pairs), &y),
    })
}
