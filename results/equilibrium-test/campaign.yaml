# The equilibrium test of the searches (numerics.equilibrium_test), against the seed spread:
# the paper study's scene and breakage loop (campaigns/paper.yaml: 857 grains of 2 mm,
# silica, m = 3.3, density scaling x1000, the ramp release, the platen held in the rounds,
# checks at rest, the sibling left out), in 0.5 MPa stages to 15 MPa (past q's and p's
# yield, into crushing), q and p, seeds 1-3. `ref` waits for the unbalanced-force ratio
# within 2 % (the paper study's tolerance); `tight` within 0.5 % (stress too), the reference
# of the errors; `lc*` wait instead until no grain's characteristic stress over strength
# moves by more than 1, 2 or 5 % of its strength between two checks 100 steps apart (the
# stress within 2 % as before).
# Run: dembreak run campaigns/equilibrium-test.yaml --out runs/equilibrium-test --threads 1
# The table: results/equilibrium-test/README.md.
name: equilibrium-test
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
  tight: {loading.stress_tolerance: 0.005, loading.unbalanced_force_tolerance: 0.005}
  ref: {}
  lc0.01: {numerics.equilibrium_test: load_change, numerics.load_change_tolerance: 0.01}
  lc0.02: {numerics.equilibrium_test: load_change, numerics.load_change_tolerance: 0.02}
  lc0.05: {numerics.equilibrium_test: load_change, numerics.load_change_tolerance: 0.05}
