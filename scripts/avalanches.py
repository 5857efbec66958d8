#!/usr/bin/env python3
"""How close a run's grains are to breaking, snapshot by snapshot, and what breaks next.

Usage: avalanches.py FILE [--threshold R]

For every snapshot of a dembreak run it prints the fraction of the load-carrying breakable
particles (more than one contact, finite strength: grains under a comminution limit are
left out) whose characteristic stress is above R (default 0.8) times their own Weibull
strength, `particles/char_stress / particles/strength`, and the breakages recorded between
this snapshot and the next (from `series/n_broken`). Breakage in a stress-controlled run
comes in avalanches: the fraction builds up over quiet stages and drops after an avalanche.

Also per snapshot: the void ratio; how many of its grains are gone from the next snapshot
(they broke, at least once: the other breakages of the interval are of their fragments); and
the mean |z component| of those grains' minor principal stress axis, the axis their
fragments are placed on, from their stress tensor at this snapshot (0.5 for isotropic
directions, 0 horizontal, 1 vertical; `-` when none broke): `minor_axis_nz` of
`dembreak particles FILE --snapshot K`, the breakage model's own principal axes. A grain whose
tensor has no minor axis there (zero or isotropic: no contact at the snapshot) is left out of
the mean. The last snapshot has no next: `-`.
"""

import argparse
import sys

import h5py
import numpy as np

from dembreak_py import particles  # same folder


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("--threshold", type=float, default=0.8, help="ratio to strength (default 0.8)")
    args = ap.parse_args()
    if not 0.0 < args.threshold <= 1.0:
        sys.exit(f"--threshold {args.threshold}: must be in (0, 1]")
    f = h5py.File(args.file, "r")
    broken = f["series/n_broken"][:]
    names = sorted(f["snapshots"].keys())
    if not names:
        sys.exit(f"{args.file}: no snapshots")
    steps = f["series/steps"][:]
    # Breakages recorded up to each snapshot: that of the stage recorded at its step (0 for
    # the snapshot of the prepared sample, written before the first stage).
    done = []
    for n in names:
        at = np.flatnonzero(steps == f["snapshots"][n].attrs["step"])
        done.append(int(broken[at[0]]) if len(at) else 0)
    print(f"{args.file}: criterion {f.attrs['criterion']}, char_stress / strength > {args.threshold}")
    print(f"{'snap':>5} {'sigma_v (MPa)':>13} {'N':>7} {'breakable':>9} {'above (%)':>9} "
          f"{'broken until next':>17} {'e':>7} {'grains broken':>13} {'minor |n_z|':>11}")
    for k, name in enumerate(names):
        snap = f["snapshots"][name]
        part = snap["particles"]
        strength = part["strength"][:]
        sel = np.isfinite(strength) & (part["coordination"][:] > 1)
        ratio = part["char_stress"][:][sel] / strength[sel]
        above = 100.0 * np.mean(ratio > args.threshold) if sel.any() else 0.0
        later = (done[k + 1] if k + 1 < len(names) else int(broken[-1])) - done[k]
        if k + 1 < len(names):
            nxt = f["snapshots"][names[k + 1]]["particles/id"][:]
            gone = ~np.isin(part["id"][:], nxt)
            nz = None
            if gone.any():
                axis = np.asarray(particles(args.file, int(name))["minor_axis_nz"], dtype=float)
                nz = float(np.nanmean(axis[gone])) if np.isfinite(axis[gone]).any() else None
            tail = f"{gone.sum():13d} " + (f"{nz:11.3f}" if nz is not None else f"{'-':>11}")
        else:
            tail = f"{'-':>13} {'-':>11}"
        print(f"{name:>5} {snap.attrs['sigma_v'] / 1e6:13.3f} {len(strength):7d} {sel.sum():9d} "
              f"{above:9.2f} {later:17d} {snap.attrs['void_ratio']:7.4f} {tail}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
