# Quick campaign: the paper's four criteria on the paper's sample (857 grains of 2 mm in a
# 20 mm cylinder, e0 = 0.75, silica, Weibull m = 3.3, 41.7 MPa at 2 mm), with the breakage
# loop the paper describes, as the paper study runs it (campaigns/paper.yaml; docs/physics.md,
# "The stage procedure the paper study runs": the ramp release, the platen held during a
# stage's rounds, each check at rest, the sibling left out of a fragment's stress), scaled to
# go past yield into the normal compression line in minutes on a 2-core machine:
# - density scaling x1000 (inertia only: the time step grows by sqrt(1000) ~ 32);
# - 1 MPa stress increments (the paper: 125 kPa) up to 25 MPa (the paper: 50 MPa), with
#   2 % equilibrium tolerances (default 1 %);
# - 200 separation steps after each breakage (default 2000);
# - a comminution limit of 0.1 mm (breakage.min_diameter, as campaigns/paper-limit.yaml; the
#   paper has none): without it the Fmax/d^2 and p runs re-break their fines down to
#   micrometres and the time step, or the inertia scaling below, follows them;
# - inertia scaling of the fines below 0.25 mm (numerics.fines_inertia_diameter; with the
#   limit it scales at most 10x, the fragments of 79-250 um), so the time step stays that of
#   a 0.25 mm grain;
# - a Verlet skin of one smallest diameter (numerics.skin_factor 1.0: speed only);
# - at most 7000 particles: the deterministic end of the p run (inside its stage to 17 MPa),
#   the same on every machine; the other three reach 25 MPa. The job ends on
#   these limits only (stress and particle count); the 3600 s of wall-clock time per
#   simulation is a safety net about six times the dearest run's time on a loaded 2-core
#   machine, and a run it stops is reported as not comparable (docs/analysis.md).
# The two dearest criteria are listed first, so that a 2-core machine's two workers start
# with them and the two cheap ones fill in after. Each shortcut's measured error:
# results/quick/README.md.
# Run: dembreak run campaigns/quick.yaml   (results in runs/quick/)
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
    min_diameter: 1.0e-4
  procedure:
    round_platen: hold
    check: at_rest
    sibling_contact: exclude
  numerics:
    density_scale: 1000
    fines_inertia_diameter: 2.5e-4
    skin_factor: 1.0
  stop:
    max_stress: 25.0e6
    max_particles: 7000
    wall_clock_s: 3600
  output:
    snapshot_interval: 5.0e6
criteria: [fmax, p, sigma1, q]
seeds: [1]
weibull_moduli: [3.3]
