"""The balance rope's loop coloured by its tension, rendered off-screen with VTK from the
ParaView export of a short run (docs/section_forces.md; the picture there:
docs/figures/loop_tension_vtk.png).

    python examples/render_tension_vtk.py [OUT_DIR] [--t-end 1.0] [--png FILE]

Runs the paper's trip for t_end seconds (Exudyn backend) into OUT_DIR, writes
``exuhoist export OUT_DIR --format vtk``, reads the last output's balance rope back with VTK's
XML reader and renders the lowest 12 m of the loop as a tube coloured by the recovered tension
``axial_force`` (logarithmic colour scale: about 1 N at the bottom, kilonewtons up the
branches). Needs the vtk package (``pip install vtk``, part of exuhoist's test extra); VTK
renders off-screen with EGL or OSMesa, no display.
"""
from __future__ import annotations

import argparse
from pathlib import Path
import xml.etree.ElementTree as ET

import numpy as np


def render(pvd, png, window=12.0, size=(1000, 1000)):
    """Render the last balance-rope output of the .pvd collection ``pvd`` into ``png``."""
    import vtk
    from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    sets = [d.attrib for d in ET.parse(pvd).getroot().findall("./Collection/DataSet")
            if d.attrib["name"] == "balance_rope"]
    last = sets[-1]
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(str(Path(pvd).parent / last["file"]))
    reader.Update()
    rope = reader.GetOutput()
    P = vtk_to_numpy(rope.GetPoints().GetData())
    N = vtk_to_numpy(rope.GetPointData().GetArray("axial_force"))
    keep = np.flatnonzero(P[:, 1] <= P[:, 1].min() + window)
    keep = np.arange(keep.min(), keep.max() + 1)          # one piece of the polyline
    pts = vtk.vtkPoints()
    pts.SetData(numpy_to_vtk(np.ascontiguousarray(P[keep]), deep=True))
    line = vtk.vtkPolyLine()
    line.GetPointIds().SetNumberOfIds(keep.size)
    for k in range(keep.size):
        line.GetPointIds().SetId(k, k)
    cells = vtk.vtkCellArray()
    cells.InsertNextCell(line)
    poly = vtk.vtkPolyData()
    poly.SetPoints(pts)
    poly.SetLines(cells)
    tension = numpy_to_vtk(np.ascontiguousarray(np.maximum(N[keep], 1e-3)), deep=True)
    tension.SetName("tension")
    poly.GetPointData().SetScalars(tension)
    tube = vtk.vtkTubeFilter()
    tube.SetInputData(poly)
    tube.SetRadius(0.05)                                   # drawn thicker than the 40 mm rope
    tube.SetNumberOfSides(24)
    lut = vtk.vtkLookupTable()
    lut.SetScaleToLog10()
    lo, hi = float(tension.GetRange()[0]), float(tension.GetRange()[1])
    lut.SetTableRange(lo, hi)
    lut.SetHueRange(0.667, 0.0)
    lut.Build()
    mapper = vtk.vtkPolyDataMapper()
    mapper.SetInputConnection(tube.GetOutputPort())
    mapper.SetLookupTable(lut)
    mapper.SetScalarRange(lo, hi)
    mapper.UseLookupTableScalarRangeOn()
    actor = vtk.vtkActor()
    actor.SetMapper(mapper)
    bar = vtk.vtkScalarBarActor()
    bar.SetLookupTable(lut)
    bar.SetTitle("tension N [N]")
    bar.SetNumberOfLabels(6)
    bar.SetLabelFormat("%.3g")
    bar.SetPosition(0.84, 0.1)
    bar.SetWidth(0.12)
    bar.SetHeight(0.8)
    bar.UnconstrainedFontSizeOn()
    for prop, fs in ((bar.GetTitleTextProperty(), 18), (bar.GetLabelTextProperty(), 16)):
        prop.SetColor(0.1, 0.1, 0.1)
        prop.SetFontSize(fs)
        prop.ItalicOff()
    text = vtk.vtkTextActor()
    text.SetInput(f"balance-rope loop, t = {float(last['timestep']):.2f} s\n"
                  f"tension from the element equilibrium: {N[keep].min():.2f} N at the "
                  f"bottom\nlowest {window:g} m of the loop (X-Y plane)")
    text.GetTextProperty().SetFontSize(18)
    text.GetTextProperty().SetColor(0.1, 0.1, 0.1)
    text.SetPosition(20, 20)
    ren = vtk.vtkRenderer()
    ren.SetBackground(1.0, 1.0, 1.0)
    ren.AddActor(actor)
    ren.AddViewProp(bar)
    ren.AddViewProp(text)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(*size)
    win.AddRenderer(ren)
    cam = ren.GetActiveCamera()
    centre = P[keep].mean(axis=0)
    cam.SetFocalPoint(*centre)
    cam.SetPosition(centre[0], centre[1], centre[2] + 60.0)
    cam.SetViewUp(0.0, 1.0, 0.0)
    ren.ResetCamera()
    cam.Zoom(0.92)
    win.Render()
    grab = vtk.vtkWindowToImageFilter()
    grab.SetInput(win)
    grab.Update()
    writer = vtk.vtkPNGWriter()
    writer.SetFileName(str(png))
    writer.SetInputConnection(grab.GetOutputPort())
    writer.Write()
    return Path(png)


def main(argv=None):
    import exuhoist
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("out", nargs="?", default="tension-run")
    ap.add_argument("--t-end", type=float, default=1.0)
    ap.add_argument("--png", default="loop_tension_vtk.png")
    a = ap.parse_args(argv)
    out = Path(a.out)
    if not (out / "solution.npz").exists():
        exuhoist.simulate(exuhoist.Scenario.paper(), a.t_end, out_dir=out, progress=True)
    pvd = exuhoist.export(out, fmt="vtk")
    print(f"wrote {pvd} and {render(pvd, a.png)}")


if __name__ == "__main__":
    main()
