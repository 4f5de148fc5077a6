#!/usr/bin/env python3
"""Real-client check of `hairdeform deform --render`: the OpenEXR package from PyPI decodes the
previews, and the motion vectors of curves moving at a known velocity match the velocity
projected with the camera the header records. Run under xvfb-run (VTK renders through X).

The scene is made here with usd-core: three straight guides and nine curves between them, all in
the plane z = 0, translating at a constant V (with `velocities`), deformed in translate mode so
the curves' v is V exactly.

Usage: check_exr.py HAIRDEFORM WORK_DIR
"""
import os
import shutil
import subprocess
import sys

import numpy as np
import OpenEXR
from pxr import Gf, Usd, UsdGeom, Vt

from checks import check, summary

FPS = 24.0
V = np.array([2.4, 0.6, 0.0])  # units per second: (0.1, 0.025, 0) per frame
W, H = 320, 240


def write_curves(path, roots, frames=None):
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    curves = UsdGeom.BasisCurves.Define(stage, "/c")
    curves.CreateTypeAttr("linear")
    curves.CreateCurveVertexCountsAttr(Vt.IntArray([5] * len(roots)))
    rest = [(x, 0.5 * j, 0.0) for x in roots for j in range(5)]
    if frames is None:
        curves.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*p) for p in rest]))
    else:
        for f in frames:
            shift = V * (f - 1) / FPS
            curves.GetPointsAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*(np.array(p) + shift)) for p in rest]), Usd.TimeCode(f))
            curves.GetVelocitiesAttr().Set(Vt.Vec3fArray([Gf.Vec3f(*V)] * len(rest)), Usd.TimeCode(f))
    stage.GetRootLayer().Save()


def project(m, p):
    """OpenEXR's worldToNDC acts on row vectors; returns pixels with y up."""
    h = np.append(p, 1.0) @ m
    ndc = h[:3] / h[3]
    return np.array([(ndc[0] + 1) * 0.5 * W, (ndc[1] + 1) * 0.5 * H])


def main():
    hairdeform, work = sys.argv[1:3]
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    guides = os.path.join(work, "guides.usda")
    anim = os.path.join(work, "anim.usda")
    groom = os.path.join(work, "groom.usda")
    write_curves(guides, [-1.0, 0.0, 1.0])
    write_curves(anim, [-1.0, 0.0, 1.0], frames=[1, 2])
    write_curves(groom, [-0.9 + 0.2 * i for i in range(10)])
    exr = os.path.join(work, "preview.$F4.exr")
    result = subprocess.run([hairdeform, "deform", "--groom", groom, "--guides-rest", guides, "--guides-anim", anim,
                             "--frames", "1-2", "--set", "mode=translate", "--set", f"fps={FPS}",
                             "--out", os.path.join(work, "out.$F4.bgeo.sc"), "--render", exr,
                             "--camera", "0,1,10,0,1,0,30", "--size", f"{W}x{H}"], capture_output=True, text=True)
    if result.returncode != 0:
        raise SystemExit(f"hairdeform deform --render failed: {result.stderr}")

    centroids = []
    for frame in (1, 2):
        path = os.path.join(work, f"preview.{frame:04d}.exr")
        f = OpenEXR.File(path)
        header = f.header()
        channels = f.channels()
        for name in ("RGBA", "Z", "forward.u", "forward.v", "backward.u", "backward.v"):
            check(name in channels, f"{path}: channel {name}")
        check(header["hairdeform:frame"] == frame, f"{path}: frame attribute")
        check(abs(float(header["framesPerSecond"]) - FPS) < 1e-9, f"{path}: framesPerSecond")
        m = np.array(header["worldToNDC"], dtype=float)
        alpha = channels["RGBA"].pixels[..., 3].astype(float)
        covered = alpha > 0
        check(covered.sum() > 500, f"{path}: {covered.sum()} covered pixels")
        check(channels["RGBA"].pixels.dtype == np.float16, "RGBA are half floats")
        z = channels["Z"].pixels
        check(np.isinf(z[~covered]).all(), f"{path}: background Z is +inf")
        check(np.allclose(z[covered], 10.0, atol=2e-3), f"{path}: Z of the curves {np.unique(z[covered])[:5]}, expected 10")
        p = np.array([0.0, 1.0, 0.0]) + V * (frame - 1) / FPS
        expected = project(m, p + V / FPS) - project(m, p)
        fu, fv = channels["forward.u"].pixels[covered], channels["forward.v"].pixels[covered]
        bu, bv = channels["backward.u"].pixels[covered], channels["backward.v"].pixels[covered]
        check(np.abs(fu - expected[0]).max() < 1e-3 and np.abs(fv - expected[1]).max() < 1e-3,
              f"{path}: forward vectors {np.median(fu):.5f},{np.median(fv):.5f}, expected {expected}")
        check(np.abs(bu + expected[0]).max() < 1e-3 and np.abs(bv + expected[1]).max() < 1e-3,
              f"{path}: backward vectors are the reverse (no acceleration)")
        check(np.abs(channels["forward.u"].pixels[~covered]).max() == 0, f"{path}: no vectors off the curves")
        rows, cols = np.nonzero(covered)
        centroids.append(np.array([cols.mean(), (H - 1) - rows.mean()]))  # y up, like the vectors
        first_expected = expected if frame == 1 else first_expected
    moved = centroids[1] - centroids[0]
    check(np.abs(moved - first_expected).max() < 0.5,
          f"the curves moved {moved} pixels between the frames; frame 1's forward vectors said {first_expected}")

    # Without an X display the option fails clearly and writes nothing.
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    none = os.path.join(work, "none.$F4.exr")
    result = subprocess.run([hairdeform, "deform", "--groom", groom, "--guides-rest", guides, "--guides-anim", anim,
                             "--frames", "1-2", "--out", os.path.join(work, "x.$F4.bgeo.sc"), "--render", none],
                            capture_output=True, text=True, env=env)
    check(result.returncode == 1 and "X display" in result.stderr, f"no display: {result.stderr.strip()}")
    check(not os.path.exists(os.path.join(work, "none.0001.exr")), "no display: nothing written")
    return summary()


if __name__ == "__main__":
    sys.exit(main())
