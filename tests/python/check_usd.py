#!/usr/bin/env python3
"""Real-client check of the .usda writer and reader with Pixar's USD library (usd-core from PyPI,
in the .venv that scripts/setup.sh makes).

What hairdeform writes: every stage opens, passes all UsdValidation validators and the
ComplianceChecker, has the stage metadata, consistent topology and primvar sizes (the checkers
do not look at those, so this script does), an extent equal to USD's own computation, and
points, velocities, accelerations and time samples equal to the same frames written as ASCII
.geo (read with json, independently of hairdeform). Broken copies must be caught, so the checks
are shown to fail. What USD writes: hairdeform reads a stage made here with the USD API.

Usage: check_usd.py HAIRDEFORM DATA_DIR WORK_DIR
"""
import os
import shutil
import subprocess
import sys

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom, UsdUtils, UsdValidation, Vt

from checks import check, summary
from geo_json import read_geo

FPS = 25.0


def run(*args, expect_ok=True):
    result = subprocess.run(args, capture_output=True, text=True)
    if expect_ok and result.returncode != 0:
        raise SystemExit(f"command failed ({result.returncode}): {' '.join(args)}\n{result.stderr}")
    return result


def validation_problems(path):
    """Errors of every registered validator plus the ComplianceChecker's errors and failures."""
    stage = Usd.Stage.Open(path)
    registry = UsdValidation.ValidationRegistry()
    context = UsdValidation.ValidationContext(registry.GetOrLoadAllValidators())
    problems = [f"{e.GetName()}: {e.GetMessage()}" for e in context.Validate(stage)]
    checker = UsdUtils.ComplianceChecker()
    checker.CheckCompliance(path)
    problems += checker.GetErrors() + checker.GetFailedChecks()
    return problems


def structure_problems(curves, time):
    """What the validators do not check: topology, primvar sizes, extent."""
    problems = []
    counts = np.array(curves.GetCurveVertexCountsAttr().Get(time))
    points = np.array(curves.GetPointsAttr().Get(time))
    if counts.sum() != len(points):
        problems.append(f"curveVertexCounts add up to {counts.sum()}, {len(points)} points")
    if (counts < 2).any():
        problems.append("a linear curve with fewer than 2 vertices")
    sizes = {
        UsdGeom.Tokens.vertex: curves.ComputeVertexDataSize(time),
        UsdGeom.Tokens.varying: curves.ComputeVaryingDataSize(time),
        UsdGeom.Tokens.uniform: curves.ComputeUniformDataSize(time),
        UsdGeom.Tokens.constant: 1,
    }
    primvars = UsdGeom.PrimvarsAPI(curves.GetPrim()).GetPrimvars()
    for pv in primvars:
        value = pv.Get(time)
        if value is None:
            continue
        n = len(value) // max(pv.GetElementSize(), 1)
        if n != sizes.get(pv.GetInterpolation(), -1):
            problems.append(f"{pv.GetName()}: {n} values for {pv.GetInterpolation()} interpolation")
    widths = curves.GetWidthsAttr().Get(time)
    if widths is not None and len(widths) != sizes[curves.GetWidthsInterpolation()]:
        problems.append(f"widths: {len(widths)} values for {curves.GetWidthsInterpolation()}")
    for attr in (curves.GetVelocitiesAttr(), curves.GetAccelerationsAttr()):
        value = attr.Get(time)
        if value is not None and len(value) != len(points):
            problems.append(f"{attr.GetName()}: {len(value)} values, {len(points)} points")
    authored = np.array(curves.GetExtentAttr().Get(time))
    computed = np.array(UsdGeom.Boundable.ComputeExtentFromPlugins(curves, time))
    if authored.shape != (2, 3) or not np.allclose(authored, computed, rtol=1e-6, atol=1e-6):
        problems.append(f"extent {authored.tolist()} differs from USD's {computed.tolist()}")
    return problems


def open_curves(path):
    stage = Usd.Stage.Open(path)
    check(stage is not None, f"{path}: USD cannot open it")
    prim = stage.GetDefaultPrim()
    check(prim.IsValid() and prim.GetName() == "hair", f"{path}: default prim")
    curves = UsdGeom.BasisCurves(stage.GetPrimAtPath("/hair/curves"))
    check(curves.GetPrim().IsValid(), f"{path}: no /hair/curves BasisCurves")
    check(curves.GetTypeAttr().Get() == "linear" and curves.GetWrapAttr().Get() == "nonperiodic",
          f"{path}: curves are not linear non-periodic")
    return stage, curves


def check_stage_metadata(stage, path, fps, start=None, end=None):
    check(UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y, f"{path}: upAxis")
    check(UsdGeom.GetStageMetersPerUnit(stage) == 1.0, f"{path}: metersPerUnit")
    check(stage.GetTimeCodesPerSecond() == fps and stage.GetFramesPerSecond() == fps, f"{path}: time codes per second")
    if start is not None:
        check(stage.GetStartTimeCode() == start and stage.GetEndTimeCode() == end,
              f"{path}: time range {stage.GetStartTimeCode()}-{stage.GetEndTimeCode()}, expected {start}-{end}")


def compare_with_geo(name, curves, time, geo):
    points = np.array(curves.GetPointsAttr().Get(time), dtype=np.float32)
    check(np.array_equal(points, geo["point"]["P"].astype(np.float32)), f"{name}: points differ from the .geo")
    counts = list(curves.GetCurveVertexCountsAttr().Get(time))
    check(counts == geo["counts"], f"{name}: curveVertexCounts differ from the .geo")
    for usd_attr, attr in ((curves.GetVelocitiesAttr(), "v"), (curves.GetAccelerationsAttr(), "accel")):
        if attr in geo["point"]:
            value = usd_attr.Get(time)
            check(value is not None, f"{name}: {usd_attr.GetName()} missing")
            if value is not None:
                check(np.array_equal(np.array(value, dtype=np.float32), geo["point"][attr].astype(np.float32)),
                      f"{name}: {usd_attr.GetName()} differ from the .geo '{attr}'")
    if "width" in geo["point"]:
        check(curves.GetWidthsInterpolation() == UsdGeom.Tokens.vertex, f"{name}: widths interpolation")
        check(np.array_equal(np.array(curves.GetWidthsAttr().Get(time), dtype=np.float32),
                             geo["point"]["width"].astype(np.float32).ravel()), f"{name}: widths differ")
    if "Cd" in geo["point"]:
        cd = UsdGeom.PrimvarsAPI(curves.GetPrim()).GetPrimvar("displayColor")
        check(np.array_equal(np.array(cd.Get(time), dtype=np.float32), geo["point"]["Cd"].astype(np.float32)),
              f"{name}: displayColor differs from Cd")
    if "id" in geo["prim"]:
        ids = UsdGeom.PrimvarsAPI(curves.GetPrim()).GetPrimvar("id")
        check(ids.GetInterpolation() == UsdGeom.Tokens.uniform, f"{name}: id interpolation")
        check(np.array_equal(np.array(ids.Get(time)), geo["prim"]["id"].ravel().astype(int)), f"{name}: id differs")


def check_written(work, hairdeform, data):
    # A static layer from a Houdini fixture with colours, normals and vectors.
    source = os.path.join(data, "houdini/curve_branches.1.bgeo.sc")
    if not os.path.exists(source):
        raise SystemExit(f"TEST DATA MISSING: {source}")
    geo_path, usd_path = os.path.join(work, "branches.geo"), os.path.join(work, "branches.usda")
    run(hairdeform, "convert", source, geo_path)
    run(hairdeform, "convert", source, usd_path, "--fps", str(FPS))
    problems = validation_problems(usd_path)
    check(not problems, f"branches.usda: validation: {problems}")
    stage, curves = open_curves(usd_path)
    check_stage_metadata(stage, usd_path, FPS)
    check(not stage.HasAuthoredTimeCodeRange(), "a static layer has no time range")
    t = Usd.TimeCode.Default()
    check(not structure_problems(curves, t), f"branches.usda: {structure_problems(curves, t)}")
    compare_with_geo("branches.usda", curves, t, read_geo(geo_path))

    # A deformed sequence (the demo scene, small): one time-sampled layer and per-frame files.
    demo = os.path.join(work, "demo")
    run(hairdeform, "demo", "--curves", "1500", "--frames", "3", "--out", demo)
    inputs = os.path.join(demo, "inputs")
    run(hairdeform, "deform", "--groom", os.path.join(inputs, "groom.bgeo.sc"),
        "--guides-rest", os.path.join(inputs, "guides_rest.bgeo.sc"),
        "--guides-anim", os.path.join(inputs, "guides_anim.$F4.bgeo.sc"), "--frames", "1-3",
        "--set", f"fps={FPS}",
        "--out", os.path.join(work, "seq.usda"), "--out", os.path.join(work, "frame.$F4.usda"),
        "--out", os.path.join(work, "frame.$F4.geo"))
    seq = os.path.join(work, "seq.usda")
    problems = validation_problems(seq)
    check(not problems, f"seq.usda: validation: {problems}")
    stage, curves = open_curves(seq)
    check_stage_metadata(stage, seq, FPS, 1, 3)
    check(curves.GetPointsAttr().GetTimeSamples() == [1.0, 2.0, 3.0], "seq.usda: points time samples")
    check(curves.GetVelocitiesAttr().GetTimeSamples() == [1.0, 2.0, 3.0], "seq.usda: velocities time samples")
    check(curves.GetAccelerationsAttr().GetTimeSamples() == [1.0, 2.0, 3.0], "seq.usda: accelerations time samples")
    check(curves.GetCurveVertexCountsAttr().GetNumTimeSamples() == 0, "seq.usda: topology is not time-sampled")
    for frame in (1, 2, 3):
        t = Usd.TimeCode(frame)
        geo = read_geo(os.path.join(work, f"frame.{frame:04d}.geo"))
        check(not structure_problems(curves, t), f"seq.usda @{frame}: {structure_problems(curves, t)}")
        compare_with_geo(f"seq.usda @{frame}", curves, t, geo)
        one = os.path.join(work, f"frame.{frame:04d}.usda")
        check(not validation_problems(one), f"{one}: validation")
        one_stage, one_curves = open_curves(one)
        check_stage_metadata(one_stage, one, FPS, frame, frame)
        check(one_curves.GetPointsAttr().GetTimeSamples() == [float(frame)], f"{one}: one time sample at its frame")
        compare_with_geo(one, one_curves, Usd.TimeCode(frame), geo)
    # Velocities are in units per second: the motion-blur positions USD computes from them.
    t, later = Usd.TimeCode(2), 2.25
    moved = curves.ComputePointsAtTime(Usd.TimeCode(later), t)
    geo = read_geo(os.path.join(work, "frame.0002.geo"))
    dt = (later - 2) / FPS
    expect = geo["point"]["P"] + geo["point"]["v"] * dt + 0.5 * geo["point"]["accel"] * dt * dt
    check(np.allclose(np.array(moved), expect, atol=1e-4), "ComputePointsAtTime from velocities/accelerations")

    # The checks must catch broken layers: drop the stage metadata, break the counts.
    text = open(seq).read()
    broken = os.path.join(work, "broken_metadata.usda")
    with open(broken, "w") as f:
        f.write(text.replace("    metersPerUnit = 1\n", "").replace('    upAxis = "Y"\n', ""))
    check(validation_problems(broken), "validators flag a layer without upAxis/metersPerUnit")
    broken = os.path.join(work, "broken_counts.usda")
    with open(broken, "w") as f:
        f.write(text.replace("int[] curveVertexCounts = [", "int[] curveVertexCounts = [1000, ", 1))
    _, broken_curves = open_curves(broken)
    check(structure_problems(broken_curves, Usd.TimeCode(1)), "the structure check flags wrong vertex counts")


def check_read(work, hairdeform):
    """A layer written by the USD library itself, read by hairdeform."""
    path = os.path.join(work, "from_usd.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    stage.SetTimeCodesPerSecond(24)
    curves = UsdGeom.BasisCurves.Define(stage, "/groom/strands")
    stage.SetDefaultPrim(stage.GetPrimAtPath("/groom"))
    curves.CreateTypeAttr("linear")
    curves.CreateCurveVertexCountsAttr(Vt.IntArray([3, 2]))
    frames = {
        1: [(0, 0, 0), (0, 1, 0), (0, 2, 0), (1, 0, 0), (1, 1.5, 0)],
        3: [(0, 0, 2), (0, 1, 2), (0, 2, 2), (1, 0, 2), (1, 1.5, 2)],
    }
    for t, pts in frames.items():
        curves.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in pts]), Usd.TimeCode(t))
    curves.CreateWidthsAttr(Vt.FloatArray([0.1, 0.2]))
    curves.SetWidthsInterpolation(UsdGeom.Tokens.uniform)
    api = UsdGeom.PrimvarsAPI(curves.GetPrim())
    color = api.CreatePrimvar("displayColor", Sdf.ValueTypeNames.Color3fArray, UsdGeom.Tokens.uniform)
    color.Set(Vt.Vec3fArray([Gf.Vec3f(1, 0, 0), Gf.Vec3f(0, 0, 1)]))
    clump = api.CreatePrimvar("clump", Sdf.ValueTypeNames.IntArray, UsdGeom.Tokens.uniform)
    clump.Set(Vt.IntArray([7, 9]))
    clump.SetIndices(Vt.IntArray([1, 0]))  # indexed: curve 0 -> 9, curve 1 -> 7
    stage.GetRootLayer().Save()

    for time, z in ((None, 0.0), ("1", 0.0), ("2", 1.0), ("3", 2.0)):
        out = os.path.join(work, f"from_usd.{time or 'static'}.geo")
        if time is None:
            run(hairdeform, "convert", path, out)
        else:
            run(hairdeform, "convert", path, os.path.join(work, "from_usd.$F.geo"), "--frames", time)
        geo = read_geo(out)
        label = f"hairdeform reads the USD-written layer at {time or 'default time'}"
        check(geo["counts"] == [3, 2], f"{label}: counts")
        expect = np.array(frames[1], dtype=float) + np.array([0, 0, z])
        check(np.allclose(geo["point"]["P"], expect), f"{label}: points (interpolated between samples)")
        check(np.allclose(geo["prim"]["width"].ravel(), [0.1, 0.2]), f"{label}: uniform widths")
        check(np.allclose(geo["prim"]["Cd"], [[1, 0, 0], [0, 0, 1]]), f"{label}: displayColor -> Cd")
        check(np.array_equal(geo["prim"]["clump"].ravel(), [9, 7]), f"{label}: indexed primvar expanded")

    # A cubic layer is read as its control points, with a warning; a transform is refused.
    curves.CreateTypeAttr("cubic")
    UsdGeom.Xformable(stage.GetPrimAtPath("/groom")).AddTranslateOp().Set(Gf.Vec3d(1, 0, 0))
    stage.GetRootLayer().Save()
    result = run(hairdeform, "convert", path, os.path.join(work, "refused.geo"), expect_ok=False)
    check(result.returncode == 1 and "transform" in result.stderr and "</groom>" in result.stderr,
          f"a transformed prim is refused naming it: {result.stderr.strip()}")
    check(not os.path.exists(os.path.join(work, "refused.geo")), "nothing written for a refused layer")


def main():
    hairdeform, data, work = sys.argv[1:4]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    check_written(work, hairdeform, data)
    check_read(work, hairdeform)
    return summary()


if __name__ == "__main__":
    sys.exit(main())
