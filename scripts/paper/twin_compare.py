#!/usr/bin/env python3
"""A variant of the paper study against its twins of campaigns/paper.yaml, run by run, from
the compact records the queue commits (results/archive/paper-full-release/runs/<campaign>/<sim>.run.json,
scripts/compact.py): `paper-fines` (the fines' inertia scaled below 0.1 mm) or `paper-limit`
(a 0.1 mm comminution limit). Both are bitwise their twins until the first fragment under
0.1 mm appears. For each pair: the first stage whose record differs (where the variant starts
to act), e and N at the recorded stage nearest each stress, the steps and wall time to the
lower of the two ends, and each run's last stage at equilibrium. Beside them, the seed spread
of the `paper` runs of the same criterion (sample standard deviation of e over the seeds that
reached that stress), the noise floor a difference is read against.

Usage: scripts/python scripts/paper/twin_compare.py [RUNS_DIR [VARIANT]]   (defaults
results/archive/paper-full-release/runs and paper-fines; Markdown on stdout). The seed spread also takes the
unfinished `paper` runs of RUNS_DIR/../progress/paper/, and a variant run not finished yet is
read from RUNS_DIR/../progress/VARIANT/, over the stages they completed. Rows short of
equilibrium are left out. The wall times compare only where both runs ran on the same machine
at the same load.
"""
import glob
import json
import os
import sys

import numpy as np

# The shared helpers (scripts/dembreak_py.py) and tools live one folder up.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from dembreak_py import nearest  # noqa: E402

STRESSES = (10, 12.5, 15, 17.5, 20, 25, 30, 35, 40, 45)
KEYS = ("sigma_v", "void_ratio", "n_particles", "steps", "wall_s")


def load(path):
    """The series of a compact record, its rows at equilibrium only: a guard that stops a run
    inside a stage records that stage as it was cut, its stress a transient
    (docs/analysis.md, Run facts)."""
    s = json.load(open(path))["series"]
    ok = np.array(s["equilibrium"]) != 0
    return {k: np.array(s[k])[ok] for k in KEYS}


def at(run, mpa):
    """e and N at the recorded stage nearest mpa, or None past the run's end."""
    if run["sigma_v"].max() < mpa * 1e6 * 0.99:
        return None
    i = nearest(run["sigma_v"], mpa * 1e6)
    return run["void_ratio"][i], int(run["n_particles"][i])


def first_difference(a, b):
    """Index of the first row where the two records differ in anything but the wall clock."""
    n = min(len(a["sigma_v"]), len(b["sigma_v"]))
    for i in range(n):
        if any(a[k][i] != b[k][i] for k in KEYS if k != "wall_s"):
            return i
    return None


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "results/archive/paper-full-release/runs"
    variant = sys.argv[2] if len(sys.argv) > 2 else "paper-fines"
    # Finished variant runs (runs/), else the stages an unfinished one completed (progress/).
    done = sorted(glob.glob(os.path.join(root, variant, "*.run.json")))
    names = {os.path.basename(p) for p in done}
    going = [p for p in sorted(glob.glob(os.path.join(root, "..", "progress", variant, "*.run.json")))
             if os.path.basename(p) not in names]
    if not done + going:
        sys.exit(f"no records in {root}/{variant} or {root}/../progress/{variant}")
    for path in done + going:
        sim = os.path.basename(path)[: -len(".run.json")]
        twin = os.path.join(root, "paper", sim + ".run.json")
        if not os.path.exists(twin):
            print(f"- {sim}: no twin in {root}/paper yet\n")
            continue
        a, b = load(twin), load(path)
        crit = sim.split("-")[0]
        # The seed spread: every `paper` run of the criterion, finished (runs/) or not
        # (progress/: the stages it completed).
        paths = sorted(glob.glob(os.path.join(root, "paper", crit + "-m3.3-s*.run.json")))
        paths += sorted(glob.glob(os.path.join(root, "..", "progress", "paper", crit + "-m3.3-s*.run.json")))
        seeds = [load(p) for p in paths]
        state = "" if path in done else f" ({variant} unfinished: the stages it completed)"
        print(f"## {sim}: paper against {variant}{state}\n")
        d = first_difference(a, b)
        if d is None:
            print("- the two records are equal over the stages both hold")
        else:
            print(f"- first stage that differs: row {d}, sigma_v {a['sigma_v'][d] / 1e6:.3f} MPa "
                  f"(paper N {a['n_particles'][d]}, {variant} N {b['n_particles'][d]}); "
                  "every earlier row is equal")
        print("- seed spread from: " + ", ".join(
            "%s (to %.2f MPa)" % (os.path.relpath(p, root), r["sigma_v"].max() / 1e6) for p, r in zip(paths, seeds)))
        for tag, r in (("paper", a), (variant, b)):
            print(f"- {tag}: last stage at equilibrium {r['sigma_v'][-1] / 1e6:.2f} MPa, N {r['n_particles'][-1]}, "
                  f"e {r['void_ratio'][-1]:.4f}, {r['steps'][-1]} steps, {r['wall_s'][-1]:.0f} s")
        top = min(a["sigma_v"].max(), b["sigma_v"].max())
        cost = [(int(r["steps"][r["sigma_v"] <= top][-1]), float(r["wall_s"][r["sigma_v"] <= top][-1])) for r in (a, b)]
        print(f"- to {top / 1e6:.2f} MPa (the lower end): steps {cost[0][0]} paper, {cost[1][0]} {variant} "
              f"({cost[1][0] / cost[0][0]:.2f} times); wall {cost[0][1]:.0f} s and {cost[1][1]:.0f} s\n")
        print(f"| sigma_v (MPa) | e paper | e {variant} | difference | seed sd of e (paper, n) | N paper | N {variant} |")
        print("|---|---|---|---|---|---|---|")
        for x in STRESSES:
            ea, eb = at(a, x), at(b, x)
            if ea is None and eb is None:
                continue
            es = [v[0] for v in (at(r, x) for r in seeds) if v is not None]
            sd = "%.4f (%d)" % (np.std(es, ddof=1), len(es)) if len(es) > 1 else "-"
            fa = "%.4f" % ea[0] if ea else "-"
            fb = "%.4f" % eb[0] if eb else "-"
            diff = "%+.4f" % (eb[0] - ea[0]) if ea and eb else "-"
            na = str(ea[1]) if ea else "-"
            nb = str(eb[1]) if eb else "-"
            print(f"| {x} | {fa} | {fb} | {diff} | {sd} | {na} | {nb} |")
        print()


if __name__ == "__main__":
    main()
