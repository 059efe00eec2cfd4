#!/usr/bin/env python3
"""Reads mercury's ParaView files with the real VTK reader and checks them.

Usage: python3 read_vtk.py CHECKS.json   (written by crates/mercury-io/tests/vtk.rs)
       python3 read_vtk.py --probe       (prints the VTK version; exit 1 without vtk)
       pvpython read_vtk.py --paraview CHECKS.json
                                         (also opens every .pvd with ParaView's PVDReader)

CHECKS.json holds {"vtu": [...], "pvd": [...]}. A vtu check names the file and the expected
point and cell counts, cell types, point coordinates, arrays in file order ([[name, {"components": c,
"values": [...]}], ...]) and time; a pvd check names the collection and the expected times and
files. Every number must read back exactly (both the ASCII and the binary encoding are
exact). Prints one line per file; exits 1 with a message on the first mismatch.
"""

import json
import os
import sys
import xml.etree.ElementTree as ET


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


def read_vtu(vtk, path):
    """Reads one .vtu with vtkXMLUnstructuredGridReader; fails on any VTK error or warning."""
    reader = vtk.vtkXMLUnstructuredGridReader()
    messages = []

    def on_message(obj, event):
        messages.append(event)

    reader.AddObserver("ErrorEvent", on_message)
    reader.AddObserver("WarningEvent", on_message)
    if not reader.CanReadFile(path):
        fail(f"{path}: vtkXMLUnstructuredGridReader cannot read it")
    reader.SetFileName(path)
    reader.Update()
    if reader.GetErrorCode() != 0 or messages:
        fail(f"{path}: VTK reported {messages or reader.GetErrorCode()}")
    return reader.GetOutput()


def array_values(arr):
    """All values of a vtkDataArray, flattened tuple by tuple."""
    c = arr.GetNumberOfComponents()
    return [arr.GetComponent(i, k) for i in range(arr.GetNumberOfTuples()) for k in range(c)]


def check_array(path, where, arr, name, spec):
    if arr is None:
        fail(f"{path}: {where} array '{name}' missing")
    if arr.GetNumberOfComponents() != spec["components"]:
        fail(f"{path}: '{name}' has {arr.GetNumberOfComponents()} components, expected {spec['components']}")
    got = array_values(arr)
    want = spec["values"]
    if len(got) != len(want):
        fail(f"{path}: '{name}' has {len(got)} values, expected {len(want)}")
    for k, (g, w) in enumerate(zip(got, want)):
        if g != w:
            fail(f"{path}: '{name}' value {k} is {g!r}, expected {w!r}")


def check_vtu(vtk, c):
    path = c["path"]
    grid = read_vtu(vtk, path)
    if grid.GetNumberOfPoints() != c["points"]:
        fail(f"{path}: {grid.GetNumberOfPoints()} points, expected {c['points']}")
    if grid.GetNumberOfCells() != c["cells"]:
        fail(f"{path}: {grid.GetNumberOfCells()} cells, expected {c['cells']}")
    types = [grid.GetCellType(i) for i in range(grid.GetNumberOfCells())]
    if types != c["cell_types"]:
        fail(f"{path}: cell types {types}, expected {c['cell_types']}")
    for i, ids in enumerate(c.get("cell_points", [])):
        cell = grid.GetCell(i)
        got = [cell.GetPointId(k) for k in range(cell.GetNumberOfPoints())]
        if got != ids:
            fail(f"{path}: cell {i} has points {got}, expected {ids}")
    if c["points"] > 0:
        pts = array_values(grid.GetPoints().GetData())
        want = [x for p in c["coordinates"] for x in p]
        if pts != want:
            fail(f"{path}: point coordinates {pts[:6]}..., expected {want[:6]}...")
    pd, cd = grid.GetPointData(), grid.GetCellData()
    for where, data in (("point", pd), ("cell", cd)):
        expected = c[where + "_arrays"]  # [[name, spec], ...] in file order
        names = [data.GetArrayName(i) for i in range(data.GetNumberOfArrays())]
        if names != [name for name, _ in expected]:
            fail(f"{path}: {where} arrays {names}, expected {[name for name, _ in expected]}")
        for name, spec in expected:
            check_array(path, where, data.GetArray(name), name, spec)
    scalars = pd.GetScalars() if c["point_arrays"] else cd.GetScalars()
    if c["scalars"] and (scalars is None or scalars.GetName() != c["scalars"]):
        fail(f"{path}: active scalars are not '{c['scalars']}'")
    t = grid.GetFieldData().GetArray("TimeValue")
    if t is None or t.GetValue(0) != c["time"]:
        fail(f"{path}: TimeValue {None if t is None else t.GetValue(0)}, expected {c['time']}")
    print(f"ok {os.path.basename(path)}: {c['points']} points, {c['cells']} cells, t = {c['time']}")


def check_pvd(vtk, c):
    """Parses the collection as ParaView does (an XML list of DataSet elements) and reads every
    file it lists with VTK; the TimeValue of each file must equal its timestep."""
    path = c["path"]
    root = ET.parse(path).getroot()
    if root.tag != "VTKFile" or root.get("type") != "Collection":
        fail(f"{path}: not a VTKFile of type Collection")
    sets = root.findall("./Collection/DataSet")
    times = [float(d.get("timestep")) for d in sets]
    files = [d.get("file") for d in sets]
    if times != c["times"]:
        fail(f"{path}: timesteps {times}, expected {c['times']}")
    if files != c["files"]:
        fail(f"{path}: files {files}, expected {c['files']}")
    for t, f in zip(times, files):
        grid = read_vtu(vtk, os.path.join(os.path.dirname(path), f))
        tv = grid.GetFieldData().GetArray("TimeValue").GetValue(0)
        if tv != t:
            fail(f"{path}: {f} has TimeValue {tv}, listed at {t}")
    print(f"ok {os.path.basename(path)}: {len(sets)} data sets, t = {times[0] if times else '-'}..{times[-1] if times else '-'}")


def check_pvd_paraview(c):
    """Opens the collection with ParaView's own PVD reader and visits every time step."""
    from paraview import servermanager
    from paraview.simple import PVDReader, UpdatePipeline

    path = c["path"]
    reader = PVDReader(FileName=path)
    tv = reader.TimestepValues
    times = list(tv) if hasattr(tv, "__len__") else [tv]
    if [float(t) for t in times] != c["times"]:
        fail(f"{path}: ParaView sees timesteps {times}, expected {c['times']}")
    for t, n in zip(c["times"], c["points"]):
        UpdatePipeline(time=t, proxy=reader)
        data = servermanager.Fetch(reader)
        if data.GetNumberOfPoints() != n:
            fail(f"{path}: ParaView reads {data.GetNumberOfPoints()} points at t = {t}, expected {n}")
    print(f"ok (ParaView PVDReader) {os.path.basename(path)}: {len(times)} time steps")


def main():
    args = sys.argv[1:]
    if args == ["--probe"]:
        import vtk

        print(vtk.vtkVersion.GetVTKVersion())
        return
    paraview = args and args[0] == "--paraview"
    if paraview:
        args = args[1:]
    with open(args[0]) as f:
        checks = json.load(f)
    if paraview:
        for c in checks["pvd"]:
            check_pvd_paraview(c)
        return
    import vtk

    for c in checks["vtu"]:
        check_vtu(vtk, c)
    for c in checks["pvd"]:
        check_pvd(vtk, c)
    print(f"all {len(checks['vtu'])} vtu and {len(checks['pvd'])} pvd checks passed (VTK {vtk.vtkVersion.GetVTKVersion()})")


if __name__ == "__main__":
    main()
