# How many separation steps the paper's release needs: with the full force of the siblings'
# overlap, 200 steps (the quick setting, validated for the `ramp` release only, in
# results/speed-vs-error/) may leave fragments still pushing their neighbours with it when
# breakage is checked again. The release-modes scene and numerics (857 grains, 125 kPa stages,
# density x1000, 2 % tolerances), the paper's release, q, seed 1, with 2000 separation steps;
# its 200-step twin is `q-m3.3-s1-paper` of campaigns/release-modes.yaml (same scene otherwise).
# Run: dembreak run campaigns/paper-separation.yaml --out runs/paper-separation --log --threads 1
name: paper-separation
base:
  sample:
    n_particles: 857
    diameter: 0.002
    cylinder_diameter: 0.02
    void_ratio: 0.75
  loading:
    stress_increment: 125.0e3
    stress_tolerance: 0.02
    unbalanced_force_tolerance: 0.02
  breakage:
    fmax_strength: 41.7e6
    separation_steps: 2000
    release:
      mode: paper
  numerics:
    density_scale: 1000
  stop:
    max_stress: 20.0e6
    max_particles: 4000
    wall_clock_s: 3600
  output:
    snapshot_interval: 2.5e6
criteria: [q]
seeds: [1]
weibull_moduli: [3.3]
variants:
  sep2000: {}
