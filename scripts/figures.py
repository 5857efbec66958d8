#!/usr/bin/env python3
"""Figures of a folder of dembreak simulations, written as PNGs into OUT (default DIR).

Usage: figures.py DIR [OUT]

DIR holds simulation files (DIR/*.h5), or the compact records that scripts/compact.py makes of
them (DIR/<name>.run.json, read where no <name>.h5 is present) beside each one's
`dembreak summary --json` output (DIR/<name>.json), as results/paper/runs/<campaign>/ does.
The runs of one criterion are drawn in one colour in Fig. 1 (every seed, faintly, and the
mean over the seeds at each stage both reached).

fig1_compression.png      log e vs log sigma_v, every simulation, with the law's slope 1/(2b)
fig3_normalised_stress.png e and particle count vs mean characteristic stress / initial strength
fig4_psd.png              percent finer by mass vs size, snapshots 1 MPa apart (one panel per run)
fig5_fractal.png          particles per size class vs size at the last snapshot, with D's line
fig6_fractal_evolution.png D vs sigma_v
fig7_work_surface.png     work per solid volume vs new surface per solid volume (eq. 16)
fig9_coordination.png     mean coordination vs size (snapshot nearest 25 000 particles)
fig10_stress_strength.png mean characteristic stress of load-carrying particles and mean
                          strength vs size (last snapshot)
fig11_class_stress.png    mean characteristic stress per size class vs sigma_v (panel per run)

The fractal dimension, its straight range and its line are those of `dembreak summary DIR
--json` (docs/analysis.md), read from DIR/summary.json when it is newer than every DIR/*.h5,
else from the dembreak binary ($DEMBREAK_BIN, target/release/dembreak, or `dembreak` on PATH).
"""

import json
import math
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import h5py  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402

from dembreak_py import by_name, config_value, read_summary_json, run_files, summary  # noqa: E402

DPI = 110


def load(path):
    """The data of one simulation that the figures draw, from its HDF5 file or its compact
    record (a `.run.json` written by scripts/compact.py from this function's result)."""
    if path.endswith(".run.json"):
        with open(path) as f:
            sim = json.load(f)
        def arr(v):  # null (a non-finite value in the file) back to NaN
            return np.asarray([np.nan if x is None else x for x in v])

        sim["series"] = {k: arr(v) for k, v in sim["series"].items()}
        for q in sim["snaps"]:
            q["sizes"] = {k: arr(v).astype(float) for k, v in q["sizes"].items()}
            q["sizes"]["count"] = q["sizes"]["count"].astype(np.uint64)
        return sim
    with h5py.File(path, "r") as f:
        a = f.attrs
        cfg = str(a["config_yaml"])
        sim = {
            "name": str(a["name"]),
            "criterion": str(a["criterion"]),
            "m": float(a["weibull_modulus"]),
            "series": {k: f["series"][k][:] for k in f["series"]},
            "snaps": [],
        }
        sim["d0"] = config_value(cfg, "diameter", 2e-3)
        for key in sorted(f["snapshots"]):
            g = f["snapshots"][key]
            sim["snaps"].append(
                {
                    "sigma": float(g.attrs["sigma_v"]),
                    "e": float(g.attrs["void_ratio"]),
                    "sizes": {k: g["sizes"][k][:] for k in g["sizes"]},
                }
            )
    return sim


def summaries(out, files):
    """Per-simulation objects of `dembreak summary OUT --json`, by name. Without HDF5 files,
    from the per-simulation summaries OUT/<name>.json."""
    if not any(f.endswith(".h5") for f in files):
        items = []
        for f in files:
            items.extend(read_summary_json(f[: -len(".run.json")] + ".json"))
        return by_name(items)
    return by_name(summary(out, files))


def settled(ser, n=None):
    """Mask of the rows of a series (its first n) to draw on a compression curve: positive
    stress and void ratio, at equilibrium. A guard that stops a run inside a stage records
    that stage as it was cut, its stress a transient (docs/analysis.md, Run facts)."""
    n = len(ser["sigma_v"]) if n is None else n
    ok = (ser["sigma_v"][:n] > 0) & (ser["void_ratio"][:n] > 0)
    if "equilibrium" in ser:
        ok &= np.asarray(ser["equilibrium"][:n]) != 0
    return ok


def fractal_line(fit):
    """(d_min, d_max, intercept, D) of a summary or snapshot object, None without a D."""
    if fit.get("fractal_dimension") is None:
        return None
    return (fit["fractal_d_min_m"], fit["fractal_d_max_m"], fit["fractal_intercept"],
            fit["fractal_dimension"])


def cs_normalised(sim, sigma):
    """The summary's mean characteristic stress / initial strength of the snapshot of run sim
    recorded at stress sigma (Pa); NaN where the summary has none."""
    for k, v in sim["cs_norm"].items():
        if abs(k - sigma) <= 1e-9 * max(abs(sigma), 1.0):
            return float("nan") if v is None else v
    return float("nan")


def seedless(name):
    """A simulation's name without its seed (`q-m3.3-s2-paper` -> `q-m3.3-paper`): the runs
    that differ only in the seed share it."""
    return re.sub(r"-s\d+(?=-|$)", "", name)


def plain_log(*axes, leads=(1, 2, 5)):
    """Plain numbers on log axes, at the ticks whose leading digit is in `leads`."""

    def label(v, _):
        if v <= 0:
            return ""
        lead = round(v / 10 ** math.floor(math.log10(v) + 1e-9), 6)
        return "%g" % v if lead in leads else ""

    for axis in axes:
        axis.set_major_formatter(FuncFormatter(label))
        axis.set_minor_formatter(FuncFormatter(label))


def panels(n):
    cols = min(n, 3)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 4 * rows), squeeze=False)
    for ax in axes.flat[n:]:
        ax.set_visible(False)
    return fig, list(axes.flat)


def save(fig, out, name):
    fig.tight_layout()
    path = os.path.join(out, name)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print(path)


def main(src, out=None):
    out = out or src
    os.makedirs(out, exist_ok=True)
    files = run_files(src)
    sims = []
    for p in files:
        try:
            sims.append(load(p))
        except (OSError, KeyError) as err:
            print("skipping %s: %s" % (p, err), file=sys.stderr)
    if not sims:
        sys.exit("no readable simulation files in %s" % src)
    summary = summaries(src, files)
    for s in sims:
        # What Rust computed for the run (docs/analysis.md): the initial strength sigma0(d0)
        # of the criterion, the compression law's slope 1/(2b), the initial particle count.
        o = summary.get(s["name"], {})
        s["strength0"] = o.get("initial_strength_pa") or float("nan")
        law = o.get("ncl_law_slope")
        s["b"] = 1.0 / (2.0 * law) if law else 0.0
        s["n0"] = float(o.get("n_particles_initial") or "nan")
        # Per snapshot, by its stress: the mean characteristic stress over the initial
        # strength (`snapshots[].mean_char_stress_normalised`).
        s["cs_norm"] = {q["sigma_v_pa"]: q.get("mean_char_stress_normalised")
                        for q in o.get("snapshots") or []}

    # Fig. 1: log e vs log sigma_v with the compression law's slope.
    fig, ax = plt.subplots(figsize=(6, 4.5))
    drawn = set()
    groups = {}
    for s in sims:
        groups.setdefault(seedless(s["name"]), []).append(s)
    for key, members in groups.items():
        if len(members) == 1:
            continue
        # Seeds of one criterion: each faintly, and the mean e and sigma_v stage by stage
        # over the stages every seed reached (the stages share their targets).
        n = min(len(g["series"]["sigma_v"]) for g in members)
        colour = None
        for g in members:
            sv, e = g["series"]["sigma_v"], g["series"]["void_ratio"]
            ok = settled(g["series"])
            line = ax.loglog(sv[ok] / 1e6, e[ok], "-", lw=0.7, alpha=0.35, color=colour)[0]
            colour = line.get_color()
        if n > 0:
            sv = np.mean([g["series"]["sigma_v"][:n] for g in members], axis=0)
            e = np.mean([g["series"]["void_ratio"][:n] for g in members], axis=0)
            ok = np.all([settled(g["series"], n) for g in members], axis=0)
            ax.loglog(sv[ok] / 1e6, e[ok], "-", lw=1.8, color=colour,
                      label="%s: mean of %d seeds" % (key, len(members)))
    for s in sims:
        sv, e = s["series"]["sigma_v"], s["series"]["void_ratio"]
        ok = settled(s["series"])
        if len(groups[seedless(s["name"])]) == 1:
            ax.loglog(sv[ok] / 1e6, e[ok], ".-", ms=3, label=s["name"])
        if s["b"] > 0 and s["m"] not in drawn and ok.any():
            drawn.add(s["m"])
            slope = 1.0 / (2.0 * s["b"])
            x = np.geomspace(sv[ok][-1] / 2, sv[ok][-1], 10)
            ax.loglog(x / 1e6, e[ok][-1] * (x / x[-1]) ** -slope, "k--",
                      label="law slope 1/(2b) = %.2f (m = %g)" % (slope, s["m"]))
    ax.set_xlabel("vertical stress $\\sigma_v$ (MPa)")
    ax.set_ylabel("void ratio e (-)")
    plain_log(ax.xaxis)
    plain_log(ax.yaxis, leads=range(1, 10))
    ax.legend(fontsize=7)
    save(fig, out, "fig1_compression.png")

    # Fig. 3: e and particle count vs normalised mean characteristic stress.
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4))
    for s in sims:
        x = [cs_normalised(s, q["sigma"]) for q in s["snaps"]]
        a.plot(x, [q["e"] for q in s["snaps"]], "o-", ms=3, label=s["name"])
        b.plot(x, [q["sizes"]["count"].sum() for q in s["snaps"]], "o-", ms=3, label=s["name"])
    for ax, yl in ((a, "void ratio e (-)"), (b, "number of particles (-)")):
        ax.set_xlabel("mean characteristic stress / initial strength (-)")
        ax.set_ylabel(yl)
        ax.legend(fontsize=7)
    save(fig, out, "fig3_normalised_stress.png")

    # Fig. 4: PSD by mass, snapshots at least 1 MPa apart.
    fig, axes = panels(len(sims))
    for ax, s in zip(axes, sims):
        smax = max([q["sigma"] for q in s["snaps"]] + [1.0])
        last = -np.inf
        for q in s["snaps"]:
            if q["sigma"] < last + 1e6 * (1 - 1e-9):
                continue
            last = q["sigma"]
            z = q["sizes"]
            order = np.argsort(z["diameter"])
            finer = 100 * np.cumsum(z["mass_fraction"][order])
            ax.semilogx(z["diameter"][order] * 1e3, finer, ".-",
                        color=plt.cm.viridis(q["sigma"] / smax))
        ax.set_title("%s (colour: $\\sigma_v$ 0 to %.0f MPa)" % (s["name"], smax / 1e6), fontsize=8)
        ax.set_xlabel("particle size d (mm)")
        ax.set_ylabel("percent finer by mass (%)")
        ax.set_ylim(0, 101)
        plain_log(ax.xaxis)
    save(fig, out, "fig4_psd.png")

    # Fig. 5: particles per size class vs size at the last snapshot, with the line of D
    # over its straight range only.
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for s in sims:
        if not s["snaps"]:
            continue
        z = s["snaps"][-1]["sizes"]
        line = fractal_line(summary.get(s["name"], {}))
        if line:
            label = "%s: D = %.2f (%.2f-%.2f mm)" % (s["name"], line[3], line[0] * 1e3, line[1] * 1e3)
        else:
            label = s["name"] + ": no D"
        pts = ax.loglog(z["diameter"] * 1e3, z["count"], "o", ms=4, label=label)[0]
        if line:
            d = np.geomspace(line[0], line[1], 20)
            ax.loglog(d * 1e3, 10 ** (line[2] - line[3] * np.log10(d)), "-", color=pts.get_color())
    ax.set_xlabel("particle size d (mm)")
    ax.set_ylabel("number of particles in the size class (-)")
    plain_log(ax.xaxis)
    ax.legend(fontsize=7)
    save(fig, out, "fig5_fractal.png")

    # Fig. 6: D vs sigma_v (snapshots with a straight range).
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for s in sims:
        snaps = summary.get(s["name"], {}).get("snapshots", [])
        pts = [(q["sigma_v_pa"] / 1e6, q["fractal_dimension"]) for q in snaps
               if q.get("fractal_dimension") is not None]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], "o-", ms=3, label=s["name"])
    ax.set_xlabel("vertical stress $\\sigma_v$ (MPa)")
    ax.set_ylabel("fractal dimension D (-)")
    ax.legend(fontsize=7)
    save(fig, out, "fig6_fractal_evolution.png")

    # Fig. 7: work per solid volume vs new surface per solid volume.
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for s in sims:
        vs = s["n0"] * math.pi / 6 * s["d0"] ** 3
        x = (s["series"]["surface_area"] - s["n0"] * math.pi * s["d0"] ** 2) / vs
        y = s["series"]["work_per_solid_volume"]
        gamma = float(x @ y / (x @ x)) if x @ x > 0 else float("nan")
        line = ax.plot(x / 1e3, y / 1e6, ".", ms=3,
                       label="%s: W/dS = %.0f J/m$^2$" % (s["name"], gamma))[0]
        ax.plot(x / 1e3, gamma * x / 1e6, "-", lw=0.8, color=line.get_color())
    ax.set_xlabel("new surface area per solid volume (1/mm)")
    ax.set_ylabel("work per solid volume (MJ/m$^3$)")
    ax.legend(fontsize=7)
    save(fig, out, "fig7_work_surface.png")

    # Fig. 9: mean coordination vs size, at the snapshot nearest 25 000 particles.
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for s in sims:
        if not s["snaps"]:
            continue
        q = min(s["snaps"], key=lambda q: abs(int(q["sizes"]["count"].sum()) - 25000))
        z = q["sizes"]
        ax.semilogx(z["diameter"] * 1e3, z["mean_coordination"], "o-", ms=4,
                    label="%s (%d particles)" % (s["name"], z["count"].sum()))
    ax.set_xlabel("particle size d (mm)")
    ax.set_ylabel("mean coordination number (-)")
    plain_log(ax.xaxis)
    ax.legend(fontsize=7)
    save(fig, out, "fig9_coordination.png")

    # Fig. 10: mean characteristic stress (load-carrying) and mean strength vs size.
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for s in sims:
        if not s["snaps"]:
            continue
        z = s["snaps"][-1]["sizes"]
        d = z["diameter"] * 1e3
        line = ax.loglog(d, z["mean_char_stress"] / 1e6, "o-", ms=4, label=s["name"])[0]
        fin = np.isfinite(z["mean_strength"])
        ax.loglog(d[fin], z["mean_strength"][fin] / 1e6, "s--", ms=3, color=line.get_color())
    ax.set_xlabel("particle size d (mm)")
    ax.set_ylabel("stress (MPa)")
    plain_log(ax.xaxis, ax.yaxis)
    ax.set_title("solid: mean characteristic stress (> 1 contact); dashed: mean strength",
                 fontsize=8)
    ax.legend(fontsize=7)
    save(fig, out, "fig10_stress_strength.png")

    # Fig. 11: mean characteristic stress per size class vs applied stress.
    fig, axes = panels(len(sims))
    for ax, s in zip(axes, sims):
        ds = sorted({round(float(d), 9) for q in s["snaps"] for d in q["sizes"]["diameter"]},
                    reverse=True)
        for i, dk in enumerate(ds):
            pts = []
            for q in s["snaps"]:
                z = q["sizes"]
                k = np.nonzero(np.isclose(z["diameter"], dk, rtol=1e-6))[0]
                if len(k) and np.isfinite(z["mean_char_stress"][k[0]]):
                    pts.append((q["sigma"] / 1e6, z["mean_char_stress"][k[0]] / 1e6))
            if pts:
                ax.plot(*zip(*pts), "o-", ms=3, color=plt.cm.plasma(i / max(len(ds), 1)),
                        label="d = %.3f mm" % (dk * 1e3))
        ax.set_title(s["name"], fontsize=8)
        ax.set_xlabel("vertical stress $\\sigma_v$ (MPa)")
        ax.set_ylabel("mean characteristic stress (MPa)")
        ax.legend(fontsize=6)
    save(fig, out, "fig11_class_stress.png")


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    main(*sys.argv[1:])
