# The four criteria on the paper's sample at the paper's 125 kPa stages, to 25 MPa, with density
# scaling x100 (inertia only: the time step grows by 10) so that each run takes hours rather than
# days on one core. Everything else is the paper's set-up and the scene defaults.
# Run (resumable: run the same command again after an interruption):
#   cargo run --release -- run campaigns/criteria.yaml --log
# The runs of results/criteria started with max_particles 30000 and were extended to 60000
# (`run ... --extend`) before any simulation reached it: the p run passed 20 000 particles at
# 15 MPa.
name: criteria
base:
  numerics:
    density_scale: 100
  stop:
    max_stress: 25.0e6
    max_particles: 60000
criteria: [q, p, sigma1, fmax]
seeds: [1]
weibull_moduli: [3.3]
