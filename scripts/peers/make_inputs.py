#!/usr/bin/env python3
"""Writes the peer codes' input data for dembreak's benchmark oedometer (scenes a and b of
docs/benchmark.md) from the packings shipped in data/packings, so the peer runs start from
exactly the state dembreak starts from.

For N (857 or 20000) it writes into OUT_DIR:
  oedo<N>.lmpdata   LAMMPS data file, atom_style sphere, one atom type
  oedo<N>.ligdata   LIGGGHTS data file, atom_style granular, two atom types (2 = wall material)
  plate<N>.stl      the top platen for LIGGGHTS: a square of two triangles at z = 0, moved to
                    z_top by the input script
  oedo<N>.env       shell-style parameters: N, Rc (cylinder radius, m), ZTOP (platen height, m)

Columns of both data files: id type diameter(m) density(kg/m3) x y z (m).

usage: make_inputs.py N OUT_DIR [PACKING_DIR]   (python3 + numpy only)
"""
import gzip
import os
import sys

import numpy as np

# Cylinder radius of each scene, m (src/scenes.rs::peer_oedometer).
RADIUS = {857: 0.01, 20000: 0.028577}
DENSITY = 2650.0  # kg/m3


def read_xyzr(path_base):
    """(N x 4) array x y z r (m) from <base>.xyzr or <base>.xyzr.gz."""
    if os.path.exists(path_base + ".xyzr"):
        return np.loadtxt(path_base + ".xyzr", ndmin=2)
    with gzip.open(path_base + ".xyzr.gz", "rt") as f:
        return np.loadtxt(f, ndmin=2)


def write_data(path, title, spheres, ntypes, box):
    (xlo, xhi), (ylo, yhi), (zlo, zhi) = box
    with open(path, "w") as f:
        f.write(f"{title}\n\n{len(spheres)} atoms\n{ntypes} atom types\n\n")
        f.write(f"{xlo:.9e} {xhi:.9e} xlo xhi\n{ylo:.9e} {yhi:.9e} ylo yhi\n")
        f.write(f"{zlo:.9e} {zhi:.9e} zlo zhi\n\nAtoms\n\n")
        for k, (x, y, z, r) in enumerate(spheres):
            f.write(f"{k + 1} 1 {2.0 * r:.12e} {DENSITY:g} {x:.12e} {y:.12e} {z:.12e}\n")


def write_plate(path, half):
    tri = (((-half, -half), (half, -half), (half, half)),
           ((-half, -half), (half, half), (-half, half)))
    with open(path, "w") as f:
        f.write("solid platen\n")
        for t in tri:
            f.write("  facet normal 0 0 -1\n    outer loop\n")
            for (x, y) in t:
                f.write(f"      vertex {x:.9e} {y:.9e} 0\n")
            f.write("    endloop\n  endfacet\n")
        f.write("endsolid platen\n")


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    n = int(sys.argv[1])
    out = sys.argv[2]
    here = os.path.dirname(os.path.abspath(__file__))
    pdir = sys.argv[3] if len(sys.argv) > 3 else os.path.join(here, "..", "..", "data", "packings")
    if n not in RADIUS:
        sys.exit(f"make_inputs.py: N = {n}: only 857 and 20000 exist")
    base = os.path.join(pdir, f"dense{n}")
    spheres = read_xyzr(base)
    with open(base + ".ztop") as f:
        ztop = float(f.read().split()[0])
    if spheres.shape != (n, 4):
        sys.exit(f"make_inputs.py: {base}: expected {n} lines of x y z r, got {spheres.shape}")
    rc = RADIUS[n]
    d = 2.0 * spheres[:, 3].max()
    rho = np.hypot(spheres[:, 0], spheres[:, 1]) + spheres[:, 3]
    # The packing is pressed (about 2 MPa): wall overlaps are micrometres, never 1 % of d.
    if rho.max() - rc > 0.01 * d or (spheres[:, 2] - spheres[:, 3]).min() < -0.01 * d:
        sys.exit(f"make_inputs.py: {base}: spheres outside the cylinder R = {rc} m")
    os.makedirs(out, exist_ok=True)
    # Fixed (non-periodic) box a little larger than the cylinder; the platen only moves down.
    box = ((-rc - d, rc + d), (-rc - d, rc + d), (-d, ztop + 2.0 * d))
    title = f"dembreak benchmark oedometer N={n} Rc={rc:g} ztop={ztop:.12e}"
    write_data(os.path.join(out, f"oedo{n}.lmpdata"), title, spheres, 1, box)
    write_data(os.path.join(out, f"oedo{n}.ligdata"), title, spheres, 2, box)
    write_plate(os.path.join(out, f"plate{n}.stl"), rc + 0.25 * d)
    with open(os.path.join(out, f"oedo{n}.env"), "w") as f:
        f.write(f"N={n}\nRc={rc!r}\nZTOP={ztop!r}\n")
    print(f"make_inputs.py: N = {n}, Rc = {rc} m, z_top = {ztop:.6e} m -> {out}")


if __name__ == "__main__":
    main()
