"""Writes the demo's guides and skin as one animated USD stage, the cache Blender imports.

usage: make_usd_cache.py DEMO_INPUTS OUT.usda FRAMES

Time code 0 holds the rest guides and skin, time codes 1..FRAMES the animated frames. Z up,
one metre per unit and 24 time codes per second, so Blender imports them untransformed at the
scene's 24 fps. Run by the Blender tests in a process of its own (usd-core and bpy each bring
their own USD libraries).
"""

import sys
from pathlib import Path

from pxr import Usd, UsdGeom, Vt

import hairdeform as hd


def vec3f_array(points):
    return Vt.Vec3fArray.FromNumpy(points)


def main(inputs, out, frames):
    stage = Usd.Stage.CreateNew(str(out))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(24)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(frames)

    rest = hd.read(str(inputs / "guides_rest.bgeo.sc"))
    guides = UsdGeom.BasisCurves.Define(stage, "/guides")
    guides.CreateTypeAttr(UsdGeom.Tokens.linear)
    guides.CreateCurveVertexCountsAttr(Vt.IntArray(list(map(int, rest.offsets[1:] - rest.offsets[:-1]))))
    points = guides.CreatePointsAttr()
    points.Set(vec3f_array(rest.positions), 0)
    for f in range(1, frames + 1):
        points.Set(vec3f_array(hd.read(str(inputs / f"guides_anim.{f:04d}.bgeo.sc")).positions), f)

    skin_rest = hd.read_mesh(str(inputs / "skin_rest.obj"))
    skin = UsdGeom.Mesh.Define(stage, "/skin")
    skin.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    offsets = skin_rest.face_offsets
    skin.CreateFaceVertexCountsAttr(Vt.IntArray(list(map(int, offsets[1:] - offsets[:-1]))))
    skin.CreateFaceVertexIndicesAttr(Vt.IntArray(list(map(int, skin_rest.corner_points))))
    skin_points = skin.CreatePointsAttr()
    skin_points.Set(vec3f_array(skin_rest.positions), 0)
    for f in range(1, frames + 1):
        skin_points.Set(vec3f_array(hd.read_mesh(str(inputs / f"skin_anim.{f:04d}.bgeo.sc")).positions), f)
    stage.GetRootLayer().Save()


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]), int(sys.argv[3]))
