# The full study of campaigns/fines-scaling.yaml: the same 24 simulations (criteria p and q,
# three seeds, reference and d_ref = 0.5, 0.25, 0.125 mm), without the particle and
# wall-clock guards: every run goes to 25 MPa (or to stop.min_time_step). Hours to days per
# simulation on one core (the reference's time step falls with the fines; the criteria
# campaign's p run without fines scaling fell to 2.07e-8 s at 12 MPa with density x100).
#
# Run (resumable):  cargo run --release -- run campaigns/fines-scaling-full.yaml --log        # into runs/fines-scaling-full/
# Table:            cargo run --release -- summary runs/fines-scaling-full --json > runs/fines-scaling-full/summary.json
#                   scripts/python scripts/studies/speed_vs_error.py runs/fines-scaling-full --out results/fines-scaling-full
#                   cp runs/fines-scaling-full/campaign.yaml runs/fines-scaling-full/manifest.json runs/fines-scaling-full/summary.json results/fines-scaling-full/
name: fines-scaling-full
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
    max_particles: 400000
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
