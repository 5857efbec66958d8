#!/usr/bin/env python3
"""results/paper-density: q seed 1 of the paper study with density scaling x100 against the
committed x1000 runs (seeds 1 and 3), from their compact records (scripts/compact.py): e and N
at the recorded stage nearest each stress, and the steps each run took to 15.7 MPa.

Usage: scripts/python scripts/density_compare.py   (from the repository root; Markdown on stdout)
"""
import json, numpy as np
def load(p):
    s = json.load(open(p))["series"]
    return np.array(s["sigma_v"]), np.array(s["void_ratio"]), np.array(s["n_particles"]), np.array(s["steps"])
a = load("results/paper/runs/paper/q-m3.3-s1.run.json")      # x1000, seed 1
b = load("results/paper-density/q-m3.3-s1-x100.run.json")   # x100, seed 1
c = load("results/paper/runs/paper/q-m3.3-s3.run.json")      # x1000, seed 3
def at(r, x):
    i = int(np.argmin(abs(r[0] - x * 1e6))); return r[1][i], r[2][i], r[0][i] / 1e6
print("| sigma_v (MPa) | e x1000 s1 | e x100 s1 | e x1000 s3 | N x1000 s1 | N x100 s1 | N x1000 s3 |")
print("|---|---|---|---|---|---|---|")
for x in (2.5, 5, 7.5, 10, 12.5, 15):
    ea, na, _ = at(a, x); eb, nb, _ = at(b, x); ec, nc, _ = at(c, x)
    print(f"| {x} | {ea:.4f} | {eb:.4f} | {ec:.4f} | {na} | {nb} | {nc} |")
for r, n in ((a, "x1000 s1"), (b, "x100 s1")):
    m = r[0] <= 15.7e6
    print(n, "steps to 15.7 MPa:", int(r[3][m][-1]))
