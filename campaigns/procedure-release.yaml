# The energy of the fragments' artificial overlap against the breakage loop's choices, on the
# paper's scene (campaigns/procedure.yaml's base: q and p, seeds 1-3, 45 MPa, no comminution
# limit; each simulation records its breakages, /breakage). `paper` lets the full Hertz force of
# the 1.175 r sibling overlap act at once (campaigns/paper.yaml); `ramp` lets it out over 1000
# steps with the sibling force capped at the parent's largest contact force per squared
# diameter (breakage.release, docs/physics.md); the ramp keys are written out here and act
# only under `ramp`. Variants: the release alone, with the fragment's stress left without its
# sibling's contact, and with the paper's loop read plainly (platen held in the rounds, checks
# at rest, the target re-applied when a check finds nothing); and that last one with the fines'
# inertia scaled below 0.1 mm (numerics.fines_inertia_diameter), so that the time step no
# longer follows the finest fragment: what the sample does past the time-step guard.
# Run: dembreak run campaigns/procedure-release.yaml --out RUN_DIR --sim NAME (resumable);
# the table: scripts/studies/procedure_table.py (results/procedure/).
name: procedure-release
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
      steps: 1000
      force_cap_factor: 1.0
      cap_basis: stress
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
  ramp: {breakage.release.mode: ramp}
  ramp-exclude: {breakage.release.mode: ramp, procedure.sibling_contact: exclude}
  ramp-rest-exclude: {breakage.release.mode: ramp, procedure.round_platen: hold, procedure.check: at_rest, procedure.sibling_contact: exclude}
  paper-rest-exclude: {procedure.round_platen: hold, procedure.check: at_rest, procedure.sibling_contact: exclude}
  ramp-rest-exclude-fines: {breakage.release.mode: ramp, procedure.round_platen: hold, procedure.check: at_rest, procedure.sibling_contact: exclude, numerics.fines_inertia_diameter: 1.0e-4}
