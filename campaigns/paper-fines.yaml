# campaigns/paper.yaml with the inertia of the fines scaled: a grain finer than 0.1 mm is
# integrated with its inertia times (0.1 mm / d)^2 (`numerics.fines_inertia_diameter`,
# docs/physics.md), so that the automatic time step stops at that of a 0.1 mm grain
# (3.3e-7 s here) instead of following fragments of 15-20 um down to the 5e-8 s guard that
# ended every run of `paper` at 15-30 MPa. q and Fmax/d^2 (the two criteria the paper took to
# 45 MPa), seeds 1-3. Until the first fragment finer than 0.1 mm appears, each run is bitwise
# its twin of `paper` (the option costs nothing while it does not act); after it, the pair
# measures the scaling's error against the seed-to-seed spread of `paper`
# (scripts/studies/variant_compare.py), which decides whether the study may go to 45 MPa this way.
#   bash scripts/paper/paper_queue.sh BINARY campaigns/paper-fines.yaml RUN_DIR SIM...
name: paper-fines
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
    fines_inertia_diameter: 1.0e-4
  stop:
    max_stress: 45.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, fmax]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
