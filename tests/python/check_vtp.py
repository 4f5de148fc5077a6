#!/usr/bin/python3
"""Real-client check of the .vtp / .pvd writer: VTK's own reader (Debian python3-vtk9) loads what
`hairdeform convert` wrote, and every point, line and attribute value agrees with the same data
written as ASCII .geo (read here with Python's json module, independently of hairdeform).

Usage: check_vtp.py HAIRDEFORM DATA_DIR WORK_DIR
"""
import os
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

from checks import check, summary
from geo_json import read_geo


def run(*args):
    result = subprocess.run(args, capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"command failed ({result.returncode}): {' '.join(args)}\n{result.stderr}")
    return result


def read_vtp(path):
    reader = vtk.vtkXMLPolyDataReader()
    reader.SetFileName(path)
    reader.Update()
    check(reader.GetErrorCode() == 0, f"{path}: VTK reader reported error {reader.GetErrorCode()}")
    return reader.GetOutput()


def compare(name, geo_path, vtp_path):
    geo = read_geo(geo_path)
    poly = read_vtp(vtp_path)
    check(poly.GetNumberOfPoints() == geo["points"], f"{name}: point count")
    lines = sum(1 for c in geo["closed"] if not c)
    polys = sum(1 for c in geo["closed"] if c)
    check(poly.GetNumberOfLines() == lines, f"{name}: {poly.GetNumberOfLines()} lines, expected {lines}")
    check(poly.GetNumberOfPolys() == polys, f"{name}: polygon count")
    points = vtk_to_numpy(poly.GetPoints().GetData())
    check(np.array_equal(points, geo["point"]["P"].astype(np.float32)), f"{name}: positions differ")
    # Connectivity and offsets: the open primitives in order as lines, the closed as polygons.
    for kind, cells, want_closed, num in (("line", poly.GetLines(), False, lines), ("polygon", poly.GetPolys(), True, polys)):
        if not num:
            continue
        conn = vtk_to_numpy(cells.GetConnectivityArray())
        offsets = vtk_to_numpy(cells.GetOffsetsArray())
        expected, expected_offsets, at = [], [0], 0
        for count, closed in zip(geo["counts"], geo["closed"]):
            if bool(closed) == want_closed:
                expected += geo["vertex_points"][at:at + count]
                expected_offsets.append(len(expected))
            at += count
        check(np.array_equal(conn, np.array(expected)), f"{name}: {kind} connectivity differs")
        check(np.array_equal(offsets, np.array(expected_offsets)), f"{name}: {kind} offsets differ")
    order = [i for i, c in enumerate(geo["closed"]) if not c] + [i for i, c in enumerate(geo["closed"]) if c]
    for domain, data, element_order in (("point", poly.GetPointData(), list(range(geo["points"]))),
                                        ("prim", poly.GetCellData(), order)):
        for attr, values in geo[domain].items():
            if attr == "P":
                continue
            array = data.GetArray(attr)
            check(array is not None, f"{name}: {domain} array {attr} missing")
            if array is None:
                continue
            got = vtk_to_numpy(array)
            if isinstance(values, list):  # array attribute: padded, with a _count array
                counts = vtk_to_numpy(data.GetArray(attr + "_count"))
                bad = 0
                for row_i, element in enumerate(element_order):
                    row = np.atleast_1d(got[row_i])
                    expect = np.array(values[element], dtype=got.dtype)
                    bad += not (counts[row_i] == len(expect) and np.array_equal(row[:len(expect)], expect))
                check(bad == 0, f"{name}: {domain} array {attr}: {bad} elements differ")
            else:
                expect = values[element_order].astype(got.dtype).reshape(got.shape)
                check(np.array_equal(got, expect), f"{name}: {domain} array {attr} differs")
    return poly


def main():
    hairdeform, data, work = sys.argv[1:4]
    os.makedirs(work, exist_ok=True)
    cases = {
        "curve_branches": os.path.join(data, "houdini/curve_branches.1.bgeo.sc"),
        "splatter": os.path.join(data, "houdini/splatter.15.bgeo.sc"),
        "ratboy": os.path.join(data, "tressfx_ratboy/Ratboy_mohawk.tfx"),
    }
    for name, source in cases.items():
        if not os.path.exists(source):
            raise SystemExit(f"TEST DATA MISSING: {source}")
        geo, vtp = os.path.join(work, name + ".geo"), os.path.join(work, name + ".vtp")
        run(hairdeform, "convert", source, geo)
        run(hairdeform, "convert", source, vtp)
        compare(name, geo, vtp)

    # A frame sequence with its .pvd collection and TimeValue per frame.
    source = cases["ratboy"]
    for frame in (1, 2, 3):
        run(hairdeform, "convert", source, os.path.join(work, f"seq.{frame:04d}.geo"))
    run(hairdeform, "convert", os.path.join(work, "seq.$F4.geo"), os.path.join(work, "seq.$F4.vtp"),
        "--frames", "1-3", "--fps", "25")
    collection = ET.parse(os.path.join(work, "seq.pvd")).getroot()
    check(collection.get("type") == "Collection", "pvd: not a Collection")
    datasets = collection.findall("./Collection/DataSet")
    check(len(datasets) == 3, f"pvd lists {len(datasets)} data sets, expected 3")
    for i, ds in enumerate(datasets):
        poly = read_vtp(os.path.join(work, ds.get("file")))
        time_value = poly.GetFieldData().GetArray("TimeValue").GetValue(0)
        check(abs(float(ds.get("timestep")) - (i + 1) / 25.0) < 1e-12, f"pvd timestep {i}")
        check(abs(time_value - float(ds.get("timestep"))) < 1e-12, f"TimeValue of frame {i + 1}")
        check(poly.GetNumberOfLines() == 2228, f"frame {i + 1}: line count")

    return summary()


if __name__ == "__main__":
    sys.exit(main())
