# Speed against error: one knob at a time from a tight reference, on the paper's sample
# (857 grains of 2 mm, 20 mm cylinder, e0 = 0.75, q criterion, m = 3.3, 41.7 MPa at 2 mm),
# 0.5 MPa stages to 11 MPa (past the onset of crushing, about 7 MPa), three seeds. Each variant changes one setting of the reference
# (`quick` changes the quick campaign's four at once).
#
# Reference: dt_safety 0.1, density scaling x100, local damping 0.7, equilibrium tolerances
# 0.5 %, 2000 separation steps, platen speed cap 0.1 m/s (the paper's), ramped sibling release
# over 1000 steps with the force cap at 1x the parent's largest contact force.
#
# Run (resumable):  cargo run --release -- run campaigns/speed-vs-error.yaml --log
# Table and plot:   scripts/python scripts/studies/speed_vs_error.py results/speed-vs-error
name: speed-vs-error
base:
  sample:
    n_particles: 857
  loading:
    stress_increment: 0.5e6
    stress_tolerance: 0.005
    unbalanced_force_tolerance: 0.005
    max_platen_speed: 0.1
  breakage:
    separation_steps: 2000
  numerics:
    dt_safety: 0.1
    density_scale: 100
    local_damping: 0.7
  stop:
    max_stress: 11.0e6
    max_particles: 3000
    wall_clock_s: 3600
  output:
    snapshot_interval: 5.5e6
criteria: [q]
seeds: [1, 2, 3]
weibull_moduli: [3.3]
variants:
  ref: {}
  dt0.4: {numerics.dt_safety: 0.4}
  rho1000: {numerics.density_scale: 1000}
  damp0.9: {numerics.local_damping: 0.9}
  tol0.02: {loading.stress_tolerance: 0.02, loading.unbalanced_force_tolerance: 0.02}
  sep200: {breakage.separation_steps: 200}
  v1: {loading.max_platen_speed: 1.0}
  norelease: {breakage.release.mode: none}
  quick:
    numerics.dt_safety: 0.2
    numerics.density_scale: 1000
    loading.stress_tolerance: 0.02
    loading.unbalanced_force_tolerance: 0.02
    breakage.separation_steps: 200
