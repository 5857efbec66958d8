# What the release's force cap bounds (`breakage.release.cap_basis`): `force` (dembreak's
# default: the parent's largest contact force, which holds a fragment at 1.59 times its
# parent's F/d^2 and makes about a third of the breakages re-breaks of fragments held at the
# cap, docs/physics.md) against `stress` (that force x (d_f/d_p)^2, the parent's F/d^2). The
# release-modes scene and numerics (857 grains, 125 kPa stages, density x1000, 2 %
# tolerances, 200 separation steps), the ramp release, q and Fmax/d^2, seeds 1-3, to 20 MPa.
# The `force` runs are the `ramp` runs of campaigns/release-modes.yaml (same scene).
# Run: dembreak run campaigns/release-cap.yaml --out runs/release-cap --log
name: release-cap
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
  stress: {breakage.release.cap_basis: stress}
