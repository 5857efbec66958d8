#!/usr/bin/env python3
"""results/paper-density: q of the paper study with density scaling x100 against the
committed x1000 runs of the same seeds, from their compact records (scripts/compact.py): e and
N at the recorded stage nearest each stress, and the steps each run took to a common stress.

Usage: scripts/python scripts/studies/density_compare.py   (from the repository root; Markdown on stdout)
"""
import json
import os
import sys

import numpy as np

# The shared helpers (scripts/dembreak_py.py) and tools live one folder up.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from dembreak_py import nearest  # noqa: E402

SEEDS = [1, 3]
X1000 = "results/archive/paper-full-release/runs/paper/q-m3.3-s{}.run.json"
X100 = "results/paper-density/q-m3.3-s{}-x100.run.json"


def load(path):
    s = json.load(open(path))["series"]
    return {k: np.array(s[k]) for k in ("sigma_v", "void_ratio", "n_particles", "steps")}


def at(run, mpa):
    i = nearest(run["sigma_v"], mpa * 1e6)
    return run["void_ratio"][i], run["n_particles"][i]


def main():
    pairs = [(s, load(X1000.format(s)), load(X100.format(s))) for s in SEEDS if os.path.exists(X100.format(s))]
    head = " | ".join(f"e x1000 s{s} | e x100 s{s}" for s, _, _ in pairs)
    headn = " | ".join(f"N x1000 s{s} | N x100 s{s}" for s, _, _ in pairs)
    print(f"| sigma_v (MPa) | {head} | {headn} |")
    print("|---" * (1 + 4 * len(pairs)) + "|")
    for x in (2.5, 5, 7.5, 10, 12.5, 15):
        es = " | ".join("%.4f | %.4f" % (at(a, x)[0], at(b, x)[0]) for _, a, b in pairs)
        ns = " | ".join("%d | %d" % (at(a, x)[1], at(b, x)[1]) for _, a, b in pairs)
        print(f"| {x} | {es} | {ns} |")
    print()
    for s, a, b in pairs:
        top = min(a["sigma_v"].max(), b["sigma_v"].max())
        steps = [int(r["steps"][r["sigma_v"] <= top][-1]) for r in (a, b)]
        print(f"- seed {s}: steps to {top / 1e6:.2f} MPa (the lower of the two ends): x1000 {steps[0]}, "
              f"x100 {steps[1]} ({steps[1] / steps[0]:.2f} times)")


if __name__ == "__main__":
    main()
