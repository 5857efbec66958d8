# A tiny campaign for the Slurm and ParaView checks (scripts/slurm-check.sh, tests/it/paraview.rs):
# four simulations (q and fmax, seeds 1 and 2) of 150 weak grains of 2 mm in a 12 mm cylinder, inertia x1000, 0.5 MPa
# stages to 1.5 MPa, a snapshot every 1 MPa and at the end; seconds each on one core.
name: tiny
base:
  sample:
    n_particles: 150
    cylinder_diameter: 0.012
    insertion_solid_fraction: 0.2
    prep_platen_speed: 2.0
  loading:
    stress_increment: 0.5e6
  breakage:
    fmax_strength: 10.0e6
    separation_steps: 500
  numerics:
    density_scale: 1000
  stop:
    max_stress: 1.5e6
    max_particles: 400
  output:
    snapshot_interval: 1.0e6
criteria: [q, fmax]
seeds: [1, 2]
