# The sibling release against the paper's: `ramp` (dembreak's default, the sibling force
# capped at the parent's largest contact force) and `paper` (the full Hertz force of the
# overlap, the time step bounded by the stiffest contact), on the quick campaign's sample and
# numerics (857 grains of 2 mm, 20 mm cylinder, e0 = 0.75, m = 3.3, density scaling x1000,
# 2 % equilibrium tolerances, 200 separation steps) but at the paper's 125 kPa stages, to
# 20 MPa, q and Fmax/d^2, three seeds. At most 4000 particles and 1800 s of wall clock per
# simulation keep it to about two hours on two cores.
# Run (resumable):  dembreak run campaigns/release-modes.yaml --out results/release-modes --log
# Summary:          dembreak summary results/release-modes --json > results/release-modes/summary.json
name: release-modes
base:
  sample:
    n_particles: 857
    diameter: 0.002
    cylinder_diameter: 0.02
    void_ratio: 0.75
  loading:
    stress_increment: 125.0e3
    stress_tolerance: 0.02
    unbalanced_force_tolerance: 0.02
  breakage:
    # Made with the force cap, dembreak's default until 2026-12-18 (results/release-cap).
    release:
      cap_basis: force
    fmax_strength: 41.7e6
    separation_steps: 200
  numerics:
    density_scale: 1000
  stop:
    max_stress: 20.0e6
    max_particles: 4000
    wall_clock_s: 1800
  output:
    snapshot_interval: 2.5e6
criteria: [q, fmax]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ramp: {breakage.release.mode: ramp}
  paper: {breakage.release.mode: paper}
