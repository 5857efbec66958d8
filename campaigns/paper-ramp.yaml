# The paper's study with dembreak's default `ramp` fragment release (the siblings' overlap let
# out over `release.steps`, their force capped so that a fragment's F/d^2 stays at most its
# parent's largest contact force over the parent's d^2: `cap_basis: stress`) instead of the
# paper's (the full force at once): the four criteria, seed 1, the
# same scene, numerics and guards as campaigns/paper.yaml. What the release model changes in
# the paper's conclusions.
# Run one simulation per core with
#   bash scripts/paper/paper_queue.sh BINARY campaigns/paper-ramp.yaml RUN_DIR SIM...
# (resumable; each finished simulation's `summary --json` goes to results/archive/paper-full-release/runs/).
name: paper-ramp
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
      cap_basis: stress   # dembreak's default since 2026-12-18 (results/release-cap)
  numerics:
    density_scale: 1000
    dt_safety: 0.2
  stop:
    max_stress: 45.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, fmax, sigma1, p]
seeds: [1]
weibull_moduli: [3.3]
