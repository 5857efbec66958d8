//! The scene configuration of one oedometer simulation (also the base scene of a campaign).
//!
//! Every field is SI and has a documented default; unknown keys are rejected. The defaults
//! reproduce the paper's set-up: 857 spheres of 2 mm in a 20 mm × 20 mm frictionless
//! cylinder, Hertz–Mindlin silica (G = 28 GPa, nu = 0.25, rho = 2650 kg/m3, mu = 0.5),
//! 125 kPa stress increments, platen speed capped at 0.1 m/s, Weibull strengths with m = 3.3.

use super::procedure::ProcedureConfig;
use crate::breakage::{Criterion, SizeEffect};
use crate::dynamics::{IntegrationParameters, Material};
use crate::error::InvalidValue;
use serde::{Deserialize, Serialize};

/// One simulation: sample, material, loading, breakage, numerics, stop and output.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneConfig {
    /// Seed of the simulation: sample insertion and every particle strength derive from it.
    /// Default 1.
    pub seed: u64,
    /// The sample and how it is prepared.
    pub sample: SampleConfig,
    /// Grain material.
    pub material: Material,
    /// Friction of the oedometer walls.
    pub walls: WallsConfig,
    /// Stress-controlled loading.
    pub loading: LoadingConfig,
    /// Particle breakage.
    pub breakage: BreakageConfig,
    /// The breakage loop of a stage ([`ProcedureConfig`]).
    pub procedure: ProcedureConfig,
    /// Time integration.
    pub numerics: NumericsConfig,
    /// When to stop.
    pub stop: StopConfig,
    /// What to record.
    pub output: OutputConfig,
}

impl Default for SceneConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            sample: SampleConfig::default(),
            material: Material::default(),
            walls: WallsConfig::default(),
            loading: LoadingConfig::default(),
            breakage: BreakageConfig::default(),
            procedure: ProcedureConfig::default(),
            numerics: NumericsConfig::default(),
            stop: StopConfig::default(),
            output: OutputConfig::default(),
        }
    }
}

/// The initial sample: mono-disperse spheres in a cylinder, prepared to a void ratio.
///
/// Preparation: random sequential insertion (seeded) in a cylinder tall enough for the
/// insertion solid fraction, then compression by the top platen with frictionless grains and
/// local damping until the platen gap gives the target void ratio, a hold until the grains
/// are at rest, and friction restored before loading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SampleConfig {
    /// Number of grains. Default 857.
    pub n_particles: usize,
    /// Grain diameter, m. Default 0.002.
    pub diameter: f64,
    /// Inner diameter of the oedometer cylinder, m. Default 0.02.
    pub cylinder_diameter: f64,
    /// Void ratio e = V_voids / V_solids of the prepared sample; it fixes the initial height
    /// h = V_s (1 + e) / A (20 mm for the defaults). Default 0.75.
    pub void_ratio: f64,
    /// Solid fraction of the random insertion, in (0, 0.35]. Default 0.3.
    pub insertion_solid_fraction: f64,
    /// Platen speed during preparation, m/s. Default 1.0.
    pub prep_platen_speed: f64,
    /// Local damping coefficient during preparation. Default 0.7.
    pub prep_damping: f64,
    /// Largest number of hold steps at the target height. Default 20000.
    pub prep_hold_steps: u64,
    /// The preparation stops compressing early if the platen stress exceeds this, Pa: the
    /// sample is then jammed looser than the target void ratio (reported). Default 20e3.
    pub prep_max_stress: f64,
}

impl Default for SampleConfig {
    fn default() -> Self {
        Self {
            n_particles: 857,
            diameter: 0.002,
            cylinder_diameter: 0.02,
            void_ratio: 0.75,
            insertion_solid_fraction: 0.3,
            prep_platen_speed: 1.0,
            prep_damping: 0.7,
            prep_hold_steps: 20_000,
            prep_max_stress: 20e3,
        }
    }
}

/// Friction of the oedometer walls (the paper's are frictionless).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WallsConfig {
    /// Friction coefficient of the cylinder wall. Default 0.
    pub cylinder_friction: f64,
    /// Friction coefficient of both platens. Default 0.
    pub platen_friction: f64,
}

impl Default for WallsConfig {
    fn default() -> Self {
        Self {
            cylinder_friction: 0.0,
            platen_friction: 0.0,
        }
    }
}

/// Stress-controlled loading by the top platen.
///
/// Servo: each step the platen velocity is v = -gain (sigma_target - sigma) A / (k dt),
/// capped at `max_platen_speed`, where sigma is the stress the grains put on the platen and
/// k the sum of its contact stiffnesses (a relaxed Newton step on the stress error).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadingConfig {
    /// Increment of the target vertical stress between stages, Pa. Default 125e3.
    pub stress_increment: f64,
    /// Cap on the platen speed, m/s. Default 0.1.
    pub max_platen_speed: f64,
    /// Servo relaxation gain, dimensionless in (0, 1]. Default 0.2.
    pub servo_gain: f64,
    /// Equilibrium: |sigma - sigma_target| / sigma_target below this. Default 0.01.
    pub stress_tolerance: f64,
    /// Equilibrium: unbalanced-force ratio (mean resultant / mean contact force) below this.
    /// Default 0.01.
    pub unbalanced_force_tolerance: f64,
    /// Steps between equilibrium checks. Default 100.
    pub check_interval: u64,
    /// Largest number of steps spent reaching one equilibrium; beyond it the stage is taken
    /// as reached and a warning counted. Default 400000.
    pub max_equilibrium_steps: u64,
}

impl Default for LoadingConfig {
    fn default() -> Self {
        Self {
            stress_increment: 125e3,
            max_platen_speed: 0.1,
            servo_gain: 0.2,
            stress_tolerance: 0.01,
            unbalanced_force_tolerance: 0.01,
            check_interval: 100,
            max_equilibrium_steps: 400_000,
        }
    }
}

/// How the artificial overlap of sibling fragments is let out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReleaseMode {
    /// The siblings' contact acts on overlap minus a ramped allowance, with the force capped
    /// (see [`crate::pipeline::world::SiblingRelease`]). Not the paper's model: it bounds the
    /// force the fragments exert, so that they never push harder than their parent was
    /// loaded.
    Ramp,
    /// The paper's model: the full Hertz force of the overlap acts at once, the fragments
    /// move apart during the separation steps, and the time step is bounded by the stiffest
    /// contact (`World::contact_critical_step` x `numerics.dt_safety`), which deep sibling
    /// overlaps make about 0.56 times the Rayleigh step of the fragment.
    Paper,
    /// The full Hertz force of the overlap, with the Rayleigh step only (no bound for the
    /// deep overlaps; for studying the release only).
    None,
}

/// What the force cap of a `ramp` release bounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CapBasis {
    /// The force (the default before 2026-12-18): the siblings' contact carries at most `force_cap_factor` x the parent's
    /// largest contact force F_p, and fragments of a fragment under a release inherit that
    /// cap unchanged. A fragment held at the cap then carries 2^(2/3) = 1.59 times its
    /// parent's F/d^2 at breakage, against a mean strength only 2^(1/m) times the parent's,
    /// and most such fragments break again (docs/physics.md).
    Force,
    /// The force per squared diameter (the default): the cap is `force_cap_factor` x F_p (d_f / d_p)^2 =
    /// 2^(-2/3) x that of `force`, so a fragment held at it carries its parent's F/d^2; an
    /// inherited cap is scaled by 2^(-2/3) again at each further breakage.
    Stress,
}

/// Release of the siblings' artificial overlap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReleaseConfig {
    /// Mechanism. Default `ramp`.
    pub mode: ReleaseMode,
    /// Steps over which the allowance ramps from the initial overlap to zero. Default 1000.
    pub steps: u64,
    /// Cap on the sibling force as a multiple of the parent's largest contact force at
    /// breakage. Default 1.0.
    pub force_cap_factor: f64,
    /// What the cap bounds: `stress` (F/d^2, the default since 2026-12-18) or `force` (the
    /// default before; every committed campaign made with it names it).
    /// `results/release-cap/` measured the two.
    pub cap_basis: CapBasis,
}

impl Default for ReleaseConfig {
    fn default() -> Self {
        Self {
            mode: ReleaseMode::Ramp,
            steps: 1000,
            force_cap_factor: 1.0,
            cap_basis: CapBasis::Stress,
        }
    }
}

/// Particle breakage by replacement with two equal fragments.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BreakageConfig {
    /// Breakage on or off. Default true.
    pub enabled: bool,
    /// Characteristic stress compared with the strength: q, p, sigma1 or fmax. Default q.
    pub criterion: Criterion,
    /// Weibull modulus m. Default 3.3.
    pub weibull_modulus: f64,
    /// Weibull characteristic strength of a grain of `reference_diameter` in diametric
    /// compression, as F/d^2, Pa; each criterion's strength is its diametric factor times it.
    /// Default 41.7e6.
    pub fmax_strength: f64,
    /// Reference diameter of that strength, m. Default 0.002.
    pub reference_diameter: f64,
    /// Size effect on the characteristic strength: volume (d^(-3/m)), surface (d^(-2/m)) or
    /// none. Default volume.
    pub size_effect: SizeEffect,
    /// Steps without breakage after a breakage event, for the fragments to separate, before
    /// the target stress is re-applied. Default 2000.
    pub separation_steps: u64,
    /// Release of the siblings' overlap.
    pub release: ReleaseConfig,
    /// Grains smaller than this diameter do not break, m. Default none (off, as in the paper).
    pub min_diameter: Option<f64>,
    /// Grains of this generation or higher do not break (comminution limit). Default none.
    pub max_generation: Option<u32>,
}

impl Default for BreakageConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            criterion: Criterion::Q,
            weibull_modulus: 3.3,
            fmax_strength: 41.7e6,
            reference_diameter: 0.002,
            size_effect: SizeEffect::Volume,
            separation_steps: 2000,
            release: ReleaseConfig::default(),
            min_diameter: None,
            max_generation: None,
        }
    }
}

/// Time integration of the oedometer scene (converted to [`IntegrationParameters`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NumericsConfig {
    /// Safety factor on the Rayleigh step of the smallest grain. Default 0.2.
    pub dt_safety: f64,
    /// Density scaling factor (inertia only; dt grows by its square root). Default 1.
    pub density_scale: f64,
    /// Cundall local damping during loading. Default 0.7.
    pub local_damping: f64,
    /// Gravity on (-9.81 m/s2 along z) or off. Default false.
    pub gravity: bool,
    /// Verlet skin as a fraction of the smallest diameter, floored at
    /// [`crate::dynamics::integration::SKIN_FLOOR_FRACTION`] (0.01) of the largest; a speed
    /// setting only (the skin changes no result). Default 0.1.
    pub skin_factor: f64,
    /// Inertia scaling of the fines: grains smaller than this diameter are integrated with
    /// their inertia times (d_ref / d)^2, so the automatic time step is that of d_ref rather
    /// than of the smallest fragment (gravity and reported masses keep the true masses;
    /// quasi-static loading only, see docs/physics.md). m, > 0; null: off. Default null.
    pub fines_inertia_diameter: Option<f64>,
    /// Sort the particle slots along space ([`crate::pipeline::World::sort_spatially`]) after
    /// every breakage round, so that fragments, which take new slots at the end, sit beside
    /// their neighbours in memory. A speed setting: the physics is unchanged, but what
    /// follows the slot order changes: each particle sums its contact forces in another
    /// order (rounding), and the grains that break in one round give their fragments ids,
    /// hence strength draws, in another order. So a run with it is another realisation of
    /// the same model, as another seed is; it stays independent of the thread count and
    /// bitwise resumable. Default false (docs/benchmark.md, "Sorting the slots after
    /// breakage"; measured against the seed spread in results/sort-after-breakage/).
    pub sort_after_breakage: bool,
    /// With `fines_inertia_diameter` set: bound every fine's inertia factor, at every step,
    /// by the impact condition at twice the largest grain speed, so that no fine hit by a
    /// grain (or thrown at a wall) is overlapped by more than its radius
    /// ([`crate::pipeline::World::set_fines_impact_guard`]; bitwise no change while every
    /// grain is slower than the condition's speed). false leaves the factor (d_ref / d)^2
    /// unbounded, as before this setting: a fine can then be run through or leave through a
    /// wall (docs/physics.md, the impact condition). No effect without fines scaling.
    /// Default true.
    pub fines_impact_guard: bool,
    /// With `fines_inertia_diameter` set: the largest factor a fine's inertia is scaled by
    /// (>= 1), whatever its size: a fine finer than d_ref / sqrt(this) is integrated with
    /// this factor, so the time step follows it again, sqrt(this) times longer than unscaled.
    /// A fine hundreds of thousands of times heavier than itself cannot get out of the way of
    /// a grain that closes on it and is run through (an Fmax/d^2 fine of 154 nm, factor
    /// 4.2e5, left through the top platen at 29 MPa in the paper study with the impact guard
    /// on, its grains slower than 0.05 m/s). null: no bound (before this setting). Default
    /// 1000, above every factor of the q runs of results/procedure/ (at most 657).
    pub fines_inertia_max_factor: Option<f64>,
    /// What an equilibrium search waits for, besides the platen stress of a search to a
    /// target: `unbalanced_force` (the unbalanced-force ratio within
    /// `loading.unbalanced_force_tolerance`) or `load_change` (what the next breakage check
    /// reads: no grain's characteristic stress over strength changes by more than
    /// `load_change_tolerance` between two checks `loading.check_interval` steps apart).
    /// Default `unbalanced_force` (docs/physics.md, "Oedometer procedure").
    pub equilibrium_test: EquilibriumTest,
    /// With `equilibrium_test: load_change`: the largest change of any grain's ratio of
    /// characteristic stress to strength between two checks, dimensionless, > 0. Default
    /// 0.01.
    pub load_change_tolerance: f64,
    /// How an equilibrium search relaxes the packing: `damping` (local damping, the same
    /// dynamics as the rest of the stage) or `fire` (the FIRE rule on the grains' velocities
    /// instead of local damping, [`crate::dynamics::relaxation`]: each grain turned toward
    /// its force while the power is positive, every grain stopped when it is not). The
    /// separation steps are dynamics and keep local damping. Default `damping`.
    pub relaxation: Relaxation,
}

/// How an equilibrium search relaxes the packing ([`NumericsConfig::relaxation`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Relaxation {
    /// Local damping alone.
    #[default]
    Damping,
    /// The FIRE rule, without local damping.
    Fire,
}

/// What an equilibrium search waits for ([`NumericsConfig::equilibrium_test`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EquilibriumTest {
    /// The mean resultant force against the mean contact force.
    #[default]
    UnbalancedForce,
    /// The change of every grain's characteristic stress over strength between two checks
    /// (the unbalanced force where no grain can break).
    LoadChange,
}

impl Default for NumericsConfig {
    fn default() -> Self {
        Self {
            dt_safety: 0.2,
            density_scale: 1.0,
            local_damping: 0.7,
            gravity: false,
            skin_factor: 0.1,
            fines_inertia_diameter: None,
            sort_after_breakage: false,
            fines_impact_guard: true,
            fines_inertia_max_factor: Some(1000.0),
            equilibrium_test: EquilibriumTest::UnbalancedForce,
            load_change_tolerance: 0.01,
            relaxation: Relaxation::Damping,
        }
    }
}

impl NumericsConfig {
    /// The engine's integration parameters.
    pub fn integration(&self) -> IntegrationParameters {
        IntegrationParameters {
            dt_safety: self.dt_safety,
            dt_fixed: None,
            density_scale: self.density_scale,
            local_damping: self.local_damping,
            gravity: self.gravity.then_some([0.0, 0.0, -9.81]),
            skin_factor: self.skin_factor,
            fines_inertia_diameter: self.fines_inertia_diameter,
        }
    }
}

/// When a simulation stops (the first condition met is recorded as the stop reason).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct StopConfig {
    /// Largest target vertical stress, Pa. Default 20e6.
    pub max_stress: f64,
    /// Stop when the time step falls below this, s. Default 1e-9. Checked after every
    /// breakage round: the stage in progress ends there (recorded without equilibrium).
    pub min_time_step: f64,
    /// Stop when the particle count exceeds this. Default 100000. Checked after every
    /// breakage round, like `min_time_step`.
    pub max_particles: usize,
    /// Stop after this much wall-clock time, s. Default none.
    pub wall_clock_s: Option<f64>,
}

impl Default for StopConfig {
    fn default() -> Self {
        Self {
            max_stress: 20e6,
            min_time_step: 1e-9,
            max_particles: 100_000,
            wall_clock_s: None,
        }
    }
}

/// What a simulation records.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// A snapshot every time the stress passes a multiple of this, Pa (and one at the end).
    /// Default 1e6.
    pub snapshot_interval: f64,
    /// Write the per-contact arrays in snapshots. Default true.
    pub contacts: bool,
    /// Write the per-particle arrays in snapshots. Default true.
    pub particles: bool,
}

impl Default for OutputConfig {
    fn default() -> Self {
        Self {
            snapshot_interval: 1e6,
            contacts: true,
            particles: true,
        }
    }
}

fn positive(path: &str, v: f64) -> Result<(), InvalidValue> {
    InvalidValue::check_positive(path, v, "")
}

fn in_range(path: &str, v: f64, lo: f64, hi: f64, what: &str) -> Result<(), InvalidValue> {
    if v >= lo && v <= hi {
        Ok(())
    } else {
        Err(InvalidValue::new(path, v, format!("must lie in {what}")))
    }
}

fn at_least_one(path: &str, n: u64) -> Result<(), InvalidValue> {
    if n == 0 {
        Err(InvalidValue::new(path, 0, "must be at least 1"))
    } else {
        Ok(())
    }
}

/// Smallest void ratio of any packing of equal spheres: that of the densest one (face-centred
/// cubic, solid fraction pi / sqrt(18) = 0.7405), e = sqrt(18) / pi - 1 = 0.3505. A sample of
/// equal spheres prepared to a lower void ratio cannot exist.
pub const DENSEST_PACKING_VOID_RATIO: f64 = 0.350_474_474_235_659_14;

impl SceneConfig {
    /// Checks every value, and that the scene can exist (a sample looser than the densest
    /// packing of spheres); the error names the key path, the value and what is allowed.
    pub fn validate(&self) -> Result<(), InvalidValue> {
        self.validate_sample()?;
        self.material
            .validate()
            .map_err(|e| e.in_section("material"))?;
        in_range(
            "walls.cylinder_friction",
            self.walls.cylinder_friction,
            0.0,
            f64::MAX,
            "[0, inf)",
        )?;
        in_range(
            "walls.platen_friction",
            self.walls.platen_friction,
            0.0,
            f64::MAX,
            "[0, inf)",
        )?;
        self.validate_loading()?;
        self.validate_breakage()?;
        self.numerics
            .integration()
            .validate()
            .map_err(|e| e.in_section("numerics"))?;
        positive(
            "numerics.load_change_tolerance",
            self.numerics.load_change_tolerance,
        )?;
        if let Some(f) = self.numerics.fines_inertia_max_factor {
            in_range(
                "numerics.fines_inertia_max_factor",
                f,
                1.0,
                f64::MAX,
                "[1, inf), or null (no bound)",
            )?;
        }
        self.validate_stop_and_output()
    }

    fn validate_sample(&self) -> Result<(), InvalidValue> {
        let s = &self.sample;
        at_least_one("sample.n_particles", s.n_particles as u64)?;
        positive("sample.diameter", s.diameter)?;
        positive("sample.cylinder_diameter", s.cylinder_diameter)?;
        if s.cylinder_diameter <= s.diameter {
            return Err(InvalidValue::new(
                "sample.cylinder_diameter",
                s.cylinder_diameter,
                format!("must exceed sample.diameter = {}", s.diameter),
            ));
        }
        positive("sample.void_ratio", s.void_ratio)?;
        if s.void_ratio < DENSEST_PACKING_VOID_RATIO {
            return Err(InvalidValue::new(
                "sample.void_ratio",
                s.void_ratio,
                format!(
                    "must be at least {DENSEST_PACKING_VOID_RATIO:.4}, the void ratio of the \
                     densest packing of equal spheres (no sample of spheres is denser)"
                ),
            ));
        }
        in_range(
            "sample.insertion_solid_fraction",
            s.insertion_solid_fraction,
            1e-6,
            0.35,
            "(0, 0.35]",
        )?;
        positive("sample.prep_platen_speed", s.prep_platen_speed)?;
        in_range("sample.prep_damping", s.prep_damping, 0.0, 0.999, "[0, 1)")?;
        positive("sample.prep_max_stress", s.prep_max_stress)
    }

    fn validate_loading(&self) -> Result<(), InvalidValue> {
        let l = &self.loading;
        positive("loading.stress_increment", l.stress_increment)?;
        positive("loading.max_platen_speed", l.max_platen_speed)?;
        in_range("loading.servo_gain", l.servo_gain, 1e-9, 1.0, "(0, 1]")?;
        positive("loading.stress_tolerance", l.stress_tolerance)?;
        positive(
            "loading.unbalanced_force_tolerance",
            l.unbalanced_force_tolerance,
        )?;
        at_least_one("loading.check_interval", l.check_interval)?;
        at_least_one("loading.max_equilibrium_steps", l.max_equilibrium_steps)
    }

    fn validate_breakage(&self) -> Result<(), InvalidValue> {
        let b = &self.breakage;
        positive("breakage.weibull_modulus", b.weibull_modulus)?;
        positive("breakage.fmax_strength", b.fmax_strength)?;
        positive("breakage.reference_diameter", b.reference_diameter)?;
        at_least_one("breakage.release.steps", b.release.steps)?;
        positive(
            "breakage.release.force_cap_factor",
            b.release.force_cap_factor,
        )?;
        if let Some(d) = b.min_diameter {
            positive("breakage.min_diameter", d)?;
        }
        Ok(())
    }

    fn validate_stop_and_output(&self) -> Result<(), InvalidValue> {
        positive("stop.max_stress", self.stop.max_stress)?;
        in_range(
            "stop.min_time_step",
            self.stop.min_time_step,
            0.0,
            f64::MAX,
            "[0, inf)",
        )?;
        at_least_one("stop.max_particles", self.stop.max_particles as u64)?;
        if let Some(w) = self.stop.wall_clock_s {
            positive("stop.wall_clock_s", w)?;
        }
        positive("output.snapshot_interval", self.output.snapshot_interval)
    }

    /// Height of the prepared sample, h = V_s (1 + e) / A, m.
    pub fn initial_height(&self) -> f64 {
        let s = &self.sample;
        let vs = s.n_particles as f64 * std::f64::consts::PI / 6.0 * s.diameter.powi(3);
        let area = std::f64::consts::PI * 0.25 * s.cylinder_diameter.powi(2);
        vs * (1.0 + s.void_ratio) / area
    }
}
