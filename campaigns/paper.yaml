# The paper's four simulations at the paper's scale (de Bono & McDowell 2016): 857 silica
# grains of 2 mm in a 20 mm cylinder, e0 = 0.75, 125 kPa stress increments to 50 MPa, no
# density scaling, Weibull m = 3.3 with 41.7 MPa at 2 mm, the paper's fragment release (the
# full force of the siblings' overlap, `breakage.release.mode: paper`), at most 30000 particles.
# One simulation per criterion (q, p, sigma1, Fmax/d^2). Expect days of CPU time.
# Run: dembreak run campaigns/paper.yaml   (results in results/paper/; resumable)
name: paper
base:
  seed: 1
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
  breakage:
    fmax_strength: 41.7e6
    reference_diameter: 0.002
    size_effect: volume
    separation_steps: 2000
    release:
      mode: paper
  numerics:
    density_scale: 1.0
  stop:
    max_stress: 50.0e6
    max_particles: 30000
  output:
    snapshot_interval: 1.0e6
criteria: [q, p, sigma1, fmax]
seeds: [1]
weibull_moduli: [3.3]
