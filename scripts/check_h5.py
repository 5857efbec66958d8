#!/usr/bin/env python3
"""Check a dembreak simulation file (docs/hdf5-layout.md) with h5py.

Usage: check_h5.py FILE [--expect-json JSON] [--quiet]

Opens FILE, checks that every documented group, dataset and attribute exists with the right
shape, dtype and `units` attribute, that the snapshots are readable (external links of a
running run are followed, consolidated snapshots read in place) and internally consistent.
With --expect-json (a file name, or inline JSON text starting with "{"), also compares values:

    {
      "rtol": 1e-12,                      # relative tolerance of float comparisons
      "status": "done",                   # any root attribute ...
      "attrs": {"name": "run", "seed": 42, "weibull_modulus": 3.1},
      "series_rows": 3,                   # number of rows in /series
      "final": {"sigma_v": 2.0e6, "n_particles": 45},   # last row of /series
      "snapshots": [0, 1],                # indices referenced, ascending
      "snapshot_sizes": {"1": {"particles": 40, "contacts": 0, "sizes": 2}},
      "consolidated": true                # snapshots stored inside the file
    }

Exits 0 when everything matches, 1 with one line per problem otherwise, 2 when the file
cannot be opened.
"""

import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

FORMAT = "dembreak-simulation"
FORMAT_VERSION = 1
STATUSES = ("running", "done", "failed", "interrupted")
NO_PARENT = 2**64 - 1

# Root attributes: name -> kind ("str", "int", "float").
ROOT_ATTRS = {
    "format": "str",
    "format_version": "int",
    "dembreak_version": "str",
    "name": "str",
    "criterion": "str",
    "seed": "int",
    "weibull_modulus": "float",
    "config_yaml": "str",
    "status": "str",
    "status_message": "str",
    "stop_reason": "str",
}

# /series datasets: name -> (kind, units).
SERIES = {
    "sigma_v": ("float", "Pa"),
    "void_ratio": ("float", "1"),
    "void_ratio_nominal": ("float", "1"),
    "equilibrium": ("uint", "1"),
    "axial_strain": ("float", "1"),
    "n_particles": ("uint", "1"),
    "n_broken": ("uint", "1"),
    "mean_coordination": ("float", "1"),
    "work_per_solid_volume": ("float", "J/m3"),
    "surface_area": ("float", "m2"),
    "time": ("float", "s"),
    "steps": ("uint", "1"),
    "wall_s": ("float", "s"),
}

# Snapshot attributes: name -> kind.
SNAPSHOT_ATTRS = {"index": "int", "sigma_v": "float", "void_ratio": "float",
                  "void_ratio_nominal": "float", "height": "float", "cylinder_radius": "float",
                  "step": "int", "time": "float"}

# Snapshot datasets: group -> {name: (kind, columns or None, units)}.
SNAPSHOT = {
    "particles": {
        "id": ("uint", None, "1"),
        "position": ("float", 3, "m"),
        "radius": ("float", None, "m"),
        "velocity": ("float", 3, "m/s"),
        "strength": ("float", None, "Pa"),
        "stress": ("float", 6, "Pa"),
        "char_stress": ("float", None, "Pa"),
        "coordination": ("uint", None, "1"),
        "parent": ("uint", None, "1"),
        "generation": ("uint", None, "1"),
    },
    "contacts": {
        "pair": ("int", 2, "1"),
        "normal_force": ("float", None, "N"),
        "force": ("float", 3, "N"),
        "overlap": ("float", None, "m"),
    },
    "sizes": {
        "diameter": ("float", None, "m"),
        "count": ("uint", None, "1"),
        "mass_fraction": ("float", None, "1"),
        "mean_coordination": ("float", None, "1"),
        "mean_char_stress": ("float", None, "Pa"),
        "mean_strength": ("float", None, "Pa"),
    },
}


# /breakage: one row per broken grain (docs/hdf5-layout.md); name -> (kind, cols, units).
BREAKAGE = {
    "stage": ("uint", None, "1"),
    "round": ("uint", None, "1"),
    "step": ("uint", None, "1"),
    "time": ("float", None, "s"),
    "id": ("uint", None, "1"),
    "parent": ("uint", None, "1"),
    "generation": ("uint", None, "1"),
    "diameter": ("float", None, "m"),
    "char_stress": ("float", None, "Pa"),
    "strength": ("float", None, "Pa"),
    "coordination": ("uint", None, "1"),
    "fmax": ("float", None, "N"),
    "fmax_partner_kind": ("uint", None, "1"),
    "fmax_partner": ("int", None, "1"),
    "fmax_partner_diameter": ("float", None, "m"),
    "sibling_force": ("float", None, "N"),
    "release_active": ("uint", None, "1"),
    "sigma_v": ("float", None, "Pa"),
    "target": ("float", None, "Pa"),
    "fragments": ("uint", 2, "1"),
}
NO_PARENT = 2**64 - 1


class Checker:
    def __init__(self, path):
        self.path = path
        self.problems = []

    def fail(self, where, msg):
        self.problems.append(f"{where}: {msg}")

    # -- helpers ------------------------------------------------------------------------

    @staticmethod
    def kind_ok(value_or_dtype, kind):
        if kind == "str":
            return isinstance(value_or_dtype, (str, bytes))
        dt = np.asarray(value_or_dtype).dtype if not isinstance(value_or_dtype, np.dtype) \
            else value_or_dtype
        if kind == "float":
            return dt.kind == "f" and dt.itemsize == 8
        if kind == "int":
            return dt.kind in "iu"
        if kind == "uint":
            return dt.kind == "u"
        return False

    def check_attr(self, obj, where, name, kind):
        if name not in obj.attrs:
            self.fail(where, f"missing attribute {name!r}")
            return None
        value = obj.attrs[name]
        if isinstance(value, np.ndarray) and value.shape != ():
            self.fail(where, f"attribute {name!r} is not a scalar (shape {value.shape})")
            return None
        if not self.kind_ok(value, kind):
            self.fail(where, f"attribute {name!r} = {value!r} is not of kind {kind}")
            return None
        if isinstance(value, bytes):
            value = value.decode("utf-8")
        return value

    def check_dataset(self, group, where, name, kind, cols, units, rows=None):
        """Checks one dataset; returns its data (numpy array) or None."""
        path = f"{where}/{name}"
        if name not in group:
            self.fail(path, "missing dataset")
            return None
        ds = group[name]
        if not isinstance(ds, h5py.Dataset):
            self.fail(path, "is not a dataset")
            return None
        want_ndim = 1 if cols is None else 2
        if ds.ndim != want_ndim:
            self.fail(path, f"expected {want_ndim}-D, found shape {ds.shape}")
            return None
        if cols is not None and ds.shape[1] != cols:
            self.fail(path, f"expected shape (N, {cols}), found {ds.shape}")
        if rows is not None and ds.shape[0] != rows:
            self.fail(path, f"expected {rows} rows, found {ds.shape[0]}")
        if not self.kind_ok(ds.dtype, kind):
            self.fail(path, f"dtype {ds.dtype} is not of kind {kind}")
        if name == "pair" and ds.dtype != np.int64:
            self.fail(path, f"dtype {ds.dtype}, expected int64")
        if "units" not in ds.attrs:
            self.fail(path, "missing attribute 'units'")
        else:
            u = ds.attrs["units"]
            u = u.decode("utf-8") if isinstance(u, bytes) else u
            if u != units:
                self.fail(path, f"units {u!r}, expected {units!r}")
        if ds.chunks is None or any(c < 1 for c in ds.chunks):
            self.fail(path, f"not chunked (chunks {ds.chunks})")
        if ds.compression != "gzip":
            self.fail(path, f"compression {ds.compression}, expected gzip (deflate)")
        if not ds.shuffle:
            self.fail(path, "shuffle filter missing")
        return ds[()]

    # -- layout ---------------------------------------------------------------------------

    def check_root(self, f):
        attrs = {}
        for name, kind in ROOT_ATTRS.items():
            attrs[name] = self.check_attr(f, "/", name, kind)
        if attrs["format"] is not None and attrs["format"] != FORMAT:
            self.fail("/", f"format {attrs['format']!r}, expected {FORMAT!r}")
        if attrs["format_version"] is not None and int(attrs["format_version"]) != FORMAT_VERSION:
            self.fail("/", f"format_version {attrs['format_version']}, expected {FORMAT_VERSION}")
        if attrs["status"] is not None and attrs["status"] not in STATUSES:
            self.fail("/", f"status {attrs['status']!r} not one of {STATUSES}")
        return attrs

    def check_series(self, f):
        if "series" not in f:
            self.fail("/series", "missing group")
            return {}
        g = f["series"]
        n = g["sigma_v"].shape[0] if "sigma_v" in g else None
        data = {}
        for name, (kind, units) in SERIES.items():
            data[name] = self.check_dataset(g, "/series", name, kind, None, units, n)
        return data

    def check_breakage(self, f):
        """The record's columns, and its line of descent: every broken fragment was made by
        an earlier row, every broken grain broke past its strength."""
        if "breakage" not in f:
            self.fail("/breakage", "missing group")
            return None
        g = f["breakage"]
        n = g["id"].shape[0] if "id" in g else None
        data = {}
        for name, (kind, cols, units) in BREAKAGE.items():
            data[name] = self.check_dataset(g, "/breakage", name, kind, cols, units, n)
        if any(v is None for v in data.values()) or not n:
            return data
        made = {}
        for k in range(n):
            i = int(data["id"][k])
            if i in made and made[i] is None:
                self.fail("/breakage", f"row {k}: grain {i} broke twice")
            if data["generation"][k] > 0 and i not in made:
                self.fail("/breakage", f"row {k}: fragment {i} broke before any row made it")
            if data["generation"][k] == 0 and int(data["parent"][k]) != NO_PARENT:
                self.fail("/breakage", f"row {k}: an original grain with a parent")
            if not data["char_stress"][k] >= data["strength"][k]:
                self.fail("/breakage", f"row {k}: characteristic stress below its strength")
            if int(data["fmax_partner_kind"][k]) > 3:
                self.fail("/breakage", f"row {k}: partner kind {data['fmax_partner_kind'][k]}")
            made[i] = None
            for child in data["fragments"][k]:
                made.setdefault(int(child), k)
        return data

    def check_snapshot(self, g, where, index):
        info = {}
        for name, kind in SNAPSHOT_ATTRS.items():
            info[name] = self.check_attr(g, where, name, kind)
        if info["index"] is not None and int(info["index"]) != index:
            self.fail(where, f"attribute index {info['index']} != {index}")
        data = {}
        for gname, spec in SNAPSHOT.items():
            if gname not in g:
                self.fail(f"{where}/{gname}", "missing group")
                continue
            sub = g[gname]
            first = next(iter(spec))
            rows = sub[first].shape[0] if first in sub else None
            data[gname] = {
                name: self.check_dataset(sub, f"{where}/{gname}", name, kind, cols, units, rows)
                for name, (kind, cols, units) in spec.items()
            }
        p, c, z = data.get("particles", {}), data.get("contacts", {}), data.get("sizes", {})
        ids = p.get("id")
        if ids is not None:
            if len(np.unique(ids)) != len(ids):
                self.fail(f"{where}/particles/id", "ids are not unique")
            radius = p.get("radius")
            if radius is not None and len(radius) and not np.all(radius > 0):
                self.fail(f"{where}/particles/radius", "non-positive radius")
            parent = p.get("parent")
            gen = p.get("generation")
            if parent is not None and gen is not None and len(parent) == len(gen):
                mismatch = (parent == NO_PARENT) != (gen == 0)
                if np.any(mismatch):
                    self.fail(f"{where}/particles/parent",
                              "parent must be 2^64-1 (none) exactly when generation is 0")
        pair = c.get("pair")
        if pair is not None and ids is not None and pair.size:
            known = set(int(i) for i in ids)
            bad = [int(x) for x in pair.ravel() if x >= 0 and int(x) not in known]
            if bad:
                self.fail(f"{where}/contacts/pair", f"unknown particle ids {bad[:5]}")
            if np.any(pair[:, 0] < 0):
                self.fail(f"{where}/contacts/pair", "a wall id (< 0) in the first column")
        nf = c.get("normal_force")
        if nf is not None and nf.size and np.any(nf < 0):
            self.fail(f"{where}/contacts/normal_force", "negative normal force")
        count, mf = z.get("count"), z.get("mass_fraction")
        # The classes cover all particles; a run with output.particles = false writes zero
        # particle rows but still all the classes.
        if count is not None and ids is not None and count.size and len(ids):
            if int(count.sum()) != len(ids):
                self.fail(f"{where}/sizes/count", f"sums to {int(count.sum())}, N = {len(ids)}")
        if mf is not None and mf.size and abs(float(mf.sum()) - 1.0) > 1e-9:
            self.fail(f"{where}/sizes/mass_fraction", f"sums to {float(mf.sum())}, not 1")
        sizes = {}
        for gname, arrays in data.items():
            first = arrays.get(next(iter(SNAPSHOT[gname])))
            sizes[gname] = None if first is None else len(first)
        return info, sizes

    def check_snapshots(self, f):
        if "snapshots" not in f:
            self.fail("/snapshots", "missing group")
            return {}, None
        g = f["snapshots"]
        result, kinds = {}, set()
        base = os.path.dirname(os.path.abspath(self.path))
        for name in sorted(g.keys()):
            where = f"/snapshots/{name}"
            if not (name.isdigit() and len(name) >= 4):
                self.fail(where, "name is not a zero-padded decimal index")
                continue
            index = int(name)
            link = g.get(name, getlink=True)
            if isinstance(link, h5py.ExternalLink):
                kinds.add("external")
                target = os.path.join(base, link.filename)
                if os.path.isabs(link.filename):
                    self.fail(where, f"external link to an absolute path {link.filename}")
                if not os.path.isfile(target):
                    self.fail(where, f"external file {target} missing")
                    continue
            elif isinstance(link, h5py.HardLink):
                kinds.add("hard")
            else:
                self.fail(where, f"unexpected link type {type(link).__name__}")
                continue
            try:
                snap = g[name]
            except (KeyError, OSError) as e:
                self.fail(where, f"cannot open: {e}")
                continue
            result[index] = self.check_snapshot(snap, where, index)
        if len(kinds) > 1:
            self.fail("/snapshots", "mixes external links and groups")
        consolidated = (kinds == {"hard"}) if kinds else None
        return result, consolidated

    # -- expectations ---------------------------------------------------------------------

    def close(self, where, got, want, rtol):
        if isinstance(want, str) or isinstance(got, str):
            if str(got) != str(want):
                self.fail(where, f"{got!r} != expected {want!r}")
            return
        if isinstance(want, bool):
            if bool(got) != want:
                self.fail(where, f"{got!r} != expected {want!r}")
            return
        if isinstance(want, int) and not isinstance(got, float):
            if int(got) != want:
                self.fail(where, f"{got} != expected {want}")
            return
        g, w = float(got), float(want)
        if math.isnan(w) and math.isnan(g):
            return
        if not (abs(g - w) <= rtol * max(abs(w), abs(g)) or g == w):
            self.fail(where, f"{g!r} != expected {w!r} (rtol {rtol})")

    def check_expect(self, expect, attrs, series, snaps, consolidated):
        rtol = float(expect.get("rtol", 1e-12))
        for key in ("status", "status_message", "stop_reason", "criterion", "name"):
            if key in expect:
                self.close(f"expect {key}", attrs.get(key), expect[key], rtol)
        for key, want in expect.get("attrs", {}).items():
            self.close(f"expect attrs.{key}", attrs.get(key), want, rtol)
        rows = len(series["sigma_v"]) if series.get("sigma_v") is not None else None
        if "series_rows" in expect:
            self.close("expect series_rows", rows, int(expect["series_rows"]), rtol)
        if "final" in expect:
            if not rows:
                self.fail("expect final", "the series is empty")
            else:
                for key, want in expect["final"].items():
                    col = series.get(key)
                    if col is None:
                        self.fail("expect final", f"no series column {key!r}")
                    else:
                        self.close(f"expect final.{key}", col[-1].item(), want, rtol)
        if "snapshots" in expect:
            got = sorted(snaps.keys())
            if got != sorted(int(i) for i in expect["snapshots"]):
                self.fail("expect snapshots", f"{got} != expected {expect['snapshots']}")
        for key, want in expect.get("snapshot_sizes", {}).items():
            index = int(key)
            if index not in snaps:
                self.fail(f"expect snapshot_sizes.{key}", "snapshot missing")
                continue
            sizes = snaps[index][1]
            for group, n in want.items():
                self.close(f"expect snapshot_sizes.{key}.{group}", sizes.get(group), int(n), rtol)
        if "consolidated" in expect and consolidated is not None:
            self.close("expect consolidated", consolidated, bool(expect["consolidated"]), rtol)

    def run(self, expect):
        try:
            f = h5py.File(self.path, "r")
        except OSError as e:
            print(f"check_h5: cannot open {self.path}: {e}", file=sys.stderr)
            return 2, None
        with f:
            attrs = self.check_root(f)
            series = self.check_series(f)
            snaps, consolidated = self.check_snapshots(f)
            breakage = self.check_breakage(f)
            if expect is not None:
                self.check_expect(expect, attrs, series, snaps, consolidated)
                if "breakage_rows" in expect and breakage is not None:
                    got = len(breakage["id"]) if breakage.get("id") is not None else None
                    self.close("expect breakage_rows", got, int(expect["breakage_rows"]), 0)
            rows = len(series["sigma_v"]) if series.get("sigma_v") is not None else 0
            summary = (f"{self.path}: status {attrs.get('status')}, {rows} series rows, "
                       f"{len(snaps)} snapshots"
                       f"{' (consolidated)' if consolidated else ''}")
        return (1 if self.problems else 0), summary


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("file")
    ap.add_argument("--expect-json", help="JSON file (or inline JSON) of expected values")
    ap.add_argument("--quiet", action="store_true", help="print only problems")
    args = ap.parse_args()
    expect = None
    if args.expect_json is not None:
        text = args.expect_json
        if not text.lstrip().startswith("{"):
            with open(text, encoding="utf-8") as fh:
                text = fh.read()
        expect = json.loads(text)
    checker = Checker(args.file)
    code, summary = checker.run(expect)
    if code == 2:
        return 2
    for p in checker.problems:
        print(f"check_h5: {args.file}: {p}", file=sys.stderr)
    if code == 0 and not args.quiet:
        print(f"check_h5: OK {summary}")
    elif code != 0:
        print(f"check_h5: FAILED ({len(checker.problems)} problems) {summary}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main())
