//! Per-simulation metrics read from the HDF5 files of a folder, their mean and spread across
//! seeds, and the JSON output of `dembreak summary DIR --json` (the aligned table is rendered
//! by the command line, [`crate::cli::render::summary_table`]). Definitions:
//! `docs/analysis.md`.

use super::metrics::{
    compression_law_slope, fractal_dimension, fractal_dimension_cumulative, interpolate, mean_std,
    ncl_fit, ncl_fit_between, particle_steps, proportional_fit, size_class_counts, yield_point,
    FractalFit, NCL_SHORT_SPAN,
};
use super::trace::{breakage_trace, BreakageTrace};
use crate::breakage::{Criterion, WeibullStrength};
use crate::error::Error;
use crate::io::{read_breakage, read_header, read_series, read_snapshot, SeriesRow, Snapshot};
use crate::oedometer::{SceneConfig, StopReason};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A yield needs at least this many breakages by the end of the run ...
pub const YIELD_MIN_BREAKAGES: u64 = 5;
/// ... and at least this fraction of the initial particle count.
pub const YIELD_MIN_BREAKAGE_FRACTION: f64 = 0.01;

/// Metrics of one snapshot (the evolution with stress).
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SnapshotMetrics {
    /// Snapshot number.
    pub index: u32,
    /// Vertical stress, Pa.
    pub sigma_v_pa: f64,
    /// Void ratio.
    pub void_ratio: f64,
    /// Number of particles (sum of the size-class counts).
    pub n_particles: u64,
    /// Mean characteristic stress of all particles over the initial Weibull strength
    /// (`None` when the snapshot has no particle arrays).
    pub mean_char_stress_normalised: Option<f64>,
    /// Same, over the load-carrying particles only (more than one contact).
    pub mean_char_stress_loaded_normalised: Option<f64>,
    /// Fractal dimension D over the straight range of the size distribution
    /// ([`crate::analysis::metrics::fractal_dimension`]; `None` when it has none).
    pub fractal_dimension: Option<f64>,
    /// R^2 of that fit.
    pub fractal_r2: Option<f64>,
    /// Size classes in the straight range.
    pub fractal_classes: Option<usize>,
    /// Diameter of the finest class of the range, m.
    pub fractal_d_min_m: Option<f64>,
    /// Diameter of the coarsest class of the range, m.
    pub fractal_d_max_m: Option<f64>,
    /// Intercept a of the fitted line log10 n = a - D log10 d (d in m, n the class count).
    pub fractal_intercept: Option<f64>,
    /// D by the older, cumulative rule: -slope of ln N(>= d) against ln d over every class of
    /// at least 10 particles ([`crate::analysis::metrics::fractal_dimension_cumulative`];
    /// `None` with fewer than 3 such classes). Not the straight-range rule of
    /// `fractal_dimension`: kept for the committed speed-against-error tables.
    pub fractal_dimension_cumulative: Option<f64>,
    /// Diameter of the finest particle, m (`None` when the snapshot has no particle arrays).
    pub finest_diameter_m: Option<f64>,
    /// Particles finer than [`FINE_DIAMETER_M`] (`None` without particle arrays).
    pub n_fine: Option<u64>,
    /// Mass fraction of the size classes below [`PAPER_P_DIAMETER_M`]: the class of
    /// 2 mm x 2^(-2/3) = 1.2599 mm and finer, the grains broken at least twice, from the
    /// snapshot's `sizes` (`None` when it has no size classes). The paper's p run has more
    /// than 0.9 at 17 MPa.
    pub mass_finer_1260um: Option<f64>,
}

/// The diameter of the paper's statement on its p run, more than 90 % of the mass finer than
/// 1.26 mm at 17 MPa, m: the rounded diameter of the second generation of the equal-halves
/// split of 2 mm grains (1.2599 mm), which therefore counts as finer.
pub const PAPER_P_DIAMETER_M: f64 = 1.26e-3;

/// Mass fraction of the classes of `sizes` whose diameter is below `d` (m; classes within
/// 1e-6 relative of `d` count as not finer); `None` without classes.
pub fn mass_finer_than(sizes: &crate::io::SizeClasses, d: f64) -> Option<f64> {
    (!sizes.diameter.is_empty()).then(|| {
        sizes
            .diameter
            .iter()
            .zip(&sizes.mass_fraction)
            .filter(|(&dk, _)| dk < d * (1.0 - 1e-6))
            .fold(0.0, |acc, (_, &m)| acc + m)
    })
}

/// The diameter below which a grain is a fine in the summary's fine measures
/// ([`SnapshotMetrics::n_fine`], [`SimulationSummary::breakage_trace`]): 0.1 mm, a twentieth of
/// the paper's grains, about 13 generations of equal-halves breakage below them.
pub const FINE_DIAMETER_M: f64 = 1e-4;

/// Metrics of one simulation (one object of the JSON array). `None` = null = undefined.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct SimulationSummary {
    /// Always false (group objects have `group: true`).
    pub group: bool,
    /// Simulation name (root attribute `name`, else the file stem).
    pub name: String,
    /// The main file.
    pub file: String,
    /// Root attribute `status`: running, done, failed, interrupted.
    pub status: Option<String>,
    /// Breakage criterion (q, p, sigma1, fmax).
    pub criterion: Option<String>,
    /// Random seed.
    pub seed: Option<u64>,
    /// Weibull modulus m.
    pub weibull_modulus: Option<f64>,
    /// Number of recorded stages (rows of /series).
    pub n_stages: usize,
    /// Number of snapshots.
    pub n_snapshots: usize,
    /// Yield stress sigma_y, Pa: kink of the two-segment fit of log e vs log sigma_v over the
    /// equilibrium stages up to twice the kink.
    pub yield_stress_pa: Option<f64>,
    /// Whether the run reaches twice its yield stress, so that `yield_stress_pa` no longer
    /// moves as it goes on (false: the kink of the whole, shorter, curve).
    pub yield_stable: Option<bool>,
    /// Void ratio at the kink, e_y.
    pub yield_void_ratio: Option<f64>,
    /// Compression slope before yield, -d log e / d log sigma_v.
    pub yield_pre_slope: Option<f64>,
    /// Initial Weibull strength sigma0(d0) of the criterion (k * fmax_strength at the
    /// reference diameter, scaled to the grain diameter), Pa.
    pub initial_strength_pa: Option<f64>,
    /// The diametric-compression factor k of every criterion (its characteristic stress of a
    /// sphere between two opposite forces F, over F/d^2; `Criterion::diametric_factor`), by
    /// criterion name: q 0.900, p 0.637, sigma1 1.910, fmax 1. The same for every run; here so
    /// that scripts read the factors instead of copying them.
    pub diametric_factors: BTreeMap<String, f64>,
    /// Snapshot nearest the yield stress.
    pub yield_snapshot: Option<u32>,
    /// Its vertical stress, Pa.
    pub yield_snapshot_sigma_pa: Option<f64>,
    /// Mean characteristic stress of all particles at that snapshot over the initial
    /// strength (paper: ~0.3).
    pub yield_normalised_stress: Option<f64>,
    /// Same over the load-carrying particles (> 1 contact).
    pub yield_normalised_stress_loaded: Option<f64>,
    /// `yield_normalised_stress` interpolated linearly in sigma_v between the two snapshots
    /// that bracket sigma_y (null when sigma_y is outside the snapshots' range).
    pub yield_normalised_stress_interp: Option<f64>,
    /// Mean coordination number at yield (series interpolated at sigma_y).
    pub yield_mean_coordination: Option<f64>,
    /// NCL slope -d log e / d log sigma_v over the stages at or beyond yield.
    pub ncl_slope: Option<f64>,
    /// R^2 of that line.
    pub ncl_r2: Option<f64>,
    /// Stages in that fit.
    pub ncl_points: Option<usize>,
    /// NCL slope over the matched range sigma_y <= sigma_v <= [`NCL_SHORT_SPAN`] sigma_y (1.4
    /// times the yield), the stages at equilibrium, the same fit as `ncl_slope`; `None`
    /// without a yield, for a run that did not reach that upper stress in equilibrium (its
    /// range would be shorter) or with fewer than 3 stages in the range.
    pub ncl_slope_short: Option<f64>,
    /// Stages of that fit.
    pub ncl_short_points: Option<usize>,
    /// The compression law's slope 1 / (2 b), b = 3/m (volume size effect).
    pub ncl_law_slope: Option<f64>,
    /// Fractal dimension D at the last snapshot, over the straight range of its size
    /// distribution (null when it has none: `fractal_note` says why).
    pub fractal_dimension: Option<f64>,
    /// R^2 of that fit.
    pub fractal_r2: Option<f64>,
    /// Size classes in that fit.
    pub fractal_classes: Option<usize>,
    /// Diameter of the finest class of the range, m.
    pub fractal_d_min_m: Option<f64>,
    /// Diameter of the coarsest class of the range, m.
    pub fractal_d_max_m: Option<f64>,
    /// Intercept a of the fitted line log10 n = a - D log10 d (d in m, n the class count).
    pub fractal_intercept: Option<f64>,
    /// Why there is no fractal dimension at the last snapshot (null when there is one).
    pub fractal_note: Option<String>,
    /// Work per unit solid volume over new surface per unit solid volume, J/m^2:
    /// W/V_s = slope (S - S0)/V_s fitted through the origin (paper eq. 16).
    pub work_surface_slope_j_m2: Option<f64>,
    /// R^2 of that proportionality.
    pub work_surface_r2: Option<f64>,
    /// Vertical stress of the last stage, Pa.
    pub final_stress_pa: Option<f64>,
    /// Void ratio of the last stage (solid volume net of overlaps).
    pub final_void_ratio: Option<f64>,
    /// Void ratio of the last stage with the plain sum of sphere volumes (null in files
    /// written before it was recorded).
    pub final_void_ratio_nominal: Option<f64>,
    /// Vertical stress of the last stage that reached equilibrium, Pa. A run that a guard
    /// stops inside a stage (the time step or the particle count in the middle of an
    /// avalanche) records that stage short of equilibrium, and its `final_stress_pa` is then
    /// a transient: the fragments' release can push the platen's stress far past the target
    /// (a paper-study run stopped at a recorded 29.8 MPa in the stage to 21.4 MPa). This is
    /// the stress the sample last carried in equilibrium; equal to `final_stress_pa` when the
    /// last stage reached equilibrium; null when no stage did.
    pub equilibrium_stress_pa: Option<f64>,
    /// Void ratio at that stage (solid volume net of overlaps).
    pub equilibrium_void_ratio: Option<f64>,
    /// Particle count at that stage.
    pub equilibrium_n_particles: Option<u64>,
    /// Stages recorded short of equilibrium (left out of the yield and NCL fits).
    pub n_stages_not_equilibrium: usize,
    /// Particle count at the last stage.
    pub n_particles: Option<u64>,
    /// Particle count of the prepared sample (configuration).
    pub n_particles_initial: Option<u64>,
    /// Cumulative breakages at the last stage.
    pub n_broken: Option<u64>,
    /// The most breakages recorded in one stage (`/series` n_broken differences, the first
    /// stage's from 0): the largest avalanche.
    pub max_stage_breakages: Option<u64>,
    /// The recorded vertical stress of that stage, Pa (the first such stage on a tie).
    pub max_stage_breakages_sigma_pa: Option<f64>,
    /// Root attribute `stop_reason`.
    pub stop_reason: Option<String>,
    /// False when the run ended on the wall-clock guard (`stop_reason` `wall_clock`,
    /// `stop.wall_clock_s`): where it stopped then depends on the machine's speed and load,
    /// so its end values (final stress, N, NCL, D) are not comparable with another run's;
    /// such runs are left out of the groups' means. True for every other file analysed.
    pub comparable: bool,
    /// Wall-clock time at the last stage, s.
    pub wall_s: Option<f64>,
    /// The run's cost in particle-steps, sum over the recorded stages of the stage's particle
    /// count times its time steps (the last entry of `particle_steps_by_stage`; 0 for no
    /// stage): deterministic, unlike `wall_s`.
    pub particle_steps: Option<f64>,
    /// The cost in particle-steps up to the end of each recorded stage, cumulative, one per
    /// `/series` row ([`crate::analysis::metrics::particle_steps`]): the cost of a run to the
    /// stress of any of its stages, e.g. the last one that two runs both recorded.
    pub particle_steps_by_stage: Vec<f64>,
    /// Metrics of every snapshot (evolution with stress).
    pub snapshots: Vec<SnapshotMetrics>,
    /// The line of descent of the fine breakages (grains finer than [`FINE_DIAMETER_M`]), from
    /// the breakage record ([`super::trace`]); null for a file without a record (written
    /// before it existed) or with no breakage.
    pub breakage_trace: Option<BreakageTrace>,
    /// Remarks (defaults assumed, a snapshot unreadable, why a metric is null).
    pub notes: Vec<String>,
    /// Why the file could not be analysed at all.
    pub error: Option<String>,
    /// Grouping key (not serialised): the configuration with the seed cleared when it
    /// parses, else the name without its seed part with the criterion and modulus.
    #[serde(skip)]
    pub settings_key: String,
}

/// Mean (and spread) of the metrics over the simulations that differ only by their seed.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct GroupSummary {
    /// Always true.
    pub group: bool,
    /// Group name: the members' name without its `-s<seed>` part.
    pub name: String,
    /// Breakage criterion.
    pub criterion: Option<String>,
    /// Weibull modulus.
    pub weibull_modulus: Option<f64>,
    /// Number of simulations.
    pub n_simulations: usize,
    /// Their seeds.
    pub seeds: Vec<u64>,
    /// Their names.
    pub members: Vec<String>,
    /// Mean of each metric over the members where it is defined.
    pub mean: BTreeMap<String, Option<f64>>,
    /// Sample standard deviation (n - 1) of each metric; null with fewer than two values.
    pub std: BTreeMap<String, Option<f64>>,
    /// Number of members where each metric is defined.
    pub count: BTreeMap<String, usize>,
}

/// The metrics averaged in a group (keys of [`GroupSummary::mean`]).
pub const GROUP_METRICS: [&str; 16] = [
    "yield_stress_pa",
    "yield_normalised_stress",
    "yield_mean_coordination",
    "ncl_slope",
    "ncl_r2",
    "fractal_dimension",
    "final_void_ratio",
    "work_surface_slope_j_m2",
    "work_surface_r2",
    "final_stress_pa",
    "equilibrium_stress_pa",
    "equilibrium_void_ratio",
    "equilibrium_n_particles",
    "n_particles",
    "n_broken",
    "wall_s",
];

impl SimulationSummary {
    /// The value of a numeric metric by its JSON key (see [`GROUP_METRICS`]).
    pub fn metric(&self, key: &str) -> Option<f64> {
        match key {
            "yield_stress_pa" => self.yield_stress_pa,
            "yield_normalised_stress" => self.yield_normalised_stress,
            "yield_mean_coordination" => self.yield_mean_coordination,
            "ncl_slope" => self.ncl_slope,
            "ncl_r2" => self.ncl_r2,
            "fractal_dimension" => self.fractal_dimension,
            "final_void_ratio" => self.final_void_ratio,
            "work_surface_slope_j_m2" => self.work_surface_slope_j_m2,
            "work_surface_r2" => self.work_surface_r2,
            "final_stress_pa" => self.final_stress_pa,
            "equilibrium_stress_pa" => self.equilibrium_stress_pa,
            "equilibrium_void_ratio" => self.equilibrium_void_ratio,
            "equilibrium_n_particles" => self.equilibrium_n_particles.map(|v| v as f64),
            "n_particles" => self.n_particles.map(|v| v as f64),
            "n_broken" => self.n_broken.map(|v| v as f64),
            "wall_s" => self.wall_s,
            _ => None,
        }
    }
}

/// The name without its `-s<digits>` segments (`q-m3.3-s2-dt0.1` -> `q-m3.3-dt0.1`).
pub fn strip_seed(name: &str) -> String {
    name.split('-')
        .filter(|seg| {
            !(seg.len() > 1 && seg.starts_with('s') && seg[1..].bytes().all(|b| b.is_ascii_digit()))
        })
        .collect::<Vec<_>>()
        .join("-")
}

/// Mean characteristic stress of the particles of a snapshot, Pa: (all, load-carrying with
/// more than one contact); `None` without particle arrays (or no such particle).
fn mean_char_stress(s: &Snapshot) -> (Option<f64>, Option<f64>) {
    let p = &s.particles;
    let (mut all, mut n_all, mut loaded, mut n_loaded) = (0.0, 0usize, 0.0, 0usize);
    for (i, &c) in p.char_stress.iter().enumerate() {
        if !c.is_finite() {
            continue;
        }
        all += c;
        n_all += 1;
        if p.coordination.get(i).is_some_and(|&z| z > 1) {
            loaded += c;
            n_loaded += 1;
        }
    }
    (
        (n_all > 0).then(|| all / n_all as f64),
        (n_loaded > 0).then(|| loaded / n_loaded as f64),
    )
}

/// Size classes of a snapshot: its `sizes` group, or the particle radii binned by
/// [`size_class_counts`] when that is empty.
fn classes(s: &Snapshot, d0: f64) -> (Vec<f64>, Vec<u64>) {
    if !s.sizes.is_empty() {
        (s.sizes.diameter.clone(), s.sizes.count.clone())
    } else {
        let d: Vec<f64> = s.particles.radius.iter().map(|r| 2.0 * r).collect();
        size_class_counts(d0, &d)
    }
}

/// The scene configuration of a file: its `config_yaml`, or the defaults with the header's
/// criterion and modulus (noted) when that does not parse.
pub(crate) fn scene_config(
    yaml: &str,
    criterion: &str,
    modulus: f64,
    notes: &mut Vec<String>,
) -> (SceneConfig, bool) {
    match serde_yaml::from_str::<SceneConfig>(yaml) {
        Ok(c) => (c, true),
        Err(e) => {
            notes.push(format!(
                "config_yaml unreadable ({e}); default scene assumed with the file's criterion and modulus"
            ));
            let mut c = SceneConfig::default();
            if let Ok(k) = criterion.parse::<Criterion>() {
                c.breakage.criterion = k;
            }
            if modulus > 0.0 {
                c.breakage.weibull_modulus = modulus;
            }
            (c, false)
        }
    }
}

/// Analyses one simulation file (see `docs/analysis.md` for every metric). A file that cannot
/// be read gives a summary with `error` set and the metrics null.
pub fn summarize_file(path: &Path) -> SimulationSummary {
    let mut out = SimulationSummary {
        name: path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        file: path.display().to_string(),
        ..Default::default()
    };
    if let Err(e) = fill(path, &mut out) {
        out.error = Some(e.to_string());
    }
    out
}

fn fill(path: &Path, out: &mut SimulationSummary) -> Result<(), Error> {
    let header = read_header(path)?;
    let cfg = fill_run(out, &header);
    let d0 = cfg.sample.diameter;
    let n0 = cfg.sample.n_particles as u64;
    let rows: Vec<SeriesRow> = read_series(path)?;
    let eq_rows = fill_series(out, &rows);
    fill_yield(out, &eq_rows, n0);
    fill_work(out, &rows, n0, d0);
    fill_snapshots(out, path, &header.snapshots, d0);
    fill_yield_snapshot(out);
    let record = read_breakage(path)?;
    if !record.is_empty() {
        out.breakage_trace = Some(breakage_trace(&record, FINE_DIAMETER_M));
    }
    Ok(())
}

/// The run's identity, its scene (as far as it can be read), the key grouping it with its
/// other seeds and what its scene implies (initial strength, NCL law slope); returns the scene.
fn fill_run(out: &mut SimulationSummary, header: &crate::io::FileHeader) -> SceneConfig {
    let info = &header.info;
    out.name = info.name.clone();
    out.status = Some(header.status.as_str().to_string());
    out.criterion = Some(info.criterion.clone());
    out.seed = Some(info.seed);
    out.weibull_modulus = Some(info.weibull_modulus);
    out.stop_reason = Some(header.stop_reason.clone());
    out.comparable = header.stop_reason != StopReason::WallClock.name();
    if !out.comparable {
        out.notes.push(
            "ended on the wall-clock guard (stop.wall_clock_s): its end depends on the machine's \
             speed, not comparable with other runs (left out of the groups)"
                .into(),
        );
    }
    let (cfg, parsed) = scene_config(
        &info.config_yaml,
        &info.criterion,
        info.weibull_modulus,
        &mut out.notes,
    );
    let unseeded = parsed
        .then(|| {
            let mut c = cfg.clone();
            c.seed = 0;
            serde_yaml::to_string(&c).ok()
        })
        .flatten();
    out.settings_key = match unseeded {
        Some(y) => format!("config:{y}"),
        None => format!(
            "name:{}:{}:{}",
            strip_seed(&info.name),
            info.criterion,
            info.weibull_modulus
        ),
    };
    let b = &cfg.breakage;
    let d0 = cfg.sample.diameter;
    let n0 = cfg.sample.n_particles as u64;
    out.n_particles_initial = Some(n0);
    out.diametric_factors = Criterion::ALL
        .iter()
        .map(|c| (c.name().to_string(), c.diametric_factor()))
        .collect();
    out.initial_strength_pa = WeibullStrength::for_criterion(
        b.criterion,
        b.fmax_strength,
        b.reference_diameter,
        b.weibull_modulus,
        b.size_effect,
    )
    .ok()
    .map(|w| w.sigma0(d0));
    out.ncl_law_slope = compression_law_slope(b.weibull_modulus, b.size_effect);

    cfg
}

/// The last stage's figures and the count of stages short of equilibrium; returns the stages
/// at equilibrium (those the yield and NCL fits use).
fn fill_series<'r>(out: &mut SimulationSummary, rows: &'r [SeriesRow]) -> Vec<&'r SeriesRow> {
    out.n_stages = rows.len();
    if let Some(last) = rows.last() {
        out.final_stress_pa = Some(last.sigma_v);
        out.final_void_ratio = Some(last.void_ratio);
        out.final_void_ratio_nominal = Some(last.void_ratio_nominal).filter(|v| v.is_finite());
        out.n_particles = Some(last.n_particles);
        out.n_broken = Some(last.n_broken);
        out.wall_s = Some(last.wall_s);
    }
    let n: Vec<u64> = rows.iter().map(|r| r.n_particles).collect();
    let steps: Vec<u64> = rows.iter().map(|r| r.steps).collect();
    out.particle_steps_by_stage = particle_steps(&n, &steps);
    out.particle_steps = Some(out.particle_steps_by_stage.last().copied().unwrap_or(0.0));
    let mut before = 0;
    for r in rows {
        let n = r.n_broken.saturating_sub(before);
        if out.max_stage_breakages.is_none_or(|m| n > m) {
            out.max_stage_breakages = Some(n);
            out.max_stage_breakages_sigma_pa = Some(r.sigma_v);
        }
        before = r.n_broken;
    }
    // The yield and NCL fits use the stages that reached equilibrium only.
    let eq_rows: Vec<&SeriesRow> = rows.iter().filter(|r| r.equilibrium).collect();
    out.n_stages_not_equilibrium = rows.len() - eq_rows.len();
    if let Some(last) = eq_rows.last() {
        out.equilibrium_stress_pa = Some(last.sigma_v);
        out.equilibrium_void_ratio = Some(last.void_ratio);
        out.equilibrium_n_particles = Some(last.n_particles);
    }
    if out.n_stages_not_equilibrium > 0 {
        out.notes.push(format!(
            "{} stage(s) recorded short of equilibrium, left out of the yield and NCL fits",
            out.n_stages_not_equilibrium
        ));
    }
    eq_rows
}

/// The yield point and the normal compression line beyond it, over the stages at equilibrium,
/// when the run broke enough grains (of `n0` initially).
fn fill_yield(out: &mut SimulationSummary, eq_rows: &[&SeriesRow], n0: u64) {
    let sigma: Vec<f64> = eq_rows.iter().map(|r| r.sigma_v).collect();
    let e: Vec<f64> = eq_rows.iter().map(|r| r.void_ratio).collect();
    let broken = out.n_broken.unwrap_or(0);
    let min_broken =
        YIELD_MIN_BREAKAGES.max((YIELD_MIN_BREAKAGE_FRACTION * n0 as f64).ceil() as u64);
    let yield_fit = if broken < min_broken {
        out.notes.push(format!(
            "no yield: {broken} breakages, fewer than {min_broken}"
        ));
        None
    } else {
        let y = yield_point(&sigma, &e);
        if y.is_none() {
            out.notes.push(
                "no yield: too few stages or no marked steepening of log e vs log sigma_v".into(),
            );
        }
        y
    };
    if let Some(y) = yield_fit {
        out.yield_stress_pa = Some(y.sigma_y);
        out.yield_stable = Some(y.span_reached);
        out.yield_void_ratio = Some(y.e_y);
        out.yield_pre_slope = Some(y.pre_slope);
        let z: Vec<f64> = eq_rows.iter().map(|r| r.mean_coordination).collect();
        out.yield_mean_coordination = interpolate(&sigma, &z, y.sigma_y);
        if let Some(f) = ncl_fit(&sigma, &e, y.sigma_y) {
            out.ncl_slope = Some(f.slope);
            out.ncl_r2 = Some(f.r2);
            out.ncl_points = Some(f.n);
        } else {
            out.notes
                .push("no NCL fit: fewer than 3 stages beyond yield".into());
        }
        // The matched range: only for a run that carried its upper stress in equilibrium.
        let top = NCL_SHORT_SPAN * y.sigma_y;
        if out
            .equilibrium_stress_pa
            .is_some_and(|s| s >= top * (1.0 - 1e-9))
        {
            if let Some(f) = ncl_fit_between(&sigma, &e, y.sigma_y, top) {
                out.ncl_slope_short = Some(f.slope);
                out.ncl_short_points = Some(f.n);
            }
        }
    }
}

/// Work against new surface (eq. 16), both per unit solid volume of the `n0` grains of
/// diameter `d0`.
fn fill_work(out: &mut SimulationSummary, rows: &[SeriesRow], n0: u64, d0: f64) {
    let vs = n0 as f64 * std::f64::consts::PI / 6.0 * d0.powi(3);
    let s0 = n0 as f64 * std::f64::consts::PI * d0 * d0;
    let ds: Vec<f64> = rows.iter().map(|r| (r.surface_area - s0) / vs).collect();
    let w: Vec<f64> = rows.iter().map(|r| r.work_per_solid_volume).collect();
    if let Some(f) = proportional_fit(&ds, &w) {
        out.work_surface_slope_j_m2 = Some(f.slope);
        out.work_surface_r2 = Some(f.r2);
    }
}

/// The metrics of each snapshot, and the fractal fit of the last one.
fn fill_snapshots(out: &mut SimulationSummary, path: &Path, snapshots: &[u32], d0: f64) {
    out.n_snapshots = snapshots.len();
    let s0_strength = out.initial_strength_pa;
    let norm = |v: Option<f64>| match (v, s0_strength) {
        (Some(v), Some(s)) if s > 0.0 => Some(v / s),
        _ => None,
    };
    let mut last_classes = None;
    for &index in snapshots {
        let snap = match read_snapshot(path, index) {
            Ok(s) => s,
            Err(err) => {
                out.notes
                    .push(format!("snapshot {index} unreadable: {err}"));
                continue;
            }
        };
        let (cd, cn) = classes(&snap, d0);
        let fit = fractal_dimension(&cd, &cn).ok();
        let (all, loaded) = mean_char_stress(&snap);
        out.snapshots.push(SnapshotMetrics {
            index,
            sigma_v_pa: snap.sigma_v,
            void_ratio: snap.void_ratio,
            n_particles: cn.iter().sum(),
            mean_char_stress_normalised: norm(all),
            mean_char_stress_loaded_normalised: norm(loaded),
            fractal_dimension: fit.map(|f| f.d),
            fractal_r2: fit.map(|f| f.r2),
            fractal_classes: fit.map(|f| f.n_classes),
            fractal_d_min_m: fit.map(|f| f.d_min),
            fractal_d_max_m: fit.map(|f| f.d_max),
            fractal_intercept: fit.map(|f| f.intercept),
            fractal_dimension_cumulative: fractal_dimension_cumulative(&cd, &cn),
            finest_diameter_m: snap
                .particles
                .radius
                .iter()
                .map(|r| 2.0 * r)
                .min_by(f64::total_cmp),
            n_fine: (!snap.particles.radius.is_empty()).then(|| {
                snap.particles
                    .radius
                    .iter()
                    .filter(|&&r| 2.0 * r < FINE_DIAMETER_M)
                    .count() as u64
            }),
            mass_finer_1260um: mass_finer_than(&snap.sizes, PAPER_P_DIAMETER_M),
        });
        last_classes = Some((cd, cn));
    }
    if let Some((cd, cn)) = last_classes {
        match fractal_dimension(&cd, &cn) {
            Ok(f) => set_fractal(out, &f),
            Err(why) => {
                out.notes.push(format!("no fractal dimension: {why}"));
                out.fractal_note = Some(why.to_string());
            }
        }
    }
}

/// The snapshot nearest the yield stress and the normalised characteristic stress at yield.
fn fill_yield_snapshot(out: &mut SimulationSummary) {
    if let Some(sy) = out.yield_stress_pa {
        if let Some(s) = out.snapshots.iter().min_by(|a, b| {
            (a.sigma_v_pa - sy)
                .abs()
                .total_cmp(&(b.sigma_v_pa - sy).abs())
        }) {
            out.yield_snapshot = Some(s.index);
            out.yield_snapshot_sigma_pa = Some(s.sigma_v_pa);
            out.yield_normalised_stress = s.mean_char_stress_normalised;
            out.yield_normalised_stress_loaded = s.mean_char_stress_loaded_normalised;
        }
        let (xs, ys): (Vec<f64>, Vec<f64>) = out
            .snapshots
            .iter()
            .filter_map(|s| s.mean_char_stress_normalised.map(|v| (s.sigma_v_pa, v)))
            .unzip();
        let inside = xs.iter().any(|&x| x <= sy) && xs.iter().any(|&x| x >= sy);
        if inside {
            out.yield_normalised_stress_interp = interpolate(&xs, &ys, sy);
        }
    }
}

/// The last snapshot's fractal fit into the summary.
fn set_fractal(out: &mut SimulationSummary, f: &FractalFit) {
    out.fractal_dimension = Some(f.d);
    out.fractal_r2 = Some(f.r2);
    out.fractal_classes = Some(f.n_classes);
    out.fractal_d_min_m = Some(f.d_min);
    out.fractal_d_max_m = Some(f.d_max);
    out.fractal_intercept = Some(f.intercept);
}

/// The `*.h5` files of a folder (not its subfolders, not hidden files), sorted by name; a path
/// that is a file is taken as the one simulation file.
pub fn simulation_files(dir: &Path) -> Result<Vec<PathBuf>, Error> {
    if dir.is_file() {
        return Ok(vec![dir.to_path_buf()]);
    }
    let rd = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| {
            p.is_file()
                && p.extension().is_some_and(|x| x == "h5")
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    files.sort();
    Ok(files)
}

/// Summaries of every `*.h5` of `dir`, sorted by file name.
pub fn summarize_dir(dir: &Path) -> Result<Vec<SimulationSummary>, Error> {
    Ok(simulation_files(dir)?
        .iter()
        .map(|p| summarize_file(p))
        .collect())
}

/// Groups of two or more simulations that share every setting but the seed (same
/// configuration apart from `seed`; for files whose configuration does not parse: same name
/// without `-s<seed>`, criterion and modulus), with the mean and spread of
/// [`GROUP_METRICS`]. Failed files (with `error`) and runs that are not
/// [`SimulationSummary::comparable`] are left out.
pub fn group_summaries(sims: &[SimulationSummary]) -> Vec<GroupSummary> {
    let mut groups: BTreeMap<String, Vec<&SimulationSummary>> = BTreeMap::new();
    for s in sims.iter().filter(|s| s.error.is_none() && s.comparable) {
        groups.entry(s.settings_key.clone()).or_default().push(s);
    }
    let mut out: Vec<GroupSummary> = groups
        .into_values()
        .filter(|m| m.len() >= 2)
        .map(|members| {
            let mut g = GroupSummary {
                group: true,
                name: strip_seed(&members[0].name),
                criterion: members[0].criterion.clone(),
                weibull_modulus: members[0].weibull_modulus,
                n_simulations: members.len(),
                seeds: members.iter().filter_map(|s| s.seed).collect(),
                members: members.iter().map(|s| s.name.clone()).collect(),
                ..Default::default()
            };
            for key in GROUP_METRICS {
                let v: Vec<f64> = members.iter().filter_map(|s| s.metric(key)).collect();
                let (m, sd, n) = mean_std(&v);
                g.mean.insert(key.to_string(), m);
                g.std.insert(key.to_string(), sd);
                g.count.insert(key.to_string(), n);
            }
            g
        })
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// The JSON output: one array, the simulation objects (`"group": false`) in file-name order,
/// then the group objects (`"group": true`).
pub fn summary_json(sims: &[SimulationSummary], groups: &[GroupSummary]) -> String {
    let mut items: Vec<serde_json::Value> = sims
        .iter()
        .map(|s| serde_json::to_value(s).unwrap_or(serde_json::Value::Null))
        .collect();
    items.extend(
        groups
            .iter()
            .map(|g| serde_json::to_value(g).unwrap_or(serde_json::Value::Null)),
    );
    serde_json::to_string_pretty(&items).unwrap_or_else(|_| "[]".into())
}
