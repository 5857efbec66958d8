# Inertia scaling of the fines in the crushing regime: the paper's sample (857 grains of 2 mm,
# 20 mm cylinder, e0 = 0.75, m = 3.3, 41.7 MPa at 2 mm) in the paper's 125 kPa stages to
# 25 MPa, criteria p and q, three seeds. Reference: no fines scaling (`ref`); variants scale
# the inertia of the grains smaller than a reference diameter d_ref so that their time step is
# that of d_ref (numerics.fines_inertia_diameter = 0.5, 0.25, 0.125 mm; docs/physics.md).
#
# Numerics of the quick campaign (sized for a shared 2-core machine): density scaling x1000,
# dt_safety 0.2, equilibrium tolerances 2 %, 200 separation steps. Stop limits: 2500 particles
# (deterministic) and 240 s of wall clock per simulation (a guard: a run it stops is compared
# over the stress range it covers; scripts/studies/speed_vs_error.py gives the speed-up to the common
# stress of both runs as well as over the whole runs).
#
# Run (resumable):  cargo run --release -- run campaigns/fines-scaling.yaml --log        # into runs/fines-scaling/
# Table:            cargo run --release -- summary runs/fines-scaling --json > runs/fines-scaling/summary.json
#                   scripts/python scripts/studies/speed_vs_error.py runs/fines-scaling --out results/archive/fines-scaling
#                   cp runs/fines-scaling/campaign.yaml runs/fines-scaling/manifest.json runs/fines-scaling/summary.json results/archive/fines-scaling/
# The full study without the guards (to 25 MPa, no particle or wall-clock limit short of it):
# campaigns/fines-scaling-full.yaml, one command, hours per simulation.
name: fines-scaling
base:
  sample:
    n_particles: 857
  loading:
    stress_increment: 125.0e3
    stress_tolerance: 0.02
    unbalanced_force_tolerance: 0.02
  breakage:
    # Made with the force cap, dembreak's default until 2026-12-18 (results/release-cap).
    release:
      cap_basis: force
    separation_steps: 200
  numerics:
    dt_safety: 0.2
    density_scale: 1000
  stop:
    max_stress: 25.0e6
    max_particles: 2500
    wall_clock_s: 240
  output:
    snapshot_interval: 1.0e6
    contacts: false
criteria: [p, q]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  dref0.5: {numerics.fines_inertia_diameter: 0.5e-3}
  dref0.25: {numerics.fines_inertia_diameter: 0.25e-3}
  dref0.125: {numerics.fines_inertia_diameter: 0.125e-3}
