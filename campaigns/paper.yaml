# The paper's four simulations at the paper's scale (de Bono & McDowell 2016), with seeds:
# 857 silica grains of 2 mm in a 20 mm cylinder, e0 = 0.75, frictionless walls, 125 kPa
# stress increments, platen speed capped at 0.1 m/s, Weibull m = 3.3 with 41.7 MPa at 2 mm
# (volume size effect), all four criteria, seeds 1-5, to the paper's 45 MPa (p to 20), no comminution
# limit.
#
# The breakage loop as the paper describes it (docs/physics.md, "The stage procedure the paper
# study runs"; measured in results/procedure/, variant `ramp-rest-exclude-fines`):
# - "fragments, which are then allowed to move apart": the siblings' overlap is let out over
#   1000 steps with their force capped (`breakage.release.mode: ramp`), not at once;
# - "This continues until no further breakages occur, after which the macroscopic stress is
#   re-applied": the platen is still during a stage's rounds (`procedure.round_platen:
#   hold`), each check is made at rest (`procedure.check: at_rest`) and the target is
#   re-applied only when a check finds nothing;
# - a fragment's stress counts the grains that load it, not its sibling still being pushed
#   away (`procedure.sibling_contact: exclude`).
# Numerics: density scaling x1000, dt_safety 0.2, 2 % equilibrium tolerances, 2000
# separation steps (results/speed-vs-error/, results/paper-separation/); the fines' inertia
# scaled below 0.1 mm (numerics.fines_inertia_diameter), so that the time step stops following
# the finest fragment: bitwise inert until the first fragment finer than 0.1 mm appears (at
# 27-32 MPa in q), then e within 0.015 of the unscaled run at the same seed, up to 2.7-5 seed
# sd where the unscaled runs are about to stop (results/procedure/README.md); each fine's
# factor bounded by the impact condition (numerics.fines_impact_guard, on by default).
# p stops at 20 MPa (stop_by_criterion), past the paper's 17 MPa, where the paper's own p run
# ended; q, Fmax/d^2 and sigma1 go on to 45 MPa or their guards.
# Guards: 30000 particles, a time step below
# 5e-8 s (the paper also stopped "when the time step became uneconomical").
# Run one simulation per core, resumable, each finished summary into results/paper/runs/paper/:
#   bash scripts/paper/paper_plan.sh BINARY RUNS_DIR      (the order: scripts/paper/paper_plan.txt)
# The study this replaces (full-force release, servo on during the rounds):
# results/archive/paper-full-release/.
name: paper
base:
  sample:
    n_particles: 857
    diameter: 0.002
    cylinder_diameter: 0.02
    void_ratio: 0.75
  material:
    shear_modulus: 28.0e9
    poisson_ratio: 0.25
    density: 2650.0
    friction: 0.5
  walls:
    cylinder_friction: 0.0
    platen_friction: 0.0
  loading:
    stress_increment: 125.0e3
    max_platen_speed: 0.1
    stress_tolerance: 0.02
    unbalanced_force_tolerance: 0.02
  breakage:
    fmax_strength: 41.7e6
    reference_diameter: 0.002
    size_effect: volume
    separation_steps: 2000
    release:
      mode: ramp
      steps: 1000
      force_cap_factor: 1.0
      cap_basis: stress
  procedure:
    round_platen: hold
    check: at_rest
    sibling_contact: exclude
  numerics:
    density_scale: 1000
    dt_safety: 0.2
    skin_factor: 1.0
    fines_inertia_diameter: 1.0e-4
  stop:
    max_stress: 45.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, fmax, sigma1, p]
seeds: [1, 2, 3, 4, 5]
weibull_moduli: [3.3]
stop_by_criterion:
  p: {max_stress: 20.0e6}
