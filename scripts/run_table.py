#!/usr/bin/env python3
"""One row per simulation of a campaign folder: where breakage started and where the run is.

Usage: scripts/python scripts/run_table.py DIR   (markdown on stdout)

Columns: status and stop reason (DIR/<name>.h5 root attributes), stress of the first stage
with a breakage (MPa), the last stage's vertical stress (MPa), voids ratio, particle count,
breakages, recorded stages, the smallest particle diameter of the last snapshot (mm; the
automatic time step is proportional to it) and the wall-clock seconds the recorded stages
took (series `wall_s`: the time of the computation the state comes from; work redone after an
interruption is not counted twice).
"""
import os
import sys

import h5py
import numpy as np

from dembreak_py import attr, h5_files

def main():
    d = sys.argv[1]
    print("| simulation | status | stop | first breakage (MPa) | final sigma_v (MPa) | final e | "
          "N | breakages | stages | d_min at last snapshot (mm) | wall (s) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for path in h5_files(d):
        with h5py.File(path, "r") as f:
            s = f["series"]
            sig = np.asarray(s["sigma_v"][...])
            if len(sig) == 0:
                continue
            e = np.asarray(s["void_ratio"][...])
            n = np.asarray(s["n_particles"][...])
            nb = np.asarray(s["n_broken"][...])
            wall = np.asarray(s["wall_s"][...])
            first = np.flatnonzero(nb > 0)
            fb = f"{sig[first[0]] / 1e6:.3f}" if len(first) else "none"
            snaps = sorted(f["snapshots"].keys()) if "snapshots" in f else []
            dmin = "-"
            if snaps:
                r = f["snapshots"][snaps[-1]]["particles/radius"][...]
                dmin = f"{2e3 * r.min():.4f}" if len(r) else "-"
            print(f"| {os.path.basename(path)[:-3]} | {attr(f, 'status')} | "
                  f"{attr(f, 'stop_reason') or '-'} | {fb} | {sig[-1] / 1e6:.3f} | {e[-1]:.4f} | "
                  f"{n[-1]} | {nb[-1]} | {len(sig)} | {dmin} | {wall[-1]:.0f} |")


if __name__ == "__main__":
    main()
