"""What the scripts share: finding a campaign folder's files, reading what dembreak computed
(root attributes, `dembreak summary DIR --json`, `dembreak particles FILE --snapshot K`), one
reader of the resolved configuration, the cost in particle-steps of a summary (with its
fallback for summaries written before the key), the recorded stage nearest a stress, and
mean +- sample standard deviation (and its text).

Imported by the scripts (`from dembreak_py import ...`). A script of scripts/ finds it beside
itself; those of scripts/studies/ and scripts/paper/ put scripts/ on sys.path first. Only the
standard library here.
"""

import glob
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def h5_files(folder):
    """FOLDER/*.h5, sorted: the simulations of a campaign folder (one file each)."""
    return sorted(glob.glob(os.path.join(folder, "*.h5")))


def run_files(folder):
    """FOLDER/*.h5, and FOLDER/*.run.json (scripts/compact.py) of the simulations without
    an HDF5 file."""
    h5 = h5_files(folder)
    have = {os.path.basename(f)[: -len(".h5")] for f in h5}
    compact = [f for f in sorted(glob.glob(os.path.join(folder, "*.run.json")))
               if os.path.basename(f)[: -len(".run.json")] not in have]
    return h5 + compact


def attr(f, key, default="-"):
    """Root attribute `key` of an open h5py file, text decoded, `default` when absent."""
    v = f.attrs.get(key, default)
    return v.decode() if isinstance(v, bytes) else v


_REQUIRED = object()


def config_value(text, key, default=_REQUIRED):
    """The scalar `key: value` of a run's resolved configuration (root attribute
    `config_yaml`), first occurrence: a float when it reads as one, else the text without
    quotes. A missing key gives `default`, or exits naming the key when none is given.
    (The configuration's keys read by the scripts are unique in it.)"""
    m = re.search(r"^\s*" + re.escape(key) + r":\s*(\S+)\s*$", text, re.MULTILINE)
    if not m:
        if default is _REQUIRED:
            sys.exit(f"configuration has no {key!r}")
        return default
    v = m.group(1).strip("'\"")
    try:
        return float(v)
    except ValueError:
        return v


def dembreak_bin():
    """The dembreak binary: $DEMBREAK_BIN, else target/release/dembreak, else on PATH."""
    exe = os.environ.get("DEMBREAK_BIN") or os.path.join(ROOT, "target", "release", "dembreak")
    if not os.path.exists(exe):
        exe = shutil.which("dembreak") or sys.exit("no dembreak binary: build it or set DEMBREAK_BIN")
    return exe


def by_name(items):
    """{name: object} of the per-simulation objects of a summary list (groups left out)."""
    return {o["name"]: o for o in items if not o.get("group")}


def read_summary_json(path):
    """The objects of a saved `dembreak summary --json` (a list, or one object), as a list."""
    with open(path) as f:
        o = json.load(f)
    return o if isinstance(o, list) else [o]


def summary(folder, files=None):
    """The objects of `dembreak summary FOLDER --json`: FOLDER/summary.json when it is newer
    than every file of `files` (default: the folder's HDF5 files), else the command's output."""
    files = h5_files(folder) if files is None else files
    cached = os.path.join(folder, "summary.json")
    if os.path.exists(cached) and all(os.path.getmtime(cached) >= os.path.getmtime(f) for f in files):
        return read_summary_json(cached)
    return json.loads(subprocess.run([dembreak_bin(), "summary", folder, "--json"], check=True,
                                     capture_output=True, text=True).stdout)


def file_summary(path):
    """The object of `dembreak summary --json` for the one HDF5 file `path` (the command run
    on a temporary folder that links to it alone, so no other file is analysed)."""
    with tempfile.TemporaryDirectory() as tmp:
        os.symlink(os.path.abspath(path), os.path.join(tmp, os.path.basename(path)))
        return summary(tmp)[0]


def particles(path, snapshot=None):
    """The per-particle measures of one snapshot of the HDF5 file `path` (the last when
    `snapshot` is None): the object of `dembreak particles FILE --snapshot K`, whose arrays
    (one entry per particle, in the order of the snapshot's `particles/` arrays) are lists;
    docs/analysis.md, "Per-particle measures"."""
    cmd = [dembreak_bin(), "particles", path]
    if snapshot is not None:
        cmd += ["--snapshot", str(snapshot)]
    return json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)


def cumulative_particle_steps(series):
    """The cost in particle-steps up to the end of each stage of a series (a mapping with
    `n_particles` and `steps`, one entry per stage): sum over the stages so far of the stage's
    particle count times its steps. The fallback for summaries written before
    `particle_steps_by_stage`, which holds the same sums (analysis::metrics::particle_steps)."""
    out, prev, total = [], 0, 0
    for n, st in zip(series["n_particles"], series["steps"]):
        total += int(n) * (int(st) - prev)
        prev = int(st)
        out.append(float(total))
    return out


def stage_costs(s, series):
    """The cost in particle-steps up to the end of each stage of `series`, a run's series or
    its first stages: the summary `s`'s `particle_steps_by_stage` (cut to the series' length)
    where it has it for the whole series, else computed from the series
    (cumulative_particle_steps)."""
    k = len(series["steps"])
    by_stage = (s or {}).get("particle_steps_by_stage")
    if by_stage is not None and len(by_stage) >= k and len(by_stage) == s.get("n_stages"):
        return list(by_stage[:k])
    return cumulative_particle_steps(series)


def finite(xs):
    """The values of xs that are finite numbers (None and NaN left out)."""
    return [x for x in xs if x is not None and math.isfinite(x)]


def mean_sd(xs):
    """(mean, sample standard deviation, n) of the finite values of xs; the sd is NaN for
    fewer than two values, the mean NaN for none."""
    xs = finite(xs)
    if not xs:
        return float("nan"), float("nan"), 0
    m = sum(xs) / len(xs)
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (len(xs) - 1)) if len(xs) > 1 else float("nan")
    return m, sd, len(xs)


def mean_sd_text(xs, fmt="%.4g", fmt_sd=None):
    """'mean +- sd (n k)' of the finite values of xs, with the printf formats fmt (mean) and
    fmt_sd (sd; default fmt); 'mean (n 1)' for one value, '-' for none."""
    m, sd, n = mean_sd(xs)
    if not n:
        return "-"
    if n == 1:
        return (fmt % m) + " (n 1)"
    return (fmt % m) + " +- " + ((fmt_sd or fmt) % sd) + " (n %d)" % n


def nearest(values, target):
    """Index of the value nearest target (the first of equals): the recorded stage of a
    series whose stress is nearest a given one, both in the same unit."""
    return min(range(len(values)), key=lambda i: abs(values[i] - target))
