#!/usr/bin/env python3
"""The four breakage criteria measured on one snapshot of a dembreak run.

Usage: criteria_compare.py FILE [--snapshot INDEX]

For every particle of the snapshot (the last one by default) it takes from
`dembreak particles FILE --snapshot INDEX` (docs/analysis.md, "Per-particle measures") the
four characteristic stresses, computed by dembreak's breakage code from the stored stress
tensor and contact forces: q (octahedral shear), p (mean), sigma1 (major principal) and
Fmax/d^2, and each criterion's nominal strength at the particle's size,
k_c * fmax_strength * (d / d_ref)^e (e = -3/m for the volume size effect, -2/m for the
surface one, 0 without), with the diametric factors k = 0.900, 0.637, 1.910, 1 and the run's
own fmax_strength, d_ref and m; and divides one by the other.
The ratios have no Weibull scatter: they say how close a grain of that size is to breaking
under each criterion in the same packing, so the criteria can be compared where the run
was made with only one of them.

Prints one row per generation (fragments of one generation all have the same size), over
the load-carrying particles (more than one contact): count, mean coordination, the median
ratio per criterion and the fraction of particles whose ratio exceeds 0.5.

Self-check: the run's own criterion, as dembreak recomputes it from the snapshot, must equal
`particles/char_stress` of the file (relative 1e-9); exits 1 if it does not.
"""

import argparse
import sys

import h5py
import numpy as np

from dembreak_py import particles

ORDER = ["q", "p", "sigma1", "fmax"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--snapshot", type=int, help="snapshot index (default: the last)")
    args = ap.parse_args()
    f = h5py.File(args.file, "r")
    own = str(f.attrs["criterion"])
    names = sorted(f["snapshots"].keys())
    name = names[-1] if args.snapshot is None else f"{args.snapshot:04d}"
    if name not in f["snapshots"]:
        sys.exit(f"no snapshot {name}; the file has {names[0]}..{names[-1]}")
    snap = f["snapshots"][name]
    part = snap["particles"]
    m = particles(args.file, int(name))
    stress = {c: np.asarray(m["char_stress_pa"][c], dtype=float) for c in ORDER}
    strength = {c: np.asarray(m["nominal_strength_pa"][c], dtype=float) for c in ORDER}

    stored = part["char_stress"][:]
    scale = max(float(np.abs(stored).max()), 1.0) if len(stored) else 1.0
    worst = float(np.abs(stress[own] - stored).max()) / scale if len(stored) else 0.0
    ok = worst <= 1e-9

    d = np.asarray(m["diameter_m"], dtype=float)
    gen = part["generation"][:]
    coord = part["coordination"][:]
    ratio = {c: stress[c] / strength[c] for c in ORDER}

    print(f"{args.file} snapshot {name}: sigma_v {snap.attrs['sigma_v'] / 1e6:.3f} MPa, "
          f"{len(d)} particles, run criterion {own}")
    print("characteristic stress / nominal strength at the particle's size, load-carrying particles")
    head = " ".join(f"{c:>7}" for c in ORDER)
    print(f"{'gen':>4} {'d (mm)':>8} {'n':>6} {'coord':>6} | median {head} | > 0.5 {head}")
    for g in np.unique(gen):
        sel = (gen == g) & (coord > 1)
        if not sel.any():
            continue
        med = " ".join(f"{np.median(ratio[c][sel]):7.3f}" for c in ORDER)
        over = " ".join(f"{np.mean(ratio[c][sel] > 0.5):7.3f}" for c in ORDER)
        print(f"{g:4d} {np.mean(d[sel]) * 1e3:8.4f} {sel.sum():6d} {coord[sel].mean():6.2f} | "
              f"       {med} |       {over}")
    rattlers = coord <= 1
    print(f"particles with at most one contact (left out): {rattlers.sum()}, "
          f"smallest diameter {d.min() * 1e3:.4f} mm")
    print(f"self-check ({own} against particles/char_stress): max relative difference {worst:.2e}"
          + ("" if ok else "  FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
