#!/usr/bin/env python3
"""Check a dembreak ParaView file (<name>.vtkhdf) with VTK's own reader against its HDF5 file.

Usage: check_vtkhdf.py FILE.h5 [FILE.vtkhdf]

Opens the VTKHDF file with vtkHDFReader (the reader ParaView uses) and checks, for every time
step: that there is one step per snapshot of FILE.h5 (h5py), that the step's time is the
snapshot's simulated time, that the first N points are the N particles of the snapshot
(positions bit for bit) and that the point arrays radius, velocity, char_stress, strength,
generation, coordination, id and the stress tensor equal the snapshot's, that
stress_ratio = char_stress / strength, and that the contacts are lines with the snapshot's
normal forces. Prints one line per step; exits 0 when all match, 1 otherwise.
"""

import sys

import h5py
import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy


def main():
    if len(sys.argv) not in (2, 3):
        print(__doc__)
        return 2
    h5 = sys.argv[1]
    path = sys.argv[2] if len(sys.argv) == 3 else h5[: -len(".h5")] + ".vtkhdf"
    problems = []
    with h5py.File(h5, "r") as f:
        snaps = [f["snapshots"][k] for k in sorted(f["snapshots"].keys())]
        want = []
        for s in snaps:
            p, c = s["particles"], s["contacts"]
            want.append({k: p[k][:] for k in p.keys()} | {
                "time": s.attrs["time"],
                "normal_force": c["normal_force"][:],
                "n_contacts": c["pair"].shape[0],
            })
    r = vtk.vtkHDFReader()
    if not r.CanReadFile(path):
        print(f"{path}: vtkHDFReader cannot read it")
        return 1
    r.SetFileName(path)
    r.UpdateInformation()
    n_steps = r.GetNumberOfSteps()
    print(f"{path}: VTK {vtk.vtkVersion.GetVTKVersion()}, {n_steps} time steps, "
          f"{len(want)} snapshots in {h5}")
    if n_steps != len(want):
        problems.append(f"{n_steps} time steps for {len(want)} snapshots")
    times = r.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())
    if times is None:  # a single time step is not announced as a time series
        with h5py.File(path, "r") as v:
            times = list(v["VTKHDF/Steps/Values"][:])
    for k, w in enumerate(want[:n_steps]):
        r.SetStep(k)
        r.Update()
        out = r.GetOutput()
        n = len(w["radius"])
        pts = vtk_to_numpy(out.GetPoints().GetData()) if out.GetNumberOfPoints() else np.zeros((0, 3))
        pd = out.GetPointData()
        arr = lambda name: vtk_to_numpy(pd.GetArray(name))
        kind = arr("kind")
        lines = out.GetLines().GetNumberOfCells()
        verts = out.GetVerts().GetNumberOfCells()
        nf = vtk_to_numpy(out.GetCellData().GetArray("normal_force"))
        ratio_max = np.nanmax(arr("stress_ratio")[:n]) if n else float("nan")
        print(f"  step {k}: t = {times[k]:.6e} s, {out.GetNumberOfPoints()} points "
              f"({int((kind == 0).sum())} particles), {verts} vertices, {lines} lines, "
              f"max char_stress/strength {ratio_max:.3f}")
        bad = lambda what: problems.append(f"step {k}: {what}")
        if times[k] != w["time"]:
            bad(f"time {times[k]} != snapshot time {w['time']}")
        if int((kind == 0).sum()) != n or verts != n:
            bad(f"{int((kind == 0).sum())} particle points, {verts} vertices for {n} particles")
            continue
        if not np.array_equal(pts[:n], w["position"]):
            bad("positions differ")
        for name in ("radius", "velocity", "char_stress", "strength", "generation",
                     "coordination", "id"):
            a = arr(name)[:n]
            if not np.array_equal(a, w[name].reshape(a.shape)):
                bad(f"{name} differs")
        s6 = w["stress"]
        full = arr("stress")[:n].reshape(n, 3, 3)
        for (i, j), c in zip([(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)], range(6)):
            if not (np.array_equal(full[:, i, j], s6[:, c]) and np.array_equal(full[:, j, i], s6[:, c])):
                bad(f"stress[{i}{j}] differs")
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = w["char_stress"] / w["strength"]
        if not np.array_equal(arr("stress_ratio")[:n], ratio, equal_nan=True):
            bad("stress_ratio != char_stress / strength")
        if lines != w["n_contacts"]:
            bad(f"{lines} lines for {w['n_contacts']} contacts")
        elif not np.array_equal(nf[verts:verts + lines], w["normal_force"]):
            bad("normal_force of the lines differs")
    for p in problems:
        print("PROBLEM:", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
