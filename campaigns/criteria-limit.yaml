# The p and sigma1 runs of campaigns/criteria.yaml with a comminution limit: fragments
# smaller than 0.1 mm (1/20 of the 2 mm grains) do not break again, which bounds the time step
# at that of a 0.1 mm grain (the paper stopped its p run at 17 MPa when the time step became
# too small). Everything else is criteria.yaml's; the runs are identical to criteria.yaml's
# until the first fragment under 0.1 mm appears. Results (archived, made with
# old measures): results/archive/criteria-limit/
# max_particles was 60000 when the runs started; it was raised with `run ... --extend` to
# 150000 when the p run passed 47 000 particles in an avalanche at 19.1 MPa, and to 400000
# at 89 000 particles in the next one, at 20.9 MPa.
# Run (resumable: run the same command again after an interruption):
#   cargo run --release -- run campaigns/criteria-limit.yaml --log
name: criteria-limit
base:
  numerics:
    density_scale: 100
  breakage:
    # Made with the force cap, dembreak's default until 2026-12-18 (results/release-cap).
    release:
      cap_basis: force
    min_diameter: 0.1e-3
  stop:
    max_stress: 25.0e6
    max_particles: 400000
criteria: [p, sigma1]
seeds: [1]
weibull_moduli: [3.3]
