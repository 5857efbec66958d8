"""The breakage loop's settings against each other (campaigns/procedure.yaml): one Markdown row
per simulation of a folder, then one per variant (mean +- sd over its seeds), then what loaded
each generation of broken grains in each simulation, from `dembreak summary FOLDER --json`
alone (the trace measures are `breakage_trace`, docs/analysis.md).

Usage: scripts/python scripts/studies/procedure_table.py FOLDER|SUMMARY.json ... > table.md
(a folder of HDF5 files, or saved `dembreak summary --json` outputs, e.g. results/procedure/runs/*.json)
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from dembreak_py import mean_sd_text, read_summary_json, summary  # noqa: E402

# The snapshots of the fines, MPa: the stress of the snapshot nearest each (within 1.5 MPa).
AT_MPA = (15.0, 20.0)


def at(sim, mpa, key):
    snaps = [s for s in sim.get("snapshots", []) if abs(s["sigma_v_pa"] / 1e6 - mpa) <= 1.5]
    if not snaps:
        return None
    s = min(snaps, key=lambda s: abs(s["sigma_v_pa"] / 1e6 - mpa))
    return s.get(key)


def trace(sim, key, sub=None):
    t = sim.get("breakage_trace") or {}
    v = t.get(key)
    return v.get(sub) if sub and isinstance(v, dict) else v


# (header, function of a simulation object, printf format)
COLUMNS = [
    ("sigma_eq MPa", lambda s: (s.get("equilibrium_stress_pa") or float("nan")) / 1e6, "%.1f"),
    ("N end", lambda s: s.get("n_particles"), "%d"),
]
for mpa in AT_MPA:
    COLUMNS += [
        (f"N @{mpa:g}", lambda s, m=mpa: at(s, m, "n_particles"), "%d"),
        (f"d_min um @{mpa:g}", lambda s, m=mpa: (at(s, m, "finest_diameter_m") or float("nan")) * 1e6,
         "%.0f"),
        (f"N<0.1mm @{mpa:g}", lambda s, m=mpa: at(s, m, "n_fine"), "%d"),
    ]
COLUMNS += [
    ("mass <1.26mm @17", lambda s: at(s, 17.0, "mass_finer_1260um"), "%.2f"),
    ("largest stage", lambda s: s.get("max_stage_breakages"), "%d"),
    ("at MPa", lambda s: (s.get("max_stage_breakages_sigma_pa") or float("nan")) / 1e6, "%.1f"),
    ("NCL slope", lambda s: s.get("ncl_slope"), "%.2f"),
    ("NCL R2", lambda s: s.get("ncl_r2"), "%.2f"),
    ("D", lambda s: s.get("fractal_dimension"), "%.2f"),
    ("fine breaks", lambda s: trace(s, "n_fine"), "%d"),
    ("by sibling", lambda s: trace(s, "fine_partner", "sibling"), "%.2f"),
    ("by wall", lambda s: trace(s, "fine_partner", "wall"), "%.2f"),
    ("by grain >=2d", lambda s: trace(s, "fine_partner_larger_share"), "%.2f"),
    ("partner d / d", lambda s: trace(s, "fine_partner_ratio_median"), "%.0f"),
    ("fine Z", lambda s: trace(s, "fine_coordination_mean"), "%.1f"),
    ("next round", lambda s: trace(s, "fine_next_round_share"), "%.2f"),
    ("sigma/target", lambda s: trace(s, "fine_sigma_over_target_median"), "%.2f"),
    ("wall h", lambda s: (s.get("wall_s") or float("nan")) / 3600, "%.2f"),
]


def cell(v, fmt):
    if v is None or v != v:
        return "-"
    return fmt % v


def variant(name):
    """`q-m3.3-s1-hold` -> `q-m3.3-hold`: the name without its seed."""
    return "-".join(p for p in name.split("-") if not (p[:1] == "s" and p[1:].isdigit()))


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    sims = [o for arg in sys.argv[1:]
            for o in (read_summary_json(arg) if arg.endswith(".json") else summary(arg))
            if not o.get("group")]
    sims.sort(key=lambda s: (variant(s["name"]), s["name"]))
    head = ["simulation", "stop"] + [c[0] for c in COLUMNS]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for s in sims:
        row = [s["name"], s.get("stop_reason") or s.get("status") or "-"]
        row += [cell(f(s), fmt) for _, f, fmt in COLUMNS]
        print("| " + " | ".join(row) + " |")
    print()
    print("| variant | seeds | " + " | ".join(c[0] for c in COLUMNS) + " |")
    print("|" + "---|" * (len(COLUMNS) + 2))
    groups = {}
    for s in sims:
        groups.setdefault(variant(s["name"]), []).append(s)
    for g, members in groups.items():
        row = [g, str(len(members))]
        for _, f, fmt in COLUMNS:
            row.append(mean_sd_text([f(s) for s in members], fmt).replace(" (n %d)" % len(members), ""))
        print("| " + " | ".join(row) + " |")
    generation_table(sims)


# Generations shown in the per-generation table (1: the first fragments, 1.59 mm).
GENERATIONS = range(0, 9)


def generation_table(sims):
    """Per simulation and generation: breakages, the share loaded by the sibling, the share
    broken at the next check after their birth (Markdown)."""
    print()
    print("Per generation g (diameter 2 mm x 2^(-g/3)): breakages / share whose largest force was "
          "the sibling's / share broken at the next check after their birth.")
    print()
    print("| simulation | " + " | ".join(f"g{g}" for g in GENERATIONS) + " |")
    print("|" + "---|" * (len(GENERATIONS) + 1))
    for s in sims:
        gens = {g["generation"]: g for g in (s.get("breakage_trace") or {}).get("by_generation", [])}
        row = [s["name"]]
        for g in GENERATIONS:
            o = gens.get(g)
            if o is None:
                row.append("-")
                continue
            nr = o.get("next_round_share")
            row.append("%d / %.2f / %s" % (o["n"], o["partner"]["sibling"],
                                           "-" if nr is None else "%.2f" % nr))
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
