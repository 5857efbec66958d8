# Quick campaign: the paper's four criteria on the paper's sample (857 grains of 2 mm in a
# 20 mm cylinder, e0 = 0.75, silica, Weibull m = 3.3, 41.7 MPa at 2 mm), scaled to finish in
# minutes on a 2-core machine:
# - density scaling x1000 (inertia only: the time step grows by sqrt(1000) ~ 32);
# - 1 MPa stress increments (the paper: 125 kPa) up to 20 MPa (the paper: 50 MPa), with
#   2 % equilibrium tolerances (default 1 %);
# - 200 separation steps after each breakage (default 2000);
# - at most 1500 particles (the onset of yielding and crushing for every criterion), and
#   200 s of wall-clock time per simulation as a guard.
# Run: dembreak run campaigns/quick.yaml   (results in results/quick/)
name: quick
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
  numerics:
    density_scale: 1000
  stop:
    max_stress: 20.0e6
    max_particles: 1500
    wall_clock_s: 200
  output:
    snapshot_interval: 5.0e6
criteria: [q, p, sigma1, fmax]
seeds: [1]
weibull_moduli: [3.3]
