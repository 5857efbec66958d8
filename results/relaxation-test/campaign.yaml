# FIRE in the equilibrium searches (numerics.relaxation: fire) against local damping, on the
# scene of campaigns/equilibrium-test.yaml (the paper study's scene and loop, 0.5 MPa stages
# to 15 MPa, q, seeds 1-3). `ref` is the paper study's (local damping 0.7 in every step);
# `fire` relaxes each search with the FIRE rule instead of local damping (the separation
# steps keep it).
# Run: dembreak run campaigns/relaxation-test.yaml --out runs/relaxation-test --threads 1
# The table: results/relaxation-test/README.md.
name: relaxation-test
base:
  sample:
    n_particles: 857
  loading:
    stress_increment: 0.5e6
    max_platen_speed: 0.1
    stress_tolerance: 0.02
    unbalanced_force_tolerance: 0.02
  breakage:
    separation_steps: 2000
  procedure:
    round_platen: hold
    check: at_rest
    sibling_contact: exclude
  numerics:
    density_scale: 1000
    dt_safety: 0.2
    skin_factor: 1.0
  stop:
    max_stress: 15.0e6
    max_particles: 6000
    wall_clock_s: 3600
  output:
    snapshot_interval: 5.0e6
criteria: [q]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  fire: {numerics.relaxation: fire}
