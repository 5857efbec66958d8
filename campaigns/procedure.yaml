# The breakage loop's open choices (procedure:, docs/campaign.md), one at a time, on the
# paper's scene (campaigns/paper.yaml's base, unchanged): q and p, seeds 1-3, to the paper's
# 45 MPa with no comminution limit; each simulation records its breakages (/breakage).
# `ref` is the loop of the committed paper runs (every procedure key at its default).
# Run: dembreak run campaigns/procedure.yaml --out RUN_DIR --sim NAME (resumable);
# the table: scripts/studies/procedure_table.py (results/procedure/).
name: procedure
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
  numerics:
    density_scale: 1000
    dt_safety: 0.2
    skin_factor: 1.0
  stop:
    max_stress: 45.0e6
    max_particles: 30000
    min_time_step: 5.0e-8
  output:
    snapshot_interval: 2.5e6
criteria: [q, p]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  exclude: {procedure.sibling_contact: exclude}
  hold: {procedure.round_platen: hold, procedure.check: after_separation}
  rest: {procedure.round_platen: hold, procedure.check: at_rest}
  hold-exclude: {procedure.round_platen: hold, procedure.check: after_separation, procedure.sibling_contact: exclude}
