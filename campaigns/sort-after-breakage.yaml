# numerics.sort_after_breakage against the seed spread: the quick job's scene (campaigns/quick.yaml,
# without its wall-clock guard, so that every run ends the same on every machine), two criteria
# that reach 25 MPa there (sigma1 and q), three seeds, with the slots sorted after every breakage
# round ("sort") and without ("ref"). The sort changes only the order in which each particle sums
# its contact forces, so each pair of runs differs like two realisations; the question is
# whether their differences stay within those between seeds.
# campaigns/sort-after-breakage-q.yaml is the same for q alone, with ten seeds.
# Run:  dembreak run campaigns/sort-after-breakage.yaml --out DIR
#       dembreak summary DIR --json > DIR/summary.json
#       scripts/python scripts/studies/speed_vs_error.py DIR --out results/sort-after-breakage
name: sort-after-breakage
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
criteria: [sigma1, q]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  sort: {numerics.sort_after_breakage: true}
