#!/usr/bin/env python3
"""What the grains of each size class carry at a run's last snapshot: its count, mean
coordination, and the mean characteristic stress of its load-carrying grains (more than one
contact) over its mean strength, as dembreak wrote them (`snapshots/<k>/sizes/`,
docs/hdf5-layout.md). For runs of one scene and several seeds: each class's values as the mean
over the runs that have the class, with the number of runs.

Usage: scripts/python scripts/studies/class_loads.py FILE.h5...   (Markdown on stdout)

Reads only the `sizes/` datasets and the snapshot's attributes; computes nothing but the
means over runs and the ratio of two of the class means.
"""

import math
import sys

import h5py


def last_sizes(path):
    with h5py.File(path, "r") as f:
        snap = f["snapshots"][max(f["snapshots"].keys(), key=int)]
        z = snap["sizes"]
        rows = {}
        for d, n, z_mean, cs, st in zip(z["diameter"][:], z["count"][:], z["mean_coordination"][:],
                                        z["mean_char_stress"][:], z["mean_strength"][:]):
            ratio = cs / st if math.isfinite(cs) and math.isfinite(st) and st > 0 else math.nan
            rows[round(float(d) * 1e6, 1)] = (int(n), float(z_mean), ratio)
        return float(snap.attrs["sigma_v"]), rows


def mean(xs):
    xs = [x for x in xs if math.isfinite(x)]
    return sum(xs) / len(xs) if xs else math.nan


def main(paths):
    runs = [last_sizes(p) for p in paths]
    print("Last snapshots: " + ", ".join("%s at %.1f MPa" % (p.rsplit("/", 1)[-1], s / 1e6)
                                         for p, (s, _) in zip(paths, runs)))
    print()
    print("| class diameter (um) | runs | count | mean coordination | char. stress of the "
          "load carriers / strength |")
    print("|---|---|---|---|---|")
    for d in sorted({d for _, rows in runs for d in rows}, reverse=True):
        have = [rows[d] for _, rows in runs if d in rows]
        fmt = lambda v, f: "-" if not math.isfinite(v) else f % v  # noqa: E731
        print("| %.1f | %d | %.0f | %s | %s |" % (
            d, len(have), mean([h[0] for h in have]), fmt(mean([h[1] for h in have]), "%.2f"),
            fmt(mean([h[2] for h in have]), "%.2f")))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
