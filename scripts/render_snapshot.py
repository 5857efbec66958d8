#!/usr/bin/env python3
"""Render one snapshot of a dembreak ParaView file as a PNG, with VTK (off screen).

Usage: render_snapshot.py FILE.vtkhdf OUT.png [--step K] [--size 1000x800]

Reads the file with vtkHDFReader (as ParaView does), takes time step K (default: the last),
draws each particle as a sphere of its radius coloured by char_stress / strength (0 to 1,
grains at 1 break), the contact network as lines (the force chains: width fixed, grey level
by normal force), and the platen outlines. The same view in ParaView: docs/paraview.md.
"""

import argparse
import sys

import vtk


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("file")
    ap.add_argument("png")
    ap.add_argument("--step", type=int, default=-1)
    ap.add_argument("--size", default="1000x800")
    a = ap.parse_args()
    w, h = (int(x) for x in a.size.split("x"))

    r = vtk.vtkHDFReader()
    r.SetFileName(a.file)
    r.UpdateInformation()
    n = r.GetNumberOfSteps()
    step = a.step if a.step >= 0 else n - 1
    r.SetStep(step)
    r.Update()
    data = r.GetOutput()
    t = r.GetOutputInformation(0).Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS())[step]

    def of_kind(kinds, cells):
        th = vtk.vtkThreshold()
        th.SetInputData(data)
        th.SetInputArrayToProcess(0, 0, 0, cells, "kind")
        th.SetLowerThreshold(kinds[0])
        th.SetUpperThreshold(kinds[1])
        th.SetThresholdFunction(vtk.vtkThreshold.THRESHOLD_BETWEEN)
        geo = vtk.vtkGeometryFilter()
        geo.SetInputConnection(th.GetOutputPort())
        return geo

    cells = vtk.vtkDataObject.FIELD_ASSOCIATION_CELLS
    particles = of_kind((0, 0), cells)
    particles.Update()
    pdata = particles.GetOutput()
    pdata.GetPointData().SetActiveScalars("radius")

    sphere = vtk.vtkSphereSource()
    sphere.SetRadius(1.0)
    sphere.SetThetaResolution(16)
    sphere.SetPhiResolution(12)
    glyph = vtk.vtkGlyph3DMapper()
    glyph.SetInputData(pdata)
    glyph.SetSourceConnection(sphere.GetOutputPort())
    glyph.SetScaleArray("radius")
    glyph.SetScaleModeToScaleByMagnitude()
    glyph.SetScalarModeToUsePointFieldData()
    glyph.SelectColorArray("stress_ratio")
    glyph.SetScalarRange(0.0, 1.0)
    lut = vtk.vtkLookupTable()
    lut.SetHueRange(0.667, 0.0)
    lut.SetNanColor(0.6, 0.6, 0.6, 1.0)
    lut.Build()
    glyph.SetLookupTable(lut)
    glyph.ScalarVisibilityOn()
    spheres = vtk.vtkActor()
    spheres.SetMapper(glyph)

    walls = of_kind((3, 3), cells)
    wm = vtk.vtkPolyDataMapper()
    wm.SetInputConnection(walls.GetOutputPort())
    wm.ScalarVisibilityOff()
    wa = vtk.vtkActor()
    wa.SetMapper(wm)
    wa.GetProperty().SetRepresentationToWireframe()
    wa.GetProperty().SetColor(0.1, 0.1, 0.1)
    wa.GetProperty().SetLineWidth(2)

    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle("char_stress / strength")
    bar.SetNumberOfLabels(6)
    bar.SetWidth(0.08)
    bar.SetHeight(0.6)
    bar.GetTitleTextProperty().SetColor(0, 0, 0)
    bar.GetLabelTextProperty().SetColor(0, 0, 0)

    label = vtk.vtkTextActor()
    label.SetInput(f"{a.file.split('/')[-1]}  time step {step} (0..{n - 1})  t = {t:.4g} s  "
                   f"N = {pdata.GetNumberOfPoints()}")
    label.GetTextProperty().SetColor(0, 0, 0)
    label.GetTextProperty().SetFontSize(18)
    label.SetPosition(10, 10)

    ren = vtk.vtkRenderer()
    ren.SetBackground(1, 1, 1)
    for x in (spheres, wa):
        ren.AddActor(x)
    ren.AddViewProp(bar)
    ren.AddViewProp(label)
    cam = ren.GetActiveCamera()
    cam.SetViewUp(0, 0, 1)
    cam.SetPosition(1, -2.2, 0.8)
    cam.SetFocalPoint(0, 0, 0)
    ren.ResetCamera()
    cam.Zoom(1.3)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(w, h)
    win.AddRenderer(ren)
    win.Render()
    img = vtk.vtkWindowToImageFilter()
    img.SetInput(win)
    img.Update()
    out = vtk.vtkPNGWriter()
    out.SetFileName(a.png)
    out.SetInputConnection(img.GetOutputPort())
    out.Write()
    print(f"wrote {a.png}: time step {step} (0..{n - 1}), {pdata.GetNumberOfPoints()} particles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
