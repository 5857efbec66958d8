# Density scaling in the paper study's crushing regime: q seeds 1 and 3 of campaigns/paper.yaml with
# density scaling x100 instead of x1000 (the time step 1/sqrt(10) as large), to 18 MPa (past
# twice its yield of 8.6 MPa), against the committed x1000 runs
# (results/archive/paper-full-release/runs/paper/q-m3.3-s1.*). Everything else is paper.yaml's. One seed: the seed
# spread of the x1000 runs is the noise floor. Guard: 1500 s of wall clock.
#   dembreak run campaigns/paper-density.yaml --out runs/paper-density --threads 1 --log
name: paper-density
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
    density_scale: 100
    dt_safety: 0.2
  stop:
    max_stress: 18.0e6
    wall_clock_s: 1500
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q]
seeds: [1, 3]
weibull_moduli: [3.3]
