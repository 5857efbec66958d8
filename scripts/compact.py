#!/usr/bin/env python3
"""Compact record of a dembreak simulation file, for keeping in git where the HDF5 file is not.

Usage: compact.py FILE.h5 OUT.run.json

Writes what scripts/figures.py draws (its `load`): the root attributes it uses, every /series
column, and per snapshot its stress, void ratio and size-class table (/snapshots/*/sizes).
No per-particle or per-contact array is kept; the per-snapshot measures are those of the
run's `dembreak summary --json`, kept beside the record. figures.py reads
OUT.run.json wherever the HDF5 file is absent.
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from figures import load  # noqa: E402


def plain(v):
    """JSON-ready lists of numpy arrays (non-finite values as null)."""
    if hasattr(v, "tolist"):
        v = v.tolist()
    if isinstance(v, list):
        return [plain(x) for x in v]
    if isinstance(v, float) and v != v or v in (float("inf"), float("-inf")):
        return None
    return v


def main(src, dst):
    sim = load(src)
    sim["series"] = {k: plain(v) for k, v in sim["series"].items()}
    for q in sim["snaps"]:
        q["sizes"] = {k: plain(v) for k, v in q["sizes"].items()}
    tmp = dst + ".tmp"
    with open(tmp, "w") as f:
        json.dump(sim, f, separators=(",", ":"))
    os.replace(tmp, dst)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(*sys.argv[1:])
