# The paper's four simulations at the paper's scale (de Bono & McDowell 2016), with seeds:
# 857 silica grains of 2 mm in a 20 mm cylinder, e0 = 0.75, frictionless walls, 125 kPa
# stress increments, platen speed capped at 0.1 m/s, Weibull m = 3.3 with 41.7 MPa at 2 mm
# (volume size effect), the paper's fragment release (`breakage.release.mode: paper`: the full
# force of the siblings' overlap), all four criteria, seeds 1-3, to the paper's 45 MPa.
# Numerics: density scaling x1000, dt_safety 0.2 (the default) and equilibrium tolerances 2 %,
# which results/speed-vs-error/ found within the seed spread of a tight reference; 2000
# separation steps (the reference's), because results/paper-separation/ found the quick
# setting's 200 steps, under the paper's release, to move e at 15 MPa by 0.026 (1.9 times the
# seed spread). No fines scaling. Guards: 30000 particles; a time step below 5e-8 s (the
# paper also stopped "when the time step became uneconomical").
# Expect many hours per simulation on one core. Run one simulation per core with
#   bash scripts/paper/paper_queue.sh BINARY campaigns/paper.yaml RUN_DIR SIM...
# (resumable; each finished simulation's `summary --json` goes to results/paper/runs/).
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
      mode: paper
  numerics:
    density_scale: 1000
    dt_safety: 0.2
    # Speed only (added 2026-12-18 12:05 UTC; the runs finished before used the default 0.1):
    # under the paper's release the skin leaves every result bit for bit the same, checked on
    # q seed 2 of this campaign to its end (docs/benchmark.md, "The Verlet skin in late
    # crushing stages"), and late stages run 1.9 times faster.
    skin_factor: 1.0
  stop:
    max_stress: 45.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, fmax, sigma1, p]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
