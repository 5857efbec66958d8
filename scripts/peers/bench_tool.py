#!/usr/bin/env python3
"""Helper of scripts/bench-peers.sh (python3 standard library only).

  bench_tool.py parse CODE N ROUND LOG TIMEFILE >> raw.jsonl
      One JSON record of a finished run: CODE = dembreak | liggghts | lammps, LOG its output,
      TIMEFILE the bash `time` line "real user sys" of the whole process. Exits non-zero with a
      message if the log lacks what the run must print.
  bench_tool.py wallfac LOG
      Prints F/F0 of scripts/peers/wallcheck.lmp (LAMMPS' sphere-wall modulus factor).
  bench_tool.py report RAW_JSONL META_JSON TABLE_MD RAW_JSON
      Medians per code and N, ratios to dembreak, stress agreement (PASS within 5 %); writes the
      markdown table and the raw JSON (meta + every run), prints the table.

Throughput = N x timed steps / wall seconds of the timed phase alone: dembreak's own
`particle_steps_per_s` (timed `run` calls only), the peers' "Loop time" of their timed `run`.
End stress = top-platen force / (pi Rc^2) after the timed phase, Pa, compression positive.
"""
import json
import os
import re
import statistics
import sys

STRESS_TOL = 0.05
PEERS = ("liggghts", "lammps")


def fail(msg):
    sys.exit(f"bench_tool.py: {msg}")


def read_time(path):
    try:
        real, user, sys_ = (float(x) for x in open(path).read().split()[:3])
    except (OSError, ValueError) as e:
        fail(f"{path}: cannot read the run's time line ({e})")
    return real, user + sys_


def parse(code, n, rnd, log, timefile):
    text = open(log, errors="replace").read()
    real, cpu = read_time(timefile)
    # The log's path as the repository names it (the script runs from the root), so that the
    # committed raw.json names no folder of the machine that ran it.
    rel = os.path.relpath(log)
    rec = {"code": code, "n": n, "round": rnd, "log": log if rel.startswith("..") else rel,
           "process_wall_s": real, "process_cpu_s": cpu,
           "process_cpu_share": cpu / real if real > 0 else None}
    if code == "dembreak":
        lines = [l for l in text.splitlines() if l.startswith("{")]
        if not lines:
            fail(f"{log}: no JSON line from `dembreak bench --json`")
        j = json.loads(lines[-1])
        if j["particles"] != n:
            fail(f"{log}: dembreak ran {j['particles']} particles, expected {n}")
        rec.update(steps=j["steps"], warmup=j["warmup_steps"], dt_s=j["dt_s"],
                   timed_wall_s=j["wall_s"], particle_steps_per_s=j["particle_steps_per_s"],
                   timed_cpu_share=(j["cpu_s"] / j["wall_s"]) if j.get("cpu_s") else None,
                   start_stress_pa=j["start_stress_pa"],
                   end_stress_pa=j["end_stress_pa"], mean_contacts=j["mean_contacts"],
                   mean_contacts_note="pairs and walls")
    else:
        if "ERROR" in text:
            line = next(l for l in text.splitlines() if "ERROR" in l)
            fail(f"{log}: {code} failed: {line}")
        loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
        end = re.search(r"BENCH_END step (\d+) platen_stress_pa (\S+) mean_contacts (\S+)", text)
        dt = re.search(r"BENCH_DT (\S+)", text)
        if len(loops) < 2 or not end or not dt:
            fail(f"{log}: {code} output lacks the warm-up and timed 'Loop time' lines or BENCH_END")
        wall, procs, steps, atoms = loops[-1]
        wall, steps, atoms = float(wall), int(steps), int(atoms)
        if atoms != n:
            fail(f"{log}: {code} ended with {atoms} atoms, expected {n} (grains lost?)")
        rec.update(steps=steps, warmup=int(loops[-2][2]), dt_s=float(dt.group(1)),
                   timed_wall_s=wall, particle_steps_per_s=n * steps / wall,
                   mpi_procs=int(procs), timed_cpu_share=cpu_share(text), end_stress_pa=float(end.group(2)),
                   mean_contacts=float(end.group(3)),
                   mean_contacts_note="pairs and walls" if code == "lammps" else "pairs only")
    print(json.dumps(rec))


def cpu_share(text):
    """LAMMPS' "xx% CPU use" of the last run (the timed one); None where not printed."""
    m = re.findall(r"([0-9.]+)% CPU use with", text)
    return float(m[-1]) / 100.0 if m else None


def med_or_none(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else None


def wallfac(log):
    m = re.search(r"WALLCHECK force_n (\S+) expected_n (\S+)", open(log, errors="replace").read())
    if not m:
        fail(f"{log}: no WALLCHECK line (LAMMPS single-contact check failed)")
    print(f"{float(m.group(1)) / float(m.group(2)):.6f}")


def fmt_e(x):
    return f"{x:.3e}".replace("e+0", "e").replace("e+", "e")


def report(raw_path, meta_path, table_path, json_path):
    runs = [json.loads(l) for l in open(raw_path) if l.strip()]
    meta = json.load(open(meta_path))
    if not runs:
        fail(f"{raw_path}: no runs")
    ns = sorted({r["n"] for r in runs})
    summary = []
    for n in ns:
        med = {}
        for code in ("dembreak",) + PEERS:
            rs = [r for r in runs if r["n"] == n and r["code"] == code]
            if not rs:
                continue
            med[code] = {
                "code": code, "n": n, "rounds": len(rs), "steps": rs[0]["steps"],
                "warmup": rs[0]["warmup"], "dt_s": rs[0]["dt_s"],
                "particle_steps_per_s": statistics.median(r["particle_steps_per_s"] for r in rs),
                "particle_steps_per_s_all": [r["particle_steps_per_s"] for r in rs],
                "end_stress_pa": statistics.median(r["end_stress_pa"] for r in rs),
                "end_stress_pa_all": [r["end_stress_pa"] for r in rs],
                "mean_contacts": statistics.median(r["mean_contacts"] for r in rs),
                "process_cpu_share": statistics.median(r["process_cpu_share"] for r in rs),
                "timed_cpu_share": med_or_none(r.get("timed_cpu_share") for r in rs),
            }
        d = med.get("dembreak")
        for code, m in med.items():
            if d and code != "dembreak":
                m["ratio_dembreak_over_peer"] = d["particle_steps_per_s"] / m["particle_steps_per_s"]
                m["stress_rel_diff"] = (m["end_stress_pa"] - d["end_stress_pa"]) / d["end_stress_pa"]
                m["stress_check"] = "PASS" if abs(m["stress_rel_diff"]) <= STRESS_TOL else "FAIL"
            summary.append(m)
    names = {"dembreak": f"dembreak {meta.get('dembreak_version', '')}".strip(),
             "liggghts": meta.get("liggghts_version", "LIGGGHTS"),
             "lammps": f"LAMMPS {meta.get('lammps_version', '')}".strip()}
    out = ["# dembreak beside LIGGGHTS and LAMMPS: benchmark oedometer, one core each", ""]
    out.append("| code | N | timed steps | particle-steps/s per core (median) | runs (particle-steps/s) "
               "| dembreak / peer | end platen stress (MPa) | vs dembreak | stress check (5 %) |")
    out.append("|---|---|---|---|---|---|---|---|---|")
    for m in summary:
        runs_s = ", ".join(fmt_e(x) for x in m["particle_steps_per_s_all"])
        if m["code"] == "dembreak":
            ratio, rel, chk = "1 (reference)", "-", "-"
        elif "ratio_dembreak_over_peer" in m:
            ratio = f"{m['ratio_dembreak_over_peer']:.2f}"
            rel = f"{100 * m['stress_rel_diff']:+.2f} %"
            chk = m["stress_check"]
        else:
            ratio, rel, chk = "-", "-", "no dembreak run"
        out.append(f"| {names[m['code']]} | {m['n']} | {m['steps']} | {fmt_e(m['particle_steps_per_s'])} "
                   f"| {runs_s} | {ratio} | {m['end_stress_pa'] / 1e6:.3f} | {rel} | {chk} |")
    out += ["",
            f"- Date: {meta['date']}; machine: {meta['nproc']} cores, {meta['cpu_model']}; "
            f"load average at start {meta['load_start']}, at end {meta.get('load_end', '?')}.",
            f"- Versions: dembreak {meta.get('dembreak_version', '?')} ({meta.get('rustc', '?')}); "
            f"{meta.get('liggghts_version', '?')} (Debian package {meta.get('liggghts_deb', '?')}); "
            f"LAMMPS {meta.get('lammps_version', '?')} (Debian package {meta.get('lammps_deb', '?')}).",
            f"- Command: `{meta['command']}`",
            f"- Protocol: {meta['rounds']} round(s), each running dembreak, LIGGGHTS, LAMMPS in turn "
            "(one process at a time, OMP_NUM_THREADS=1, dembreak `bench --threads-list 1 --no-profile`); "
            "median over rounds. Untimed warm-up then timed steps: "
            + "; ".join(f"N = {m['n']}: {m['warmup']} + {m['steps']}" for m in summary if m["code"] == "dembreak")
            + f", dt = {summary[0]['dt_s']:.4e} s, platen moving down at 1 /s from step 0.",
            "- particle-steps/s = N x timed steps / wall seconds of the timed phase alone "
            "(dembreak: its timed `run` calls; peers: LAMMPS/LIGGGHTS 'Loop time' of the timed `run`).",
            "- End platen stress = top-platen force / (pi Rc^2) after warm-up + timed steps "
            "(dembreak: force on wall 1; LAMMPS: sum of the platen's wall/gran/region contact forces; "
            "LIGGGHTS: mesh/surface/stress force). Check: |peer - dembreak| / dembreak <= 5 %.",
            f"- LAMMPS sphere-wall modulus factor measured on one contact: {meta.get('lammps_wallfac', '?')} "
            "(1.25 = this LAMMPS uses E/(2(1-nu)) for walls); its walls are given E / factor so that all "
            "three codes have E* = E/(2(1-nu^2)) at sphere-wall contacts.",
            "- Median share of a core each run got (CPU s / wall s; timed phase where the code reports "
            "it: dembreak and LAMMPS; whole process otherwise, start-up and file reading included): "
            + "; ".join(f"{m['code']} N={m['n']}: "
                        + (f"{100 * m['timed_cpu_share']:.0f} % timed" if m["timed_cpu_share"] is not None
                           else f"{100 * m['process_cpu_share']:.0f} % process")
                        for m in summary) + ".",
            ]
    if meta.get("note"):
        out.append(f"- Note: {meta['note']}")
    table = "\n".join(out) + "\n"
    open(table_path, "w").write(table)
    json.dump({"meta": meta, "summary": summary, "runs": runs}, open(json_path, "w"), indent=1)
    sys.stdout.write(table)
    bad = [m for m in summary if m.get("stress_check") == "FAIL"]
    return 3 if bad else 0


def main():
    a = sys.argv[1:]
    if a[:1] == ["parse"] and len(a) == 6:
        parse(a[1], int(a[2]), int(a[3]), a[4], a[5])
    elif a[:1] == ["wallfac"] and len(a) == 2:
        wallfac(a[1])
    elif a[:1] == ["report"] and len(a) == 5:
        sys.exit(report(*a[1:]))
    else:
        fail("usage: see the docstring (parse | wallfac | report)")


if __name__ == "__main__":
    main()
