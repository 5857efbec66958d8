#!/usr/bin/env python3
"""The four breakage criteria measured on one snapshot of a dembreak run.

Usage: criteria_compare.py FILE [--snapshot INDEX]

For every particle of the snapshot (the last one by default) it computes the four
characteristic stresses from the stored stress tensor and contact forces:
q (octahedral shear), p (mean), sigma1 (major principal) and Fmax/d^2, and divides each by
that criterion's nominal strength at the particle's size,
k_c * fmax_strength * (d / d_ref)^(-3/m) (the surface size effect: -2/m), with the
diametric factors k = 0.900, 0.637, 1.910, 1 (from `dembreak summary --json`) and the run's
own fmax_strength, d_ref and m.
The ratios have no Weibull scatter: they say how close a grain of that size is to breaking
under each criterion in the same packing, so the criteria can be compared where the run
was made with only one of them.

Prints one row per generation (fragments of one generation all have the same size), over
the load-carrying particles (more than one contact): count, mean coordination, the median
ratio per criterion and the fraction of particles whose ratio exceeds 0.5.

Self-check: the run's own criterion, computed here, must equal `particles/char_stress` of
the file (relative 1e-9); exits 1 if it does not.
"""

import argparse
import sys

import h5py
import numpy as np

from dembreak_py import config_value, file_summary

ORDER = ["q", "p", "sigma1", "fmax"]


def stress_tensors(s):
    """(n, 3, 3) symmetric tensors from `particles/stress` rows: upper triangle xx, xy, xz,
    yy, yz, zz (Pa, compression positive)."""
    tensor = np.empty((len(s), 3, 3))
    tensor[:, 0, 0], tensor[:, 0, 1], tensor[:, 0, 2] = s[:, 0], s[:, 1], s[:, 2]
    tensor[:, 1, 0], tensor[:, 1, 1], tensor[:, 1, 2] = s[:, 1], s[:, 3], s[:, 4]
    tensor[:, 2, 0], tensor[:, 2, 1], tensor[:, 2, 2] = s[:, 2], s[:, 4], s[:, 5]
    return tensor


def characteristic_stresses(snap):
    """The four characteristic stresses (Pa) of every particle of a snapshot group."""
    part = snap["particles"]
    ev = np.linalg.eigvalsh(stress_tensors(part["stress"][:]))
    q = np.sqrt((ev[:, 0] - ev[:, 1]) ** 2 + (ev[:, 1] - ev[:, 2]) ** 2 + (ev[:, 2] - ev[:, 0]) ** 2) / 3.0
    ids = part["id"][:]
    row = np.full(int(ids.max()) + 1 if len(ids) else 0, -1, dtype=np.int64)
    row[ids] = np.arange(len(ids))
    fmax = np.zeros(len(ids))
    pair = snap["contacts/pair"][:]
    fn = snap["contacts/normal_force"][:]
    if len(pair):
        first = row[pair[:, 0]]
        np.maximum.at(fmax, first, fn)
        is_particle = pair[:, 1] >= 0
        second = row[pair[is_particle, 1]]
        np.maximum.at(fmax, second, fn[is_particle])
    d = 2.0 * part["radius"][:]
    return {"q": q, "p": ev.sum(axis=1) / 3.0, "sigma1": ev[:, 2], "fmax": fmax / d**2}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--snapshot", type=int, help="snapshot index (default: the last)")
    args = ap.parse_args()
    f = h5py.File(args.file, "r")
    cfg = f.attrs["config_yaml"]
    if isinstance(cfg, bytes):
        cfg = cfg.decode()
    own = str(f.attrs["criterion"])
    m = float(f.attrs["weibull_modulus"])  # root attribute (docs/hdf5-layout.md)
    # Diametric-compression factors k (a sphere between two opposite forces F has these
    # characteristic stresses times F / d^2): Rust's `Criterion::diametric_factor`, read from
    # `dembreak summary --json` (`diametric_factors`).
    factor = file_summary(args.file)["diametric_factors"]
    s_ref = float(config_value(cfg, "fmax_strength"))
    d_ref = float(config_value(cfg, "reference_diameter"))
    exponent = -3.0 / m if config_value(cfg, "size_effect") == "volume" else -2.0 / m
    names = sorted(f["snapshots"].keys())
    name = names[-1] if args.snapshot is None else f"{args.snapshot:04d}"
    if name not in f["snapshots"]:
        sys.exit(f"no snapshot {name}; the file has {names[0]}..{names[-1]}")
    snap = f["snapshots"][name]
    part = snap["particles"]
    stress = characteristic_stresses(snap)

    stored = part["char_stress"][:]
    scale = max(float(np.abs(stored).max()), 1.0)
    worst = float(np.abs(stress[own] - stored).max()) / scale if len(stored) else 0.0
    ok = worst <= 1e-9

    d = 2.0 * part["radius"][:]
    gen = part["generation"][:]
    coord = part["coordination"][:]
    size = (d / d_ref) ** exponent
    ratio = {c: stress[c] / (factor[c] * s_ref * size) for c in ORDER}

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
