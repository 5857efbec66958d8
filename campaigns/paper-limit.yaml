# campaigns/paper.yaml with a comminution limit: grains finer than 0.1 mm (1/20 of the
# grains, first reached at generation 13, d = 0.099 mm) do not break again
# (`breakage.min_diameter`). Why: every run of `paper` ended on the 5e-8 s time-step guard at
# 15-21 MPa with fragments of 15-20 um, and the same runs with the fines' inertia scaled
# (`paper-fines`, which removes that guard) showed what the guard had been stopping: under q,
# fragments break again and again within one stage, down to 0.1 um (q seed 1: +16 276
# breakages in its stage to 25.1 MPa, 13 252 fragments under 1 um), until the particle guard.
# The likely mechanism: a fragment held in a force chain carries the chain's force whatever
# its size, so its stress grows as 1/d^2 while its strength grows only as d^(-3/m); below
# some size nothing but a limit ends the cascade. Real sands have one. The limit is a model choice, not a numerical shortcut: until the first fragment under
# 0.1 mm appears each run is bitwise its twin of `paper`, and after it the pair measures what
# the limit changes (against the seed spread of `paper`). The time step then stays at or
# above that of a 0.099 mm grain, so the study can go on to 45 MPa.
#   bash scripts/paper/paper_queue.sh BINARY campaigns/paper-limit.yaml RUN_DIR SIM...
name: paper-limit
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
