# numerics.sort_after_breakage against the seed spread for q, with ten seeds: the scene of
# campaigns/sort-after-breakage.yaml (the quick job's, without its wall-clock guard). With three
# seeds, q's yield and NCL slope moved by more than twice their standard errors there
# (results/sort-after-breakage/); ten seeds say whether that holds.
# Run:  dembreak run campaigns/sort-after-breakage-q.yaml --out DIR
#       dembreak summary DIR --json > DIR/summary.json
#       scripts/python scripts/studies/speed_vs_error.py DIR --out results/sort-after-breakage-q
name: sort-after-breakage-q
base:
  sample:
    n_particles: 857
    diameter: 0.002
    cylinder_diameter: 0.02
    void_ratio: 0.75
  loading:
    stress_increment: 1.0e6
    stress_tolerance: 0.02
    unbalanced_force_tolerance: 0.02
  breakage:
    fmax_strength: 41.7e6
    separation_steps: 200
    min_diameter: 1.0e-4
  numerics:
    density_scale: 1000
    fines_inertia_diameter: 2.5e-4
    skin_factor: 1.0
  stop:
    max_stress: 25.0e6
    max_particles: 7000
  output:
    snapshot_interval: 5.0e6
criteria: [q]
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
weibull_moduli: [3.3]
variants:
  ref: {}
  sort: {numerics.sort_after_breakage: true}
