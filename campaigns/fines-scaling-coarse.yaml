# A coarse reference diameter beside campaigns/fines-scaling.yaml: within the 240 s guard of
# that campaign the smallest fragments of its completed stages are 0.5-0.63 mm, so its
# variants (d_ref = 0.5, 0.25, 0.125 mm) never act there. Here d_ref = 1.0 mm scales the
# fragments of 0.79 mm and below (generation 4 on) and doubles the time step once 0.5 mm
# fragments appear. Same scene, numerics and limits; criterion p, three seeds.
#
# Run (resumable):  cargo run --release -- run campaigns/fines-scaling-coarse.yaml --log        # into runs/fines-scaling-coarse/
# Table:            cargo run --release -- summary runs/fines-scaling-coarse --json > runs/fines-scaling-coarse/summary.json
#                   scripts/python scripts/studies/speed_vs_error.py runs/fines-scaling-coarse --out results/archive/fines-scaling-coarse
#                   cp runs/fines-scaling-coarse/campaign.yaml runs/fines-scaling-coarse/manifest.json runs/fines-scaling-coarse/summary.json results/archive/fines-scaling-coarse/
name: fines-scaling-coarse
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
criteria: [p]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  dref1.0: {numerics.fines_inertia_diameter: 1.0e-3}
