"""ctest blender.extension: the packed extension installs into Blender and deforms as the CLI.

usage: check_extension.py EXTENSION.zip HAIRDEFORM_CLI WORK_DIR

Run in bpy with BLENDER_USER_RESOURCES naming an empty folder and nothing of the repository on
PYTHONPATH: Blender's own extension installer unpacks the zip and its hairdeform wheel, enables
the add-on, and the add-on (not the source tree's) deforms the demo's groom from guides loaded
per frame; frame 2 must match `hairdeform deform` within 1e-6 of each curve's length.
"""

import os
import subprocess
import sys

import bpy
import numpy as np


def main(package, cli, work):
    os.makedirs(work, exist_ok=True)
    subprocess.run([cli, "demo", "--curves", "1000", "--frames", "2", "--out", work], check=True,
                   capture_output=True)
    inputs = os.path.join(work, "inputs")
    result = bpy.ops.extensions.package_install_files(filepath=package, repo="user_default",
                                                      enable_on_install=True)
    assert result == {"FINISHED"}, result
    name = "bl_ext.user_default.hairdeform"
    assert name in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
    addon = sys.modules[name]
    import hairdeform as hd

    user = os.environ["BLENDER_USER_RESOURCES"]
    for module in (addon, hd):
        assert os.path.realpath(module.__file__).startswith(os.path.realpath(user)), module.__file__

    bpy.ops.wm.read_factory_settings(use_empty=False)  # keeps the enabled extension
    if name not in bpy.context.preferences.addons:
        bpy.ops.preferences.addon_enable(module=name)
    addon = sys.modules[name]
    scene = bpy.context.scene
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)

    def curves_object(object_name, curves):
        ob = bpy.data.objects.new(object_name, bpy.data.hair_curves.new(object_name))
        addon.bridge.to_blender(ob.data, curves)
        scene.collection.objects.link(ob)
        return ob

    groom = curves_object("groom", hd.read(os.path.join(inputs, "groom.bgeo.sc")))
    guides = curves_object("guides", hd.read(os.path.join(inputs, "guides_rest.bgeo.sc")))

    def load_guides(scene, depsgraph=None):
        f = scene.frame_current
        file = f"guides_anim.{f:04d}.bgeo.sc" if f > 0 else "guides_rest.bgeo.sc"
        guides.data.position_data.foreach_set("vector", hd.read(os.path.join(inputs, file)).positions.reshape(-1))
        guides.data.update_tag()

    bpy.app.handlers.frame_change_pre.append(load_guides)
    groom.hairdeform.guides = guides
    addon.capture(groom, rest_frame=0)
    scene.frame_set(2)
    evaluated = groom.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    got = addon.bridge.curves_positions(evaluated)

    subprocess.run([cli, "deform", "--groom", os.path.join(inputs, "groom.bgeo.sc"), "--guides-rest",
                    os.path.join(inputs, "guides_rest.bgeo.sc"), "--guides-anim",
                    os.path.join(inputs, "guides_anim.$F4.bgeo.sc"), "--frames", "2",
                    "--set", f"fps={scene.render.fps / scene.render.fps_base}",
                    "--out", os.path.join(work, "cli.$F4.bgeo.sc")], check=True, capture_output=True)
    expected = hd.read(os.path.join(work, "cli.0002.bgeo.sc"))
    rest = hd.read(os.path.join(inputs, "groom.bgeo.sc"))
    assert expected.points_num == rest.points_num
    d = np.linalg.norm(got.astype(np.float64) - expected.positions, axis=1)
    seg = np.linalg.norm(np.diff(rest.positions.astype(np.float64), axis=0), axis=1)
    lengths = np.array([seg[a:b - 1].sum() for a, b in zip(rest.offsets[:-1], rest.offsets[1:])])
    worst = float(np.max(np.maximum.reduceat(d, rest.offsets[:-1]) / lengths))
    assert not np.array_equal(got, rest.positions), "the groom did not move"
    assert worst <= 1e-6, f"{worst:.3g} L from the command line"
    print(f"extension {package}: installed, enabled, frame 2 within {worst:.3g} L of the command line")


if __name__ == "__main__":
    main(*sys.argv[1:4])
