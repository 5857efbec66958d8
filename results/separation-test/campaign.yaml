# The separation phase of a round under the paper study's loop (breakage.separation_steps),
# against the seed spread: the scene of campaigns/equilibrium-test.yaml (the paper study's
# scene and loop, 0.5 MPa stages to 15 MPa, q and p, seeds 1-3). After a round's breakages
# the fragments' overlap is let out over 1000 steps (breakage.release.steps) during the
# separation steps, with the platen held; then the packing settles at rest before the check.
# `ref` runs the paper study's 2000 separation steps; the variants 1000 (the release's
# length), 500 and 200 (the quick job's), each followed by the same settling at rest.
# Run: dembreak run campaigns/separation-test.yaml --out runs/separation-test --threads 1
# The table: results/separation-test/README.md.
name: separation-test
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
criteria: [q, p]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  sep1000: {breakage.separation_steps: 1000}
  sep500: {breakage.separation_steps: 500}
  sep200: {breakage.separation_steps: 200}
