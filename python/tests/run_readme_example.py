"""Runs one of the README's examples (the code block after its marker) on fresh demo inputs.

usage: run_readme_example.py README.md HAIRDEFORM_CLI WORK_DIR [python|blender]

`python` (the default) is the module's example; `blender` is the add-on's, run headless in bpy
(with `blender/` on PYTHONPATH).
"""

import os
import re
import shutil
import subprocess
import sys

import numpy as np

import hairdeform as hd


def check_python(scope):
    # What it wrote is what it cooked: the last frame's file holds cook_into's points.
    written = hd.read("groom_py.0003.bgeo.sc")
    assert np.array_equal(written.positions, scope["points"]), "file and cook_into differ"
    print("README example ran:", ", ".join(sorted(f for f in os.listdir(".") if f.endswith(".sc"))))


def check_blender(scope):
    import bpy
    import hairdeform_blender as hdb

    groom = scope["groom"]
    status = hdb.status(groom)
    assert status["error"] == "" and status["uncaptured_curves"] == 0, status
    # The export holds the groom as deformed on each frame (read back by usd-core, in a
    # process of its own).
    here = os.path.dirname(os.path.abspath(__file__))
    reader = os.path.join(here, "..", "..", "blender", "tests", "read_exports.py")
    subprocess.run([sys.executable, reader, "groom_blender.usdc", "groom", "samples.npz"], check=True)
    samples = np.load("samples.npz")
    assert sorted(k for k in samples.files if k.startswith("frame_")) == ["frame_1", "frame_2", "frame_3"]
    for frame in (1, 2, 3):
        bpy.context.scene.frame_set(frame)
        evaluated = groom.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
        points = np.empty((len(evaluated.points), 3), np.float32)
        evaluated.position_data.foreach_get("vector", points.reshape(-1))
        assert np.array_equal(points, samples[f"frame_{frame}"]), f"frame {frame}"
    print("README Blender example ran:", status["captured_curves"], "curves, 3 time samples")


def main():
    readme, cli, work = sys.argv[1:4]
    which = sys.argv[4] if len(sys.argv) > 4 else "python"
    text = open(readme, encoding="utf-8").read()
    match = re.search(rf"<!-- README {which} example[^\n]*-->\n```python\n(.*?)```", text, re.S)
    if match is None:
        sys.exit(f"{readme}: no {which} example after its marker")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    subprocess.run([cli, "demo", "--curves", "2000", "--frames", "3", "--out",
                    os.path.join(work, "out", "demo")], check=True, capture_output=True)
    os.chdir(work)
    scope = {}
    exec(compile(match.group(1), f"{readme} ({which} example)", "exec"), scope)
    {"python": check_python, "blender": check_blender}[which](scope)


if __name__ == "__main__":
    main()
