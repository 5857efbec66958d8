# The Weibull modulus sweep of the paper's study: q and Fmax/d^2, m in {2.5, 3.3, 5, 8}, seeds 1
# and 2, otherwise campaigns/paper.yaml (paper release, the same numerics, 45 MPa, same guards).
# The paper's compression law predicts an NCL slope (d log e / d log sigma_v) of 1/(2b) with
# b = 3/m, i.e. m/6. m = 3.3 is not run again: its simulations are those of campaigns/paper.yaml
# (same scene and seeds), which the sweep's analysis reads from results/archive/paper-full-release/runs/.
# With the 0.1 mm comminution limit of campaigns/paper-limit.yaml (`breakage.min_diameter`):
# without it, q at m = 8 broke 3 507 grains in one stage at 13.75 MPa and ended on the time-step
# guard there, so no line past yield could be fitted (results/archive/paper-full-release/runs/paper-m-sweep-nolimit/).
# The limit acts only once fragments under 0.1 mm exist; for q seed 1 at m = 3.3 it left the run
# bitwise the same to 20.6 MPa and the NCL slope at 0.304 against 0.312 (results/archive/paper-full-release/).
# For speed only, a Verlet skin of 1.0 times the smallest diameter (`numerics.skin_factor`,
# default 0.1; paper.yaml has it too since 2026-12-18 12:05 UTC). Once fragments of 20 um exist,
# the default skin is 2 um and the neighbour list is rebuilt every 3-4 steps (59 % of the time
# of a late stage). Under the paper's release the skin does not change the result: paper.yaml's
# q seed 2 gave the same HDF5 datasets bit for bit with 0.1 and 1.0, to its end at 22.6 MPa, in
# 0.53 times the wall time (docs/benchmark.md, "The Verlet skin in late crushing stages").
# Run one simulation per core with
#   bash scripts/paper/paper_queue.sh BINARY campaigns/paper-m-sweep.yaml RUN_DIR SIM...
# (resumable; each finished simulation's `summary --json` goes to results/archive/paper-full-release/runs/).
name: paper-m-sweep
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
    min_diameter: 1.0e-4
  numerics:
    density_scale: 1000
    dt_safety: 0.2
    skin_factor: 1.0
  stop:
    max_stress: 45.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, fmax]
seeds: [1, 2]
weibull_moduli: [2.5, 5.0, 8.0]
