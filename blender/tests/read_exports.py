"""Reads the groom Blender exported, with the independent clients: usd-core and alembic3d.

usage: read_exports.py FILE.usdc|FILE.abc NAME OUT.npz

Writes every time sample of the points of the curves object named NAME to OUT.npz as arrays `frame_<N>` (float32,
(P, 3), Blender's Z-up axes) and `counts` (points per curve of the first sample). Frames are
time codes for USD and seconds x 24 for Alembic. Run by the Blender tests in a process of its
own, away from bpy's bundled USD and Alembic libraries.
"""

import sys

import numpy as np


def read_usd(path, name):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(path)
    curves = [UsdGeom.BasisCurves(p) for p in stage.Traverse()
              if p.IsA(UsdGeom.BasisCurves) and p.GetName() == name]
    if len(curves) != 1:
        raise SystemExit(f"{path}: expected one BasisCurves prim named {name}, found {len(curves)}")
    points = curves[0].GetPointsAttr()
    counts = np.array(curves[0].GetCurveVertexCountsAttr().Get(), np.int32)
    return counts, {round(t): np.array(points.Get(t), np.float32) for t in points.GetTimeSamples()}


def read_alembic(path, name, fps=24.0):
    from alembic3d import Abc, AbcGeom

    def find(obj):
        if AbcGeom.ICurves.matches(obj.getMetaData()) and obj.getName() == name:
            return [AbcGeom.ICurves(obj, Abc.WrapExistingFlag.kWrapExisting)]
        return [c for i in range(obj.getNumChildren()) for c in find(obj.getChild(i))]

    found = find(Abc.IArchive(path).getTop())
    if len(found) != 1:
        raise SystemExit(f"{path}: expected one Curves object named {name}, found {len(found)}")
    schema = found[0].getSchema()
    sampling = schema.getTimeSampling()
    frames = {}
    counts = None
    for i in range(schema.getNumSamples()):
        time = sampling.getSampleTime(i)
        # By time: a bare int selector would be read as a time in seconds too.
        sample = schema.getValue(Abc.ISampleSelector(time))
        p = np.array([[v[0], v[1], v[2]] for v in sample.getPositions()], np.float32)
        # Alembic is Y up: Blender's (x, y, z) was written as (x, z, -y).
        frames[round(time * fps)] = np.stack([p[:, 0], -p[:, 2], p[:, 1]], axis=1)
        if counts is None:
            counts = np.array(list(sample.getCurvesNumVertices()), np.int32)
    return counts, frames


def main(path, name, out):
    reader = read_usd if path.endswith((".usd", ".usdc", ".usda")) else read_alembic
    counts, frames = reader(path, name)
    np.savez(out, counts=counts, **{f"frame_{f}": p for f, p in frames.items()})


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
