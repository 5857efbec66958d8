#!/usr/bin/env python3
"""Speed against error for a campaign of one-at-a-time variants (campaigns/speed-vs-error.yaml,
campaigns/fines-scaling.yaml).

Usage: scripts/python scripts/studies/speed_vs_error.py DIR [--reference ref]
                                          [--reference-from REFDIR] [--out OUT]

A campaign of several criteria gets one set of tables per criterion (variants are compared
with the reference of the same criterion and seed); the plot shows the first criterion.

Reads DIR/manifest.json, DIR/summary.json (written by `dembreak summary DIR --json`) and the
/series of every DIR/<name>.h5. A DIR without manifest.json is a folder of committed records
(as scripts/paper/paper_queue.sh writes them under results/archive/paper-full-release/runs/<campaign>/): per
simulation <name>.json (`dembreak summary --json` of its file) and <name>.run.json (scripts/compact.py),
the variant read from the name, `<criterion>-m<modulus>-s<seed>-<variant>`.
--reference-from REFDIR takes the reference runs from such a folder of another campaign (the
simulations without a variant label, e.g. results/archive/paper-full-release/runs/paper): every seed of the criteria
and Weibull moduli of DIR, paired with DIR's runs by seed; they get the label of --reference. Writes into OUT (default DIR):
  table.md    one row per variant: speed-up and errors against the reference, mean over the
              seeds that both finished, with the seed-to-seed spread of the reference beside;
  table.json  the same numbers, and the per-seed values;
  pareto.png  speed-up against the error in e(sigma_v), one point per variant, Pareto front.

Definitions (each variant against the reference of the SAME seed):
  speed-up (cost)  particle-steps of the reference / particle-steps of the variant, where the
                   particle-steps of a run are sum over stages of N_stage x steps of the stage
                   (deterministic: does not depend on the machine's load; the summary's
                   `particle_steps_by_stage`);
  speed-up (wall)  wall seconds of the reference / wall seconds of the variant (noisy on a
                   shared machine: runs overlap in a thread pool);
  speed-up to the common stress (cost, wall)  the same ratios over the stages both runs
                   recorded (stage k has the same target in every run), for runs that stopped
                   at different stresses (a particle or wall-clock limit);
  PSD error        max over the size classes of |F_var(d) - F_ref(d)|, F the cumulative mass
                   fraction finer than d (absolute, i.e. percent passing / 100), at the
                   highest snapshot stress both runs have (snapshots within 5 % of a whole
                   multiple of 1 MPa);
  e error          max over the reference's stages of |e_var(s) - e_ref(s)| / e_ref(s), with
                   e_var interpolated linearly in log(s) at the reference's stresses s, over
                   the stress range both runs cover (sample preparation included: e at the
                   first stage);
  yield error      |sigma_y,var - sigma_y,ref| / sigma_y,ref (yield from `dembreak summary`);
  NCL slope error  |slope_var - slope_ref| / slope_ref;
  D error          |D_var - D_ref| (fractal dimension of the final snapshot, absolute; for
                   runs cut short by a limit, D of the highest common snapshot by the
                   cumulative rule, N(>= d) ~ d^-D over classes of >= 10 grains: the
                   summary's `snapshots[].fractal_dimension_cumulative`);
  N error          |N_var - N_ref| / N_ref (particle count at the last stage both recorded).

A run stopped by a limit (stop reason wall_clock, max_particles, min_time_step) ends with a
stage cut short, recorded without equilibrium, and a final snapshot taken there: that stage
and that snapshot are left out of every comparison (the yield and NCL slope, taken from
`dembreak summary` over the whole run, still include it).
Summaries written before `particle_steps_by_stage` and `snapshots[].fractal_dimension_cumulative`
(the committed ones whose HDF5 files are gone) lack them: for those the script computes the
same two measures from the series and size classes it reads (cumulative_particle_steps of
scripts/dembreak_py.py, psd_fractal here), by the same rules.
The paired errors themselves are comparisons between two runs, made here.

The reference's own seed-to-seed spread (max |x_seed - mean| / mean over seeds, D absolute)
is the noise floor: a variant's error well below it is not a real difference. For N it is
also given as the paired error is made: the mean over pairs of seeds of |N_a - N_b| / N_b at
the last stage both recorded. Where the references end at different stresses, in or
between avalanches, the two floors differ.

Because a changed setting decorrelates the trajectory, a paired error also contains the
seed-to-seed scatter. The systematic part is measured on the means over the seeds:
  e bias           max over the stress grid of |mean_e_var(s) - mean_e_ref(s)| / mean_e_ref(s)
                   (grid: the stage targets both cover);
  delta of a scalar  (mean_var - mean_ref) / mean_ref (D: mean_var - mean_ref), marked `!`
                   when it exceeds twice its standard error
                   sqrt(sd_var^2 / n_var + sd_ref^2 / n_ref), i.e. a real difference.
"""
import argparse
import json
import math
import os
import re
import sys

import h5py
import numpy as np

# The shared helpers (scripts/dembreak_py.py) and tools live one folder up.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from dembreak_py import finite, mean_sd, stage_costs  # noqa: E402
from figures import load  # noqa: E402


def series(path):
    with h5py.File(path, "r") as f:
        g = f["series"]
        return {k: np.asarray(g[k][...]) for k in g.keys()}


def cost(r, stages=None):
    """Particle-steps of run record r over its first `stages` stages (default: all it kept),
    from its cumulative costs r["cost"] (0 for none)."""
    k = len(r["cost"]) if stages is None else stages
    return r["cost"][k - 1] if k > 0 else 0.0


TRUNCATING_STOPS = ("wall_clock", "max_particles", "min_time_step")


def snapshot_psd(path, drop_last=False):
    """{stress in MPa (rounded): (class diameters, mass fractions, counts)} of the snapshots of
    a run whose sigma_v lies within 5 % of a whole number of MPa (without the last snapshot
    when `drop_last`)."""
    out = {}
    with h5py.File(path, "r") as f:
        if "snapshots" not in f:
            return out
        names = sorted(f["snapshots"], key=int)
        if drop_last:
            names = names[:-1]
        for name in names:
            g = f["snapshots"][name]
            k = whole_mpa(float(g.attrs["sigma_v"]))
            if k is None or "sizes" not in g:
                continue
            out[k] = (np.asarray(g["sizes"]["diameter"][...]),
                      np.asarray(g["sizes"]["mass_fraction"][...]),
                      np.asarray(g["sizes"]["count"][...]).astype(float))
    return out


def whole_mpa(sigma_pa):
    """The whole number of MPa (>= 1) within 5 % of which a snapshot's stress lies, or None."""
    s = sigma_pa / 1e6
    k = round(s)
    return k if k >= 1 and abs(s - k) <= 0.05 * k else None


def psd_fractal(d, n):
    """D of N(>= d) ~ d^-D, least squares in log-log over the classes with >= 10 grains
    (at least 3); NaN otherwise: the fallback for summaries written before
    `snapshots[].fractal_dimension_cumulative`, which holds it (the cumulative rule,
    analysis::metrics::fractal_dimension_cumulative; not the straight-range rule of the
    summary's `fractal_dimension`, docs/analysis.md)."""
    order = np.argsort(-d)
    d, n = d[order], n[order]
    cum = np.cumsum(n)
    ok = n >= 10
    if ok.sum() < 3:
        return float("nan")
    slope = np.polyfit(np.log(d[ok]), np.log(cum[ok]), 1)[0]
    return float(-slope)


def with_d(psd, s, drop_last):
    """The snapshot PSDs `psd` ({MPa: (diameters, mass fractions, counts)}) with the D of the
    cumulative rule appended to each: the summary s's `snapshots[].fractal_dimension_cumulative`
    of the snapshot at that stress (the last snapshot left out when `drop_last`, as in `psd`),
    or psd_fractal of its classes for a summary without the key."""
    snaps = (s or {}).get("snapshots") or []
    known = {}
    if snaps and all("fractal_dimension_cumulative" in q for q in snaps):
        for q in snaps[:-1] if drop_last else snaps:
            k = whole_mpa(q["sigma_v_pa"])
            if k is not None:
                v = q["fractal_dimension_cumulative"]
                known[k] = float("nan") if v is None else v
    return {k: (d, f, n, known[k] if k in known else psd_fractal(d, n))
            for k, (d, f, n) in psd.items()}


def psd_d_pair(a, b):
    """(D_a, D_b) of the highest common snapshot stress."""
    common = sorted(set(a) & set(b))
    if not common:
        return float("nan"), float("nan")
    k = common[-1]
    return a[k][3], b[k][3]


def psd_d_error(a, b):
    """|D_a - D_b| at the highest common snapshot stress (for runs cut short by a limit)."""
    common = sorted(set(a) & set(b))
    if not common:
        return float("nan")
    k = common[-1]
    return absdiff(a[k][3], b[k][3])


def psd_error(a, b):
    """Max |cumulative mass fraction finer than d| difference at the highest common stress."""
    common = sorted(set(a) & set(b))
    if not common:
        return float("nan")
    k = common[-1]
    (da, fa, _, _), (db, fb, _, _) = a[k], b[k]
    ds = np.unique(np.concatenate([da, db]))
    def cum(d, f):
        return np.array([f[d <= x].sum() for x in ds])
    return float(np.max(np.abs(cum(da, fa) - cum(db, fb))))


def e_error(ref, var):
    """Max relative difference of e at the reference's stresses (log-stress interpolation)."""
    sr, er = ref["sigma_v"], ref["void_ratio"]
    sv, ev = var["sigma_v"], var["void_ratio"]
    ok = (sr > 0) & np.isfinite(sr)
    sr, er = sr[ok], er[ok]
    okv = (sv > 0) & np.isfinite(sv)
    sv, ev = sv[okv], ev[okv]
    if len(sv) < 2 or len(sr) == 0:
        return float("nan")
    order = np.argsort(sv)
    sv, ev = sv[order], ev[order]
    inside = (sr >= sv[0]) & (sr <= sv[-1])
    if not inside.any():
        return float("nan")
    e_at = np.interp(np.log(sr[inside]), np.log(sv), ev)
    return float(np.max(np.abs(e_at - er[inside]) / er[inside]))


def rel(a, b):
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)) or b == 0:
        return float("nan")
    return abs(a - b) / abs(b)


def absdiff(a, b):
    if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
        return float("nan")
    return abs(a - b)


def fmean(xs):
    return mean_sd(xs)[0]


def n_common_error(a, b):
    """|N_a - N_b| / N_b at the last stage both series recorded (as a paired N error)."""
    k = min(len(a["n_particles"]), len(b["n_particles"]))
    if k == 0:
        return float("nan")
    return rel(float(a["n_particles"][k - 1]), float(b["n_particles"][k - 1]))


def spread(xs, absolute=False):
    xs = finite(xs)
    if len(xs) < 2:
        return float("nan")
    m = sum(xs) / len(xs)
    d = max(abs(x - m) for x in xs)
    return d if absolute else (d / abs(m) if m != 0 else float("nan"))


def e_on_grid(ser, grid):
    """e interpolated in log(stress) on `grid`; NaN outside the run's stress range."""
    sv, ev = ser["sigma_v"], ser["void_ratio"]
    ok = (sv > 0) & np.isfinite(sv)
    sv, ev = sv[ok], ev[ok]
    order = np.argsort(sv)
    sv, ev = sv[order], ev[order]
    out = np.full(len(grid), np.nan)
    if len(sv) >= 2:
        inside = (grid >= sv[0]) & (grid <= sv[-1])
        out[inside] = np.interp(np.log(grid[inside]), np.log(sv), ev)
    return out


def delta(var, ref, absolute=False):
    """(signed difference of the means, relative unless absolute; significant?)."""
    mv, sv, nv = mean_sd(var)
    mr, sr, nr = mean_sd(ref)
    if not (math.isfinite(mv) and math.isfinite(mr)) or (not absolute and mr == 0):
        return float("nan"), False
    d = mv - mr
    se = math.sqrt((sv ** 2 / nv if nv > 1 else 0) + (sr ** 2 / nr if nr > 1 else 0))
    sig = nv > 1 and nr > 1 and abs(d) > 2 * se
    return (d if absolute else d / abs(mr)), sig


def fmt(x, kind="pct"):
    if x is None or not math.isfinite(x):
        return "-"
    if kind == "pct":
        return f"{100 * x:.2f} %"
    if kind == "x":
        return f"{x:.2f}x"
    return f"{x:.3f}"


METRICS = [
    ("e_error", "max e error", "pct"),
    ("yield_error", "yield error", "pct"),
    ("ncl_error", "NCL slope error", "pct"),
    ("d_error", "D error (abs)", "num"),
    ("n_error", "final N error", "pct"),
    ("psd_error", "PSD error (abs)", "num"),
]


NAME = re.compile(r"^(?P<crit>[^-]+)-m(?P<m>[0-9.]+)-s(?P<seed>[0-9]+)(?:-(?P<variant>.+))?$")


def record_sims(d):
    """Simulations of a folder of committed records: dicts with name, criterion, m, seed,
    variant (None without a label), summary and the .run.json path."""
    sims = []
    for f in sorted(os.listdir(d)):
        if not f.endswith(".run.json"):
            continue
        name = f[: -len(".run.json")]
        m = NAME.match(name)
        jpath = os.path.join(d, name + ".json")
        if m is None or not os.path.exists(jpath):
            sys.exit(f"{os.path.join(d, f)}: not a committed record (needs a name "
                     "<criterion>-m<modulus>-s<seed>[-<variant>] and its <name>.json beside it)")
        s = json.load(open(jpath))
        s = s[0] if isinstance(s, list) else s
        sims.append({"name": name, "criterion": m["crit"], "m": float(m["m"]),
                     "seed": int(m["seed"]), "variant": m["variant"], "summary": s,
                     "path": os.path.join(d, f)})
    if not sims:
        sys.exit(f"{d}: no manifest.json and no committed records (<name>.run.json)")
    return sims


def campaign_sims(d):
    """Simulations of a campaign's output folder (manifest.json, summary.json, HDF5 files)."""
    manifest = json.load(open(os.path.join(d, "manifest.json")))
    summary_path = os.path.join(d, "summary.json")
    if not os.path.exists(summary_path):
        sys.exit(f"{summary_path} missing: run `dembreak summary {d} --json > {summary_path}`")
    summary = {s["name"]: s for s in json.load(open(summary_path))}
    sims = []
    for sim in manifest["simulations"]:
        if sim.get("variant") is None:
            sys.exit(f"{sim['name']}: the campaign has no variants")
        sims.append({"name": sim["name"], "criterion": sim.get("criterion", ""),
                     "m": sim.get("weibull_modulus"), "seed": sim["seed"],
                     "variant": sim["variant"], "summary": summary.get(sim["name"]),
                     "path": os.path.join(d, sim["file"])})
    return manifest["name"], sims


def record_series_psd(path, drop_last=False):
    """The /series and the snapshot PSDs (as snapshot_psd) of a compact record."""
    sim = load(path)
    snaps = sim["snaps"][:-1] if drop_last else sim["snaps"]
    psd = {}
    for q in snaps:
        k = whole_mpa(q["sigma"])
        if k is None:
            continue
        psd[k] = (np.asarray(q["sizes"]["diameter"]), np.asarray(q["sizes"]["mass_fraction"]),
                  np.asarray(q["sizes"]["count"]).astype(float))
    return sim["series"], psd


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--reference", default="ref", help="label of the reference variant")
    ap.add_argument("--reference-from", metavar="REFDIR",
                    help="folder of committed records holding the reference runs")
    ap.add_argument("--out", help="output folder (default DIR)")
    a = ap.parse_args()
    d = a.dir
    out = a.out or d
    if os.path.exists(os.path.join(d, "manifest.json")):
        name, sims = campaign_sims(d)
    else:
        sims = record_sims(d)
        name = os.path.basename(os.path.normpath(d))
    if a.reference_from:
        # Every seed of the criteria and moduli compared: the seeds without a variant run
        # still count in the reference's seed-to-seed spread (the noise floor).
        keys = {(s["criterion"], s["m"]) for s in sims}
        refs = [s for s in record_sims(a.reference_from)
                if s["variant"] is None and (s["criterion"], s["m"]) in keys]
        if not refs:
            sys.exit(f"{a.reference_from}: no run without a variant label of the criteria "
                     "and moduli of " + d)
        for s in refs:
            s["variant"] = a.reference
        sims = refs + sims
        name += f" (reference: {os.path.normpath(a.reference_from)})"
    unlabelled = [s["name"] for s in sims if s["variant"] is None]
    if unlabelled:
        sys.exit(f"{d}: simulations without a variant label: {', '.join(unlabelled)} "
                 "(give their campaign with --reference-from)")
    runs_all = {}  # (criterion, variant, seed) -> record
    variants = []
    criteria = []
    for sim in sims:
        crit = sim["criterion"]
        if crit not in criteria:
            criteria.append(crit)
        v = sim["variant"]
        if v not in variants:
            variants.append(v)
        s = sim["summary"]
        path = sim["path"]
        if s is None or s.get("status") != "done" or not os.path.exists(path):
            runs_all[(crit, v, sim["seed"])] = {
                "name": sim["name"],
                "status": s.get("status") if s else "missing",
                "stop_reason": s.get("stop_reason") if s else None,
            }
            continue
        truncated = s.get("stop_reason") in TRUNCATING_STOPS
        if path.endswith(".run.json"):
            ser, psd = record_series_psd(path, drop_last=truncated)
        else:
            ser = series(path)
            psd = snapshot_psd(path, drop_last=truncated)
        if truncated and len(ser["steps"]) > 0:
            # The last stage of such a run was cut short (recorded without equilibrium) and
            # its final snapshot taken there: neither is a state to compare.
            ser = {k: v[:-1] for k, v in ser.items()}
        costs = stage_costs(s, ser)
        runs_all[(crit, v, sim["seed"])] = {
            "name": sim["name"],
            "status": "done",
            "stop_reason": s.get("stop_reason"),
            "series": ser,
            "wall_s": s.get("wall_s"),
            "cost": costs,
            "particle_steps": cost({"cost": costs}),
            "yield": s.get("yield_stress_pa"),
            "ncl": s.get("ncl_slope"),
            "D": s.get("fractal_dimension"),
            "N": s.get("n_particles"),
            "final_stress": s.get("final_stress_pa"),
            "psd": with_d(psd, s, truncated),
            "truncated": truncated,
        }
    if a.reference not in variants:
        sys.exit(f"no variant labelled {a.reference!r}: labels are {variants}")
    all_lines = []
    all_json = {}
    plot_data = None
    for crit in criteria:
        runs = {(v, sd): r for (c, v, sd), r in runs_all.items() if c == crit}
        lines, js, pd = analyse(runs, variants, a.reference, name, crit,
                                len(criteria) > 1)
        all_lines += lines
        all_json[crit] = js
        if plot_data is None:
            plot_data = pd
    os.makedirs(out, exist_ok=True)
    write_outputs(out, a.reference, all_lines, all_json, plot_data, criteria)


def analyse(runs, variants, reference, name, crit, several):
    """Tables of one criterion: (markdown lines, JSON record, data of the plot)."""
    seeds = sorted({k[1] for k in runs})
    ref_done = {sd: runs[(reference, sd)] for sd in seeds
                if runs.get((reference, sd), {}).get("status") == "done"}
    rows = []
    for v in variants:
        per_seed = []
        failed = []
        for sd in seeds:
            r = runs.get((v, sd))
            if r is None:
                continue
            if r["status"] != "done":
                failed.append(f"s{sd}: {r['status']}")
                continue
            ref = ref_done.get(sd)
            if ref is None:
                continue
            k = min(len(ref["series"]["steps"]), len(r["series"]["steps"]))
            ref_k = cost(ref, k)
            var_k = cost(r, k)
            per_seed.append({
                "seed": sd,
                "speedup_cost": ref["particle_steps"] / r["particle_steps"],
                "speedup_cost_common": ref_k / var_k if var_k > 0 else float("nan"),
                "speedup_wall_common": (float(ref["series"]["wall_s"][k - 1])
                                        / float(r["series"]["wall_s"][k - 1])) if k > 0 else float("nan"),
                "common_stress_mpa": float(min(ref["series"]["sigma_v"][k - 1],
                                               r["series"]["sigma_v"][k - 1])) / 1e6 if k > 0 else float("nan"),
                "psd_error": psd_error(ref["psd"], r["psd"]),
                "d_pair": psd_d_pair(r["psd"], ref["psd"]),
                "truncated": r["truncated"] or ref["truncated"],
                "n_var_common": float(r["series"]["n_particles"][k - 1]) if k > 0 else float("nan"),
                "n_ref_common": float(ref["series"]["n_particles"][k - 1]) if k > 0 else float("nan"),
                "speedup_wall": (ref["wall_s"] / r["wall_s"]) if r["wall_s"] else float("nan"),
                "e_error": e_error(ref["series"], r["series"]),
                "yield_error": rel(r["yield"], ref["yield"]),
                "ncl_error": rel(r["ncl"], ref["ncl"]),
                "d_error": (absdiff(r["D"], ref["D"])
                            if not (r["truncated"] or ref["truncated"])
                            else psd_d_error(ref["psd"], r["psd"])),
                "n_error": n_common_error(r["series"], ref["series"]),
                "yield_mpa": (r["yield"] or float("nan")) / 1e6,
                "final_n": r["N"],
                "final_stress_mpa": r["final_stress"] / 1e6,
                "wall_s": r["wall_s"],
                "particle_steps": r["particle_steps"],
            })
        row = {"variant": v, "seeds": len(per_seed), "failed": failed, "per_seed": per_seed}
        for k in ["speedup_cost", "speedup_wall", "speedup_cost_common", "speedup_wall_common",
                  "common_stress_mpa", "final_stress_mpa", "yield_mpa", "final_n",
                  "wall_s"] + [m[0] for m in METRICS]:
            row[k] = fmean([p[k] for p in per_seed])
        row["e_error_max"] = max([p["e_error"] for p in per_seed], default=float("nan"))
        row["done_runs"] = [runs[(v, sd)] for sd in seeds
                            if runs.get((v, sd), {}).get("status") == "done"]
        rows.append(row)
    refs = list(ref_done.values())
    noise = {
        "e_error": fmean([e_error(r1["series"], r2["series"])
                          for i, r1 in enumerate(refs) for r2 in refs[i + 1:]]),
        "yield_error": spread([r["yield"] for r in refs]),
        "ncl_error": spread([r["ncl"] for r in refs]),
        "d_error": (spread([r["D"] for r in refs], absolute=True)
                    if not any(r["truncated"] for r in refs)
                    else fmean([psd_d_error(r1["psd"], r2["psd"])
                                for i, r1 in enumerate(refs) for r2 in refs[i + 1:]])),
        "n_error": spread([r["N"] for r in refs]),
        "n_error_common": fmean([n_common_error(r1["series"], r2["series"])
                                 for i, r1 in enumerate(refs) for r2 in refs[i + 1:]]),
        "psd_error": fmean([psd_error(r1["psd"], r2["psd"])
                            for i, r1 in enumerate(refs) for r2 in refs[i + 1:]]),
    }
    # Systematic differences: means over the seeds.
    ref_runs = list(ref_done.values())
    targets = [r["series"]["sigma_v"] for r in ref_runs]
    grid = np.unique(np.round(np.concatenate(targets) / 5e5) * 5e5) if targets else np.array([])
    grid = grid[grid > 0]
    def mean_curve(rs):
        if not rs:
            return np.full(len(grid), np.nan)
        c = np.array([e_on_grid(r["series"], grid) for r in rs])
        ok = np.all(np.isfinite(c), axis=0)
        m = np.full(len(grid), np.nan)
        m[ok] = c[:, ok].mean(axis=0)
        return m
    ref_curve = mean_curve(ref_runs)
    for r in rows:
        dr = r.pop("done_runs")
        c = mean_curve(dr)
        ok = np.isfinite(c) & np.isfinite(ref_curve)
        r["e_bias"] = float(np.max(np.abs(c[ok] - ref_curve[ok]) / ref_curve[ok])) if ok.any() else float("nan")
        for key, field, absolute in [("yield", "yield", False), ("ncl", "ncl", False),
                                     ("D", "D", True), ("N", "N", False)]:
            dv, sig = delta([x[field] for x in dr], [x[field] for x in ref_runs], absolute)
            r["delta_" + key] = dv
            r["sig_" + key] = sig
        if any(x["truncated"] for x in r["per_seed"]):
            # Runs cut short by a limit: D of the highest common snapshot, paired.
            dv, sig = delta([x["d_pair"][0] for x in r["per_seed"]],
                            [x["d_pair"][1] for x in r["per_seed"]], True)
            r["delta_D"], r["sig_D"] = dv, sig
        # N at the last stage both runs of a seed recorded (paired), not at their ends.
        dv, sig = delta([x["n_var_common"] for x in r["per_seed"]],
                        [x["n_ref_common"] for x in r["per_seed"]])
        r["delta_N"], r["sig_N"] = dv, sig
        r["n_yield"] = sum(1 for x in dr if x["yield"] is not None)
    # Pareto front on (speed-up by cost, max e error over seeds): not dominated by another.
    pts = [(r["variant"], r["speedup_cost"], r["e_error_max"]) for r in rows
           if math.isfinite(r["speedup_cost"]) and math.isfinite(r["e_error_max"])]
    front = set()
    for v, s, e in pts:
        if not any((s2 >= s and e2 <= e) and (s2 > s or e2 < e) for _, s2, e2 in pts):
            front.add(v)
    for r in rows:
        r["pareto"] = r["variant"] in front

    lines = [
        f"# Speed against error: {name}" + (f", criterion {crit}" if several else ""),
        "",
        f"Reference: `{reference}`; seeds {', '.join(str(s) for s in seeds)}; "
        f"{len(ref_done)} reference runs finished. Each error is the mean over the seeds of "
        "the variant against the reference of the same seed (definitions: "
        "scripts/studies/speed_vs_error.py). `*` marks the Pareto front (speed-up by cost "
        "against the worst seed's e error).",
        "",
        "### Paired errors (variant against the reference of the same seed, mean over seeds)",
        "",
        "| variant | seeds | speed-up (cost) | speed-up (wall) | to common stress: cost, wall (MPa) | max e error (worst seed) | "
        + " | ".join(m[1] for m in METRICS[1:]) + " | final stress (MPa) | yield (MPa) | final N | failed |",
        "|---|---|---|---|---|---|" + "---|" * (len(METRICS) - 1) + "---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['variant']}{' *' if r['pareto'] else ''} | {r['seeds']} | "
            f"{fmt(r['speedup_cost'], 'x')} | {fmt(r['speedup_wall'], 'x')} | "
            f"{fmt(r['speedup_cost_common'], 'x')}, {fmt(r['speedup_wall_common'], 'x')} "
            f"({fmt(r['common_stress_mpa'], 'num')}) | "
            f"{fmt(r['e_error'])} ({fmt(r['e_error_max'])}) | "
            + " | ".join(fmt(r[m[0]], m[2]) for m in METRICS[1:])
            + f" | {fmt(r['final_stress_mpa'], 'num')} | {fmt(r['yield_mpa'], 'num')} | "
            f"{fmt(r['final_n'], 'num')} | "
            f"{'; '.join(r['failed']) or ''} |")

    def sd_cell(r, key, kind):
        return fmt(r["delta_" + key], kind) + (" !" if r["sig_" + key] else "")
    lines += [
        "",
        "### Systematic differences (means over the seeds; `!` = beyond twice its standard error)",
        "",
        "| variant | e bias (mean curves) | yield delta (runs with a yield) | NCL slope delta | "
        "D delta (abs) | N delta (common stage) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['variant']} | {fmt(r['e_bias'])} | {sd_cell(r, 'yield', 'pct')} "
            f"({r['n_yield']}) | {sd_cell(r, 'ncl', 'pct')} | {sd_cell(r, 'D', 'num')} | "
            f"{sd_cell(r, 'N', 'pct')} |")
    lines += [
        "",
        "Seed-to-seed spread of the reference (the noise floor): "
        + ", ".join(f"{name} {fmt(noise[k], kind)}" for k, name, kind in METRICS)
        + " (e: mean pairwise max e difference between seeds).",
        "",
        "N at the last stage two seeds of the reference both recorded, mean pairwise "
        f"difference (the paired N error's own construction): {fmt(noise['n_error_common'])}.",
        "",
    ]
    js = {"seeds": seeds, "noise": noise, "rows": rows}
    return lines, js, (rows, pts, front, noise)


def write_outputs(d, reference, lines, js, plot_data, criteria):
    with open(os.path.join(d, "table.md"), "w") as f:
        f.write("\n".join(lines))
    with open(os.path.join(d, "table.json"), "w") as f:
        if len(criteria) == 1:
            doc = {"reference": reference, **js[criteria[0]]}
        else:
            doc = {"reference": reference, "criteria": js}
        json.dump(doc, f, indent=1, default=lambda x: None)
    print("\n".join(lines))
    rows, pts, front, noise = plot_data
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for r in rows:
        es = [p["e_error"] for p in r["per_seed"] if math.isfinite(p["e_error"])]
        ss = [p["speedup_cost"] for p in r["per_seed"]]
        if not es:
            continue
        x, y = r["speedup_cost"], r["e_error_max"] * 100
        ax.errorbar(x, y, xerr=[[x - min(ss)], [max(ss) - x]],
                    yerr=[[y - min(es) * 100], [0]], fmt="o" if r["pareto"] else "s",
                    color="C3" if r["pareto"] else "C0", ms=5, capsize=2)
        ax.annotate(r["variant"], (x, y), textcoords="offset points", xytext=(4, 4),
                    fontsize=8)
    fr = sorted([(s, e * 100) for v, s, e in pts if v in front])
    if fr:
        ax.plot(*zip(*fr), "--", color="C3", lw=1, label="Pareto front")
    if math.isfinite(noise["e_error"]):
        ax.axhline(noise["e_error"] * 100, color="grey", lw=0.8, ls=":",
                   label="seed-to-seed e difference")
    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%g"))
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    ax.set_xlabel("speed-up against the reference (particle-steps ratio)")
    ax.set_ylabel("max relative error in e(sigma_v), worst seed (%)")
    ax.set_title("Speed against error (bars: range over seeds)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(d, "pareto.png"), dpi=120)


if __name__ == "__main__":
    main()
