//! "Features off cost nothing": each optional feature switched off against the same scene
//! with it on but numerically zero.

use super::*;

/// Value standing for "on but numerically zero" in [`run_features`]: a coefficient of 1e-20
/// changes a force by 1e-20 of itself (under the 1.1e-16 rounding of an f64) while keeping
/// every intermediate a normal number (no slow subnormal arithmetic).
pub const NUMERICALLY_ZERO: f64 = 1e-20;

/// How one variant of [`run_features`] sets up the warmed world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum FeatureVariant {
    /// The scene as built (gravity, viscous damping and friction on, no local damping, no
    /// per-step output).
    Reference,
    /// Gravity `None`: the kernels without the gravity term.
    GravityOff,
    /// Gravity `Some([0, 0, 0])`: the gravity kernel adding m × 0.
    GravityZero,
    /// Restitution 1 (viscous coefficient c = 0): the kernels without the dashpot.
    ViscousOff,
    /// c = [`NUMERICALLY_ZERO`]: the dashpot kernels with a negligible force.
    ViscousZero,
    /// Local damping alpha = [`NUMERICALLY_ZERO`] (the reference has alpha = 0, off).
    LocalDampingZero,
    /// Local damping alpha = 0.05, for scale.
    LocalDampingOn,
    /// Grain friction 0: the kernels without tangential forces and shear history.
    FrictionOff,
    /// Grain friction [`NUMERICALLY_ZERO`]: the frictional kernels, Coulomb-capped to ~0.
    FrictionZero,
    /// Per-step output through an empty per-step hook (`World::run_with`); the reference
    /// (`World::run`) has none.
    OutputEmptyHook,
    /// Per-step output: the hook records time, platen force and contact count every step.
    OutputHistory,
    /// Gravity, viscous damping, friction and local damping all off.
    AllOff,
    /// Gravity, viscous damping, friction and local damping all numerically zero.
    AllZero,
}

impl FeatureVariant {
    /// Every variant, in run order of round 0.
    pub const ALL: [FeatureVariant; 13] = [
        FeatureVariant::Reference,
        FeatureVariant::GravityOff,
        FeatureVariant::GravityZero,
        FeatureVariant::ViscousOff,
        FeatureVariant::ViscousZero,
        FeatureVariant::LocalDampingZero,
        FeatureVariant::LocalDampingOn,
        FeatureVariant::FrictionOff,
        FeatureVariant::FrictionZero,
        FeatureVariant::OutputEmptyHook,
        FeatureVariant::OutputHistory,
        FeatureVariant::AllOff,
        FeatureVariant::AllZero,
    ];

    /// The (OFF, numerically-zero ON) pairs compared by the features table
    /// ([`crate::cli::bench_tables::features_table`]), with a label.
    pub const PAIRS: [(&'static str, FeatureVariant, FeatureVariant); 6] = [
        (
            "gravity",
            FeatureVariant::GravityOff,
            FeatureVariant::GravityZero,
        ),
        (
            "viscous damping",
            FeatureVariant::ViscousOff,
            FeatureVariant::ViscousZero,
        ),
        (
            "local damping",
            FeatureVariant::Reference,
            FeatureVariant::LocalDampingZero,
        ),
        (
            "friction",
            FeatureVariant::FrictionOff,
            FeatureVariant::FrictionZero,
        ),
        (
            "per-step output",
            FeatureVariant::Reference,
            FeatureVariant::OutputEmptyHook,
        ),
        (
            "all four physics",
            FeatureVariant::AllOff,
            FeatureVariant::AllZero,
        ),
    ];

    /// A short label.
    pub fn label(self) -> &'static str {
        match self {
            FeatureVariant::Reference => "reference (scene as built)",
            FeatureVariant::GravityOff => "gravity off",
            FeatureVariant::GravityZero => "gravity on, g = 0",
            FeatureVariant::ViscousOff => "viscous off (c = 0)",
            FeatureVariant::ViscousZero => "viscous on, c = 1e-20",
            FeatureVariant::LocalDampingZero => "local damping on, alpha = 1e-20",
            FeatureVariant::LocalDampingOn => "local damping on, alpha = 0.05",
            FeatureVariant::FrictionOff => "friction off (mu = 0)",
            FeatureVariant::FrictionZero => "friction on, mu = 1e-20",
            FeatureVariant::OutputEmptyHook => "per-step hook, empty",
            FeatureVariant::OutputHistory => "per-step hook, history",
            FeatureVariant::AllOff => "all four off",
            FeatureVariant::AllZero => "all four on, numerically 0",
        }
    }

    /// Applies the variant to `w` (a clone of the warmed scene).
    pub fn apply(self, w: &mut World) -> Result<(), Error> {
        use FeatureVariant as V;
        let (mut grav, mut visc, mut fric, mut damp) = (None, None, None, None);
        match self {
            V::Reference | V::OutputEmptyHook | V::OutputHistory => {}
            V::GravityOff => grav = Some(None),
            V::GravityZero => grav = Some(Some([0.0; 3])),
            V::ViscousOff => visc = Some(0.0),
            V::ViscousZero => visc = Some(NUMERICALLY_ZERO),
            V::LocalDampingZero => damp = Some(NUMERICALLY_ZERO),
            V::LocalDampingOn => damp = Some(0.05),
            V::FrictionOff => fric = Some(0.0),
            V::FrictionZero => fric = Some(NUMERICALLY_ZERO),
            V::AllOff => (grav, visc, fric, damp) = (Some(None), Some(0.0), Some(0.0), Some(0.0)),
            V::AllZero => {
                (grav, visc, fric, damp) = (
                    Some(Some([0.0; 3])),
                    Some(NUMERICALLY_ZERO),
                    Some(NUMERICALLY_ZERO),
                    Some(NUMERICALLY_ZERO),
                )
            }
        }
        if let Some(mu) = fric {
            let mut m = w.material.clone();
            m.friction = mu;
            w.set_material(m)?;
        }
        // After set_material, which re-derives the contact law from the material.
        if let Some(c) = visc {
            w.law.damping_c = c;
        }
        if grav.is_some() || damp.is_some() {
            let mut p = w.params.clone();
            if let Some(g) = grav {
                p.gravity = g;
            }
            if let Some(a) = damp {
                p.local_damping = a;
            }
            w.set_params(p)?;
        }
        Ok(())
    }

    /// Runs `n` steps of `w` the way the variant asks (with or without a per-step hook).
    pub fn run(self, w: &mut World, n: u64) -> Result<(), StepError> {
        match self {
            FeatureVariant::OutputEmptyHook => w.run_with(n, |_| {}),
            FeatureVariant::OutputHistory => {
                let mut hist: Vec<(f64, f64, usize)> = Vec::with_capacity(n as usize);
                let r = w.run_with(n, |w| {
                    hist.push((w.time, w.walls[1].force[2], contact_count(w)));
                });
                std::hint::black_box(&hist);
                r
            }
            _ => w.run(n),
        }
    }
}

/// One timed run of [`run_features`].
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FeatureRun {
    /// The variant.
    pub variant: FeatureVariant,
    /// Its label.
    pub label: String,
    /// Round (0-based).
    pub round: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall seconds of the timed steps.
    pub wall_s: f64,
    /// Wall ns per particle-step.
    pub ns_per_particle_step: f64,
    /// CPU seconds (user + system, whole process) of the timed steps (`None` off Linux).
    pub cpu_s: Option<f64>,
    /// CPU ns per particle-step (NaN without `cpu_s`): with one thread, the work of the step
    /// without the time other processes held the core.
    pub cpu_ns_per_particle_step: f64,
    /// Mean contacts per particle at the end.
    pub mean_contacts: f64,
}

/// Times every [`FeatureVariant`] on clones of the warmed `scene` on `threads` threads:
/// per round and variant, the variant is applied to a clone, 20 untimed steps absorb the
/// neighbour rebuild and pair-constant update it may trigger, then `steps` steps are timed.
/// The variant order is rotated by one and reversed on odd rounds.
pub fn run_features(
    scene: Scene,
    threads: usize,
    steps: u64,
    warmup: u64,
    rounds: usize,
    mut on_run: impl FnMut(&FeatureRun),
) -> Result<Vec<FeatureRun>, Error> {
    let mut base = scene.build()?;
    warm_up(&mut base, threads, warmup)?;
    let pool = pool(threads)?;
    let n = base.particles.len() as f64;
    let mut out = Vec::new();
    let k = FeatureVariant::ALL.len();
    for round in 0..rounds.max(1) {
        let mut order: Vec<FeatureVariant> = (0..k)
            .map(|i| FeatureVariant::ALL[(i + round) % k])
            .collect();
        if round % 2 == 1 {
            order.reverse();
        }
        for v in order {
            let mut w = base.clone();
            v.apply(&mut w)?;
            let (wall, cpu) = pool.install(|| -> Result<(f64, Option<f64>), StepError> {
                v.run(&mut w, 20)?;
                let c0 = process_cpu_seconds();
                let t0 = Instant::now();
                v.run(&mut w, steps)?;
                let wall = t0.elapsed().as_secs_f64();
                Ok((wall, c0.zip(process_cpu_seconds()).map(|(a, b)| b - a)))
            })?;
            let r = FeatureRun {
                variant: v,
                label: v.label().into(),
                round,
                steps,
                wall_s: wall,
                ns_per_particle_step: wall * 1e9 / (n * steps as f64),
                cpu_s: cpu,
                cpu_ns_per_particle_step: cpu.map_or(f64::NAN, |c| c * 1e9 / (n * steps as f64)),
                mean_contacts: w.mean_contacts(),
            };
            on_run(&r);
            out.push(r);
        }
    }
    Ok(out)
}

/// Spread of `f` over the runs of `variant`.
pub fn feature_spread(
    runs: &[FeatureRun],
    variant: FeatureVariant,
    f: impl Fn(&FeatureRun) -> f64,
) -> Spread {
    Spread::of(
        &runs
            .iter()
            .filter(|r| r.variant == variant)
            .map(f)
            .collect::<Vec<_>>(),
    )
}
