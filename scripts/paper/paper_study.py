#!/usr/bin/env python3
"""The paper study's table and Weibull-modulus sweep, from the committed per-run summaries.

Usage: scripts/python scripts/paper/paper_study.py RESULTS_DIR [--label CAMPAIGN=HEADING]...
                                                  [--previous DIR]
e.g.   scripts/python scripts/paper/paper_study.py results/paper --label paper=dembreak \
           --previous results/archive/paper-full-release

A column per campaign of the study that has runs in RESULTS_DIR (`paper`, and where present
`paper-limit`, `paper-ramp`); --label renames a column's heading; --previous DIR adds the
`paper` runs of an earlier study (DIR/runs/paper/) as a last column, "first study".

Reads RESULTS_DIR/runs/<campaign>/<sim>.json (`dembreak summary --json` of each finished
simulation, written by scripts/paper/paper_queue.sh) and, for the fines of p, <sim>.run.json
(scripts/compact.py). Computes no measure of a run: it reads them from the summaries, groups
them, averages over seeds and fits the sweep. Summaries written before a key (the committed
ones whose HDF5 files are gone) lack it; for those three measures are computed here from the
compact record, by the summary's rules: `particle_steps` (the cost), `ncl_slope_short` (the
NCL over the matched range) and `snapshots[].mass_finer_1260um` (finer_than). Writes into
RESULTS_DIR:

table.md, table.json  one row per measure, per criterion the paper's value beside dembreak's
                      mean +- sample standard deviation over the seeds of campaign `paper`,
                      and the same for `paper-limit` (0.1 mm comminution limit) and
                      `paper-ramp` (dembreak's release), with the number of runs
m_sweep.png, m_sweep.json  (where RESULTS_DIR has `paper-m-sweep` runs) NCL slope against m/6 (the compression law's 1/(2b), b = 3/m) for
                      q and Fmax/d^2 (campaigns `paper-m-sweep` and, for m = 3.3, `paper`), with
                      the least-squares line and the 95 % confidence interval of its slope;
                      and, per run that reached SHORT_RANGE times its yield in equilibrium, the
                      NCL slope over that matched range (the summary's `ncl_slope_short`; its
                      own fit, fit_short, drawn dotted)
"""

import glob
import json
import math
import os
import sys

# The shared helpers (scripts/dembreak_py.py) and tools live one folder up.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from dembreak_py import cumulative_particle_steps, mean_sd_text, read_summary_json  # noqa: E402

CRITERIA = ["q", "fmax", "sigma1", "p"]
# The study's campaigns (results/paper/runs/<campaign>/), in the order the run table lists them.
CAMPAIGNS = ["paper", "paper-ramp", "paper-fines", "paper-limit", "paper-m-sweep",
             "paper-fines-sweep"]
# The paper's reported values (de Bono & McDowell 2016, section 3), as text.
PAPER = {
    "yield stress (MPa)": {"q": "~11", "fmax": "between", "sigma1": "between", "p": "~5"},
    "normalised particle stress at yield": {c: "~0.3" for c in CRITERIA},
    "mean coordination at yield": {c: "~5" for c in CRITERIA},
    "NCL slope": {"q": "~0.5", "fmax": "~0.5", "sigma1": "bends", "p": "not linear"},
    "NCL R^2": {"q": "0.92", "fmax": "0.93", "sigma1": "0.85", "p": "0.11"},
    "final fractal dimension D": {"q": "~2.5", "fmax": "~2.5", "sigma1": "> 3, not linear",
                                  "p": "none (uniform)"},
    "D range (mm)": {c: "" for c in CRITERIA},
    "stress reached in equilibrium (MPa)": {"q": "45", "fmax": "", "sigma1": "", "p": "17"},
    "final particle count": {c: "~25 000 late" for c in CRITERIA},
    "mass finer than 1.26 mm at >= 17 MPa (%)": {"q": "", "fmax": "", "sigma1": "",
                                                 "p": "> 90"},
}


def runs(results, campaign):
    out = []
    for f in sorted(glob.glob(os.path.join(results, "runs", campaign, "*.json"))):
        if f.endswith(".run.json"):
            continue
        for s in read_summary_json(f):
            if s.get("group"):
                continue
            compact = f[: -len(".json")] + ".run.json"
            s["_compact"] = compact if os.path.exists(compact) else None
            out.append(s)
    return out


def finer_than(s, d_mm=1.26, at_pa=17e6):
    """Mass percent of particles finer than d_mm at the first snapshot at or past at_pa, and
    that snapshot's stress (MPa); None if the run has no such snapshot. A snapshot past the
    stress the run reached in equilibrium is the cut stage of a guard's stop, its stress a
    transient, and does not count. Reads the summary's `snapshots[].mass_finer_1260um` where
    it has it (d_mm 1.26), else the compact record's size classes (summaries written before
    the key)."""
    top = settled(s)[0] or 0.0
    snaps = s.get("snapshots") or []
    if d_mm == 1.26 and snaps and all("mass_finer_1260um" in q for q in snaps):
        for q in snaps:
            if at_pa * (1 - 1e-6) <= q["sigma_v_pa"] <= top * (1 + 1e-6):
                m = q["mass_finer_1260um"]
                return (None if m is None else 100 * m), q["sigma_v_pa"] / 1e6
        return None
    if not s["_compact"]:
        return None
    with open(s["_compact"]) as f:
        c = json.load(f)
    for q in c["snaps"]:
        if at_pa * (1 - 1e-6) <= q["sigma"] <= top * (1 + 1e-6):
            z = q["sizes"]
            pct = 100 * sum(m for d, m in zip(z["diameter"], z["mass_fraction"])
                            if d < d_mm * 1e-3 * (1 - 1e-6))
            return pct, q["sigma"] / 1e6
    return None


def series(s):
    """The compact record's series of run s (None without one)."""
    if not s["_compact"]:
        return None
    with open(s["_compact"]) as f:
        return json.load(f)["series"]


def settled(s):
    """(stress Pa, void ratio) of the last stage at equilibrium: `equilibrium_stress_pa` and
    `equilibrium_void_ratio` of the summary, or for a summary written before they existed the
    last row of the run's series flagged at equilibrium ((None, None) if none). A guard that
    stops a run inside a stage leaves that stage's stress a transient (docs/analysis.md, Run
    facts)."""
    if s.get("equilibrium_stress_pa") is not None:
        return s["equilibrium_stress_pa"], s.get("equilibrium_void_ratio")
    ser = series(s)
    rows = [(x, e) for x, e, ok in zip(ser["sigma_v"], ser["void_ratio"], ser["equilibrium"])
            if ok] if ser else []
    return rows[-1] if rows else (None, None)


def measures(s):
    """The table's measures of one run (None where the run has no value)."""
    d = s.get("fractal_dimension")
    rng = None
    if d is not None:
        rng = "%.2f-%.2f" % (s["fractal_d_min_m"] * 1e3, s["fractal_d_max_m"] * 1e3)
    ft = finer_than(s)
    mpa = lambda v: None if v is None else v / 1e6  # noqa: E731
    return {
        "yield stress (MPa)": mpa(s.get("yield_stress_pa")),
        "normalised particle stress at yield": s.get("yield_normalised_stress"),
        "mean coordination at yield": s.get("yield_mean_coordination"),
        "NCL slope": s.get("ncl_slope"),
        "NCL R^2": s.get("ncl_r2"),
        "final fractal dimension D": d,
        "D range (mm)": rng,
        "stress reached in equilibrium (MPa)": mpa(settled(s)[0]),
        "final particle count": s.get("n_particles"),
        "mass finer than 1.26 mm at >= 17 MPa (%)": None if ft is None else ft[0],
    }


def stats(vals):
    """'mean +- sd (n k)' of the numbers in vals, ranges listed, '-' if none."""
    nums = [v for v in vals if isinstance(v, (int, float))]
    text = [v for v in vals if isinstance(v, str)]
    if text:
        return "; ".join(text)
    return mean_sd_text(nums, "%.4g", "%.2g")


# The table's columns per criterion after the paper's value: (campaign, heading, key in
# table.json); a campaign without runs in the results folder has no column.
VARIANTS = [("paper", "dembreak (paper release)", "dembreak"),
            ("paper-limit", "0.1 mm limit", "limit"),
            ("paper-ramp", "ramp", "ramp")]


def columns(results, labels, previous):
    """The table's columns: (runs, heading, key in table.json)."""
    out = [(runs(results, camp), labels.get(camp, head), key)
           for camp, head, key in VARIANTS]
    out = [c for c in out if c[0]]
    if previous:
        out.append((runs(previous, "paper"), "first study", "first_study"))
    return out


def table(results, labels=None, previous=None):
    cols = columns(results, labels or {}, previous)
    rows, data = [], {}
    head = "| measure | " + " | ".join(
        " | ".join(["%s: paper" % c] + ["%s: %s" % (c, h) for _, h, _ in cols])
        for c in CRITERIA) + " |"
    rows.append(head)
    rows.append("|" + "---|" * (1 + (1 + len(cols)) * len(CRITERIA)))
    for key in PAPER:
        cells = []
        for c in CRITERIA:
            entry = {"paper": PAPER[key][c]}
            cells.append(PAPER[key][c])
            for group, _, k in cols:
                vals = [measures(s)[key] for s in group if s["criterion"] == c]
                entry[k] = vals
                cells.append(stats(vals))
            data.setdefault(c, {})[key] = entry
        rows.append("| %s | %s |" % (key, " | ".join(cells)))
    return rows, data, run_table(results)


def run_table(results):
    """One Markdown row per finished run of every campaign of the study, and the totals."""
    fmt = lambda v, f: "-" if v is None else f % v  # noqa: E731
    out = ["| simulation | campaign | stop | stress in equilibrium (MPa) | recorded at the stop "
           "(MPa) | N | yield (MPa) | NCL slope (R^2) | D (range mm, classes) | e in equilibrium "
           "| wall (s) | particle-steps |", "|" + "---|" * 12]
    total_wall = total_ps = 0.0
    for campaign in CAMPAIGNS:
        for s in runs(results, campaign):
            ps = particle_steps(s)
            total_wall += s.get("wall_s") or 0
            total_ps += ps or 0
            eq, e = settled(s)
            y = s.get("yield_stress_pa")
            ytxt = "-" if y is None else "%.2f%s" % (y / 1e6, "" if s.get("yield_stable") else " (not stable)")
            d = s.get("fractal_dimension")
            dtxt = "-" if d is None else "%.2f (%.2f-%.2f, %d)" % (
                d, s["fractal_d_min_m"] * 1e3, s["fractal_d_max_m"] * 1e3, s["fractal_classes"])
            ncl = s.get("ncl_slope")
            ntxt = "-" if ncl is None else "%.3f (%.3f)" % (ncl, s["ncl_r2"])
            out.append("| %s | %s | %s | %s | %s | %d | %s | %s | %s | %s | %.0f | %s |" % (
                s["name"], campaign, s.get("stop_reason") or s.get("status"),
                fmt(eq and eq / 1e6, "%.2f"), fmt(s.get("final_stress_pa") and s["final_stress_pa"] / 1e6, "%.2f"),
                s["n_particles"], ytxt, ntxt, dtxt, fmt(e, "%.4f"), s.get("wall_s") or 0,
                fmt(ps, "%.3g")))
    out.append("")
    out.append("Total: %.0f s of wall time (one core each), %.3g particle-steps."
               % (total_wall, total_ps))
    return out


def particle_steps(s):
    """Sum over stages of N_stage x the stage's steps (as scripts/studies/speed_vs_error.py counts
    the cost): the summary's `particle_steps`, or for a summary written before it the same sum
    from the compact record's series; None without either."""
    if s.get("particle_steps") is not None:
        return s["particle_steps"]
    ser = series(s)
    if ser is None:
        return None
    c = cumulative_particle_steps(ser)
    return c[-1] if c else 0.0


def t975(df):
    """Student t quantile (97.5 %) for df degrees of freedom: a table to 20, then
    1.96 + 2.37 / df (within 0.005 of the exact value beyond 20)."""
    table = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365,
             8: 2.306, 9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145,
             15: 2.131, 16: 2.120, 17: 2.110, 18: 2.101, 19: 2.093, 20: 2.086}
    return table.get(df, 1.96 + 2.37 / df)


# Upper end of the matched NCL range, in units of the yield stress: the shortest post-yield
# range of the m sweep's runs (Fmax/d^2 at m = 5, seed 1: 8.2 to 11.5 MPa). The summary's
# `ncl_slope_short` is over this range (analysis::metrics::NCL_SHORT_SPAN); here for the
# plot's label and the fallback.
SHORT_RANGE = 1.4


def ncl_short(s, factor=SHORT_RANGE):
    """NCL slope -d log10 e / d log10 sigma_v over the stages at equilibrium with
    sigma_y <= sigma_v <= factor sigma_y (least squares): the summary's `ncl_slope_short`.
    For a summary written before that key, the same fit from the compact record's series.
    None for a run that did not reach factor sigma_y in equilibrium (its range would not be
    the matched one), with fewer than 3 stages, without a yield, or (old summaries) without
    a compact record."""
    if "ncl_slope_short" in s and factor == SHORT_RANGE:
        return s["ncl_slope_short"]
    y, ser = s.get("yield_stress_pa"), series(s)
    top = settled(s)[0]
    if y is None or ser is None or top is None or top < factor * y * (1 - 1e-9):
        return None
    pts = [(math.log10(x), math.log10(e)) for x, e, ok in
           zip(ser["sigma_v"], ser["void_ratio"], ser["equilibrium"])
           if ok and x is not None and e is not None and x > 0 and e > 0
           and y <= x <= factor * y]
    f = line([a for a, _ in pts], [b for _, b in pts])
    return -f["slope"] if f else None


def line(x, y):
    """Least-squares line y = a0 + b x with the 95 % interval of b (None with fewer than 3
    points or one x)."""
    if len(set(x)) < 2 or len(x) < 3:
        return None
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxx = sum((a - mx) ** 2 for a in x)
    b = sum((a - mx) * (c - my) for a, c in zip(x, y)) / sxx
    a0 = my - b * mx
    res = sum((c - a0 - b * a) ** 2 for a, c in zip(x, y))
    se = math.sqrt(res / (n - 2) / sxx)
    t = t975(n - 2)
    return {"slope": b, "intercept": a0, "slope_ci95": [b - t * se, b + t * se], "n": n}


def sweep_runs(results):
    return [s for s in runs(results, "paper-m-sweep") + runs(results, "paper")
            if s["criterion"] in ("q", "fmax")]


def sweep(results):
    pts = [s for s in sweep_runs(results) if s.get("ncl_slope") is not None]
    x = [s["weibull_modulus"] / 6 for s in pts]
    y = [s["ncl_slope"] for s in pts]
    fit = line(x, y)
    return pts, x, y, fit


def main(results, labels=None, previous=None):
    rows, data, stops = table(results, labels, previous)
    with open(os.path.join(results, "table.md"), "w") as f:
        f.write("# The paper's measures against dembreak's (scripts/paper/paper_study.py)\n\n")
        f.write("\n".join(rows) + "\n\n## Runs\n\n")
        f.write("\n".join(stops) + "\n")
    if not runs(results, "paper-m-sweep"):
        with open(os.path.join(results, "table.json"), "w") as f:
            json.dump({"criteria": data, "runs": stops}, f, indent=1)
        print(os.path.join(results, "table.md"))
        return
    pts, x, y, fit = sweep(results)
    short = [ncl_short(s) for s in pts]
    fit_short = line([a for a, b in zip(x, short) if b is not None],
                     [b for b in short if b is not None])
    with open(os.path.join(results, "table.json"), "w") as f:
        json.dump({"criteria": data, "runs": stops}, f, indent=1)
    with open(os.path.join(results, "m_sweep.json"), "w") as f:
        json.dump({"points": [{"name": s["name"], "m": s["weibull_modulus"],
                               "ncl_slope": s["ncl_slope"], "ncl_r2": s.get("ncl_r2"),
                               "ncl_slope_short": b}
                              for s, b in zip(pts, short)],
                   "short_range_factor": SHORT_RANGE,
                   "fit_short": fit_short,
                   "no_ncl": [{"name": s["name"], "m": s["weibull_modulus"],
                               "stop_reason": s.get("stop_reason"),
                               "final_stress_pa": s.get("final_stress_pa"),
                               "n_particles": s.get("n_particles")}
                              for s in sweep_runs(results) if s.get("ncl_slope") is None],
                   "fit": fit}, f, indent=1)
    print(os.path.join(results, "table.md"))
    if pts:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5, 4))
        for c, mk in (("q", "o"), ("fmax", "s")):
            sel = [(a, b) for a, b, s in zip(x, y, pts) if s["criterion"] == c]
            if sel:
                ax.plot(*zip(*sel), mk, label=c)
        none = sorted({s["weibull_modulus"] / 6 for s in sweep_runs(results)
                       if s.get("ncl_slope") is None})
        if none:
            ax.plot(none, [0.0] * len(none), "x", color="grey",
                    label="no NCL (guard in the yield avalanche)")
        lim = [0, max(x + none) * 1.1]
        ax.plot(lim, lim, "k--", lw=1, label="law: slope = m/6")
        if fit:
            ax.plot(lim, [fit["intercept"] + fit["slope"] * v for v in lim], "r-", lw=1,
                    label="fit: %.2f (95 %%: %.2f to %.2f)" % (
                        fit["slope"], *fit["slope_ci95"]))
        if fit_short:
            ax.plot(lim, [fit_short["intercept"] + fit_short["slope"] * v for v in lim], "r:",
                    lw=1, label="fit, yield to %.1f x yield (%d runs): %.2f (%.2f to %.2f)" % (
                        SHORT_RANGE, fit_short["n"], fit_short["slope"],
                        *fit_short["slope_ci95"]))
        ax.set_xlabel("m / 6 (the law's NCL slope 1/(2b))")
        ax.set_ylabel("NCL slope of the run")
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(results, "m_sweep.png"), dpi=110)
        print(os.path.join(results, "m_sweep.png"))


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args or args[0].startswith("-"):
        sys.exit(__doc__)
    labels, previous, rest = {}, None, args[1:]
    while rest:
        opt = rest.pop(0)
        if opt == "--label" and rest and "=" in rest[0]:
            camp, head = rest.pop(0).split("=", 1)
            labels[camp] = head
        elif opt == "--previous" and rest:
            previous = rest.pop(0)
        else:
            sys.exit("paper_study.py: unknown or incomplete option %r\n\n%s" % (opt, __doc__))
    main(args[0], labels, previous)
