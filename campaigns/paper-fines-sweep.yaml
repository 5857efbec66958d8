# The inertia scaling of the fines measured where it would serve: the paper study's scene and
# procedure (campaigns/paper.yaml: 857 grains of 2 mm, 125 kPa stages, the paper's release,
# 2000 separation steps, density x1000, tolerances 2 %), criteria q and p, seeds 1-3, with
# numerics.fines_inertia_diameter = 0.5, 0.25 and 0.125 mm (docs/physics.md: a grain finer
# than d_ref is integrated with its inertia times (d_ref / d)^2, so the automatic time step
# stops at that of a d_ref grain). To 25 MPa, or the 30 000-particle guard, or the 5e-8 s
# time-step guard.
#
# The reference (no fines scaling) is the `paper` campaign's run of the same criterion and
# seed, already committed (results/archive/paper-full-release/runs/paper/): same configuration, same binary, so
# each variant is bitwise its reference until its first grain finer than d_ref appears.
# Every `paper` run of q and p ended on the time-step guard, at 12.2-22.5 MPa, so the
# comparison is over the stages both runs completed (scripts/studies/speed_vs_error.py
# --reference-from results/archive/paper-full-release/runs/paper; results/fines-scaling-paper/).
#
# Run one simulation per core (resumable; each finished one is committed under
# results/archive/paper-full-release/runs/paper-fines-sweep/), with the study's binary:
#   bash scripts/paper/paper_queue.sh BINARY campaigns/paper-fines-sweep.yaml RUN_DIR SIM...
# or as part of the study's plan (scripts/paper/paper_plan.sh, scripts/paper/paper_plan.txt).
name: paper-fines-sweep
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
      mode: paper
  numerics:
    density_scale: 1000
    dt_safety: 0.2
    # Speed only, as in campaigns/paper.yaml (the skin changes no result).
    skin_factor: 1.0
  stop:
    max_stress: 25.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, p]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  dref0.5: {numerics.fines_inertia_diameter: 0.5e-3}
  dref0.25: {numerics.fines_inertia_diameter: 0.25e-3}
  dref0.125: {numerics.fines_inertia_diameter: 0.125e-3}
