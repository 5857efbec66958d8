#!/usr/bin/env python3
"""Compare two campaign folders bit for bit: compare_runs.py DIR_A DIR_B

For every simulation of DIR_A's manifest.json: its HDF5 file in DIR_B must exist and hold the
same root attributes, the same /series (every dataset except wall_s, the wall-clock time) and
the same snapshots (every dataset and attribute, compared as bytes, NaN included); and its
ParaView file (<name>.vtkhdf), when DIR_A has one, the same datasets. Prints one line per
simulation; exits 0 when all are equal, 1 otherwise.
"""

import json
import os
import sys

import h5py
import numpy as np


def items(group, prefix=""):
    """(path, dataset) of every dataset below group, following external links."""
    out = []
    for k in sorted(group.keys()):
        obj = group[k]
        p = f"{prefix}/{k}"
        if isinstance(obj, h5py.Group):
            out += [(p + "@attrs", dict(obj.attrs))] + items(obj, p)
        else:
            out.append((p, obj))
    return out


def same(a, b):
    if isinstance(a, dict):
        if sorted(a) != sorted(b):
            return False
        return all(same(np.asarray(a[k]), np.asarray(b[k])) for k in a)
    a, b = np.asarray(a), np.asarray(b)
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    if a.dtype.kind == "O":
        return a.tolist() == b.tolist()
    return a.tobytes() == b.tobytes()


def compare_file(fa, fb, skip=()):
    bad = []
    with h5py.File(fa, "r") as a, h5py.File(fb, "r") as b:
        if not same(dict(a.attrs), dict(b.attrs)):
            bad.append("root attributes")
        ia, ib = items(a), items(b)
        if [p for p, _ in ia] != [p for p, _ in ib]:
            return bad + ["different sets of groups and datasets"], 0
        n = 0
        for (p, x), (_, y) in zip(ia, ib):
            if p in skip:
                continue
            if isinstance(x, dict):
                ok = same(x, y)
            else:
                ok = same(x[()], y[()]) and same(dict(x.attrs), dict(y.attrs))
                n += 1
            if not ok:
                bad.append(p)
    return bad, n


def main():
    if len(sys.argv) != 3:
        print(__doc__)
        return 2
    da, db = sys.argv[1:]
    with open(os.path.join(da, "manifest.json")) as f:
        sims = json.load(f)["simulations"]
    problems = 0
    for s in sims:
        fa, fb = os.path.join(da, s["file"]), os.path.join(db, s["file"])
        if not os.path.exists(fb):
            print(f"{s['name']}: MISSING in {db}")
            problems += 1
            continue
        bad, n = compare_file(fa, fb, skip=("/series/wall_s",))
        va, vb = fa[: -len(".h5")] + ".vtkhdf", fb[: -len(".h5")] + ".vtkhdf"
        nv = 0
        if os.path.exists(va):
            if not os.path.exists(vb):
                bad.append("no ParaView file")
            else:
                vbad, nv = compare_file(va, vb)
                bad += [f"vtkhdf {p}" for p in vbad]
        if bad:
            problems += 1
            print(f"{s['name']}: DIFFERENT: {', '.join(bad[:8])}")
        else:
            print(f"{s['name']}: bitwise equal ({n} datasets, series except wall_s; "
                  f"{nv} datasets of the ParaView file)")
    print(f"{len(sims) - problems} of {len(sims)} simulations equal")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
