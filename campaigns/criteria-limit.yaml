# The p and sigma1 runs of campaigns/criteria.yaml with a comminution limit: fragments
# smaller than 0.1 mm (1/20 of the 2 mm grains) do not break again. Without it both runs end
# in cascades in which the smallest fragments break again and again (down to ~10 um at
# 17 MPa for sigma1) and the time step collapses, as the paper's p run did at 17 MPa. The
# limit bounds the time step at that of a 0.1 mm grain; everything else is criteria.yaml's.
# Identical to criteria.yaml's runs until the first fragment under 0.1 mm appears.
# Run (resumable: run the same command again after an interruption):
#   cargo run --release -- run campaigns/criteria-limit.yaml --log
name: criteria-limit
base:
  numerics:
    density_scale: 100
  breakage:
    min_diameter: 0.1e-3
  stop:
    max_stress: 25.0e6
    max_particles: 60000
criteria: [p, sigma1]
seeds: [1]
weibull_moduli: [3.3]
