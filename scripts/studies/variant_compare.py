#!/usr/bin/env python3
"""Two variants of a campaign side by side, per criterion, mean and spread over seeds.

Usage: scripts/python scripts/studies/variant_compare.py DIR VARIANT_A VARIANT_B [--at 5,10,15]

Reads DIR/<criterion>-m<m>-s<seed>-<variant>.h5 (the names a campaign with `variants:` gives)
and DIR/summary.json (`dembreak summary DIR --json`, for the yield and D). For each criterion
and variant, over the seeds: the void ratio (net of overlaps, /series/void_ratio) and the
particle count at the recorded stage nearest each stress of --at (MPa; only runs that reached
it), the largest number of breakages in one stage (/series n_broken differences) with its
stress, the yield stress and the fractal dimension of `dembreak summary`. Markdown on stdout;
values are mean +- sample standard deviation (n = seeds that have the value).
"""
import os
import re
import sys

import h5py
import numpy as np

# The shared helpers (scripts/dembreak_py.py) and tools live one folder up.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from dembreak_py import attr, by_name, h5_files, mean_sd_text, nearest, read_summary_json  # noqa: E402


def main(argv):
    if len(argv) < 4:
        sys.exit(__doc__)
    d, va, vb = argv[1], argv[2], argv[3]
    at = [5.0, 10.0, 15.0]
    if "--at" in argv:
        at = [float(x) for x in argv[argv.index("--at") + 1].split(",")]
    summ = {}
    path = os.path.join(d, "summary.json")
    if os.path.exists(path):
        summ = by_name(read_summary_json(path))
    rows = {}
    for f in h5_files(d):
        name = os.path.basename(f)[:-3]
        m = re.match(r"(.+)-m([0-9.]+)-s(\d+)-(.+)$", name)
        if not m or m.group(4) not in (va, vb):
            continue
        with h5py.File(f, "r") as h:
            s = h["series"]
            sig = s["sigma_v"][:] / 1e6
            e = s["void_ratio"][:]
            n = s["n_particles"][:]
            nb = np.diff(np.concatenate([[0], s["n_broken"][:]]))
            r = {"status": str(attr(h, "stop_reason"))}
        for x in at:
            k = nearest(sig, x) if len(sig) else None
            ok = k is not None and abs(sig[k] - x) <= 0.2
            r["e%g" % x] = float(e[k]) if ok else None
            r["n%g" % x] = float(n[k]) if ok else None
        k = int(np.argmax(nb)) if len(nb) else None
        r["burst"] = float(nb[k]) if k is not None else None
        r["burst_at"] = float(sig[k]) if k is not None else None
        r["end"] = float(sig[-1]) if len(sig) else None
        o = summ.get(name, {})
        r["yield"] = (o.get("yield_stress_pa") or 0) / 1e6 or None
        r["D"] = o.get("fractal_dimension")
        rows.setdefault((m.group(1), m.group(4)), []).append(r)
    cols = ["e%g" % x for x in at] + ["n%g" % x for x in at] + ["burst", "burst_at", "end", "yield", "D"]
    heads = (["e at %g MPa" % x for x in at] + ["N at %g MPa" % x for x in at]
             + ["largest stage burst", "at (MPa)", "final stress (MPa)", "yield (MPa)", "D"])
    fmts = ["%.4f"] * len(at) + ["%.0f"] * len(at) + ["%.0f", "%.2f", "%.2f", "%.2f", "%.2f"]
    print("| criterion | variant | " + " | ".join(heads) + " |")
    print("|---" * (len(heads) + 2) + "|")
    for (crit, var), rs in sorted(rows.items()):
        cells = [mean_sd_text([r[c] for r in rs], fm) for c, fm in zip(cols, fmts)]
        print("| %s | %s | " % (crit, var) + " | ".join(cells) + " |")
    print()
    print("Stop reasons: " + "; ".join("%s-%s: %s" % (c, v, ", ".join(r["status"] for r in rs))
                                       for (c, v), rs in sorted(rows.items())))


if __name__ == "__main__":
    main(sys.argv)
