# Stage increment against error: the reference of campaigns/speed-vs-error.yaml (0.5 MPa
# stages) against the paper's 125 kPa, 0.25 MPa and the quick campaign's 1 MPa, three seeds,
# to 11 MPa. Same reading as speed-vs-error (scripts/studies/speed_vs_error.py).
#
# Run (resumable):  cargo run --release -- run campaigns/stage-increment.yaml --log
# Table and plot:   scripts/python scripts/studies/speed_vs_error.py results/stage-increment
name: stage-increment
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
  inc0.125: {loading.stress_increment: 0.125e6}
  inc0.25: {loading.stress_increment: 0.25e6}
  inc1: {loading.stress_increment: 1.0e6}
