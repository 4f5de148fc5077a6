"""The Python module's per-frame cost on the benchmark scene (deform_bench's 150,000 x 32 groom,
1,000 guides, K = 4, swing_slide), for reading against the C++ `cook_frame` (BM_CookFrame).

usage: python_bench.py SCENE_DIR   (the files HAIR_BENCH_WRITE_SCENE makes); prints JSON:
  cook_ms       Deformer.cook(guides_anim): the node's frame, output 1 as a view
  cook_into_ms  Deformer.cook_into(points, out=...): the DCC path into a caller's float32 array
Each is the median of 5 rounds of the mean of several frames.
"""

import json
import sys

import numpy as np

import hairdeform as hd
from timing import median_ms


def main(scene):
    groom = hd.read(f"{scene}/groom.bgeo.sc")
    guides_rest = hd.read(f"{scene}/guides_rest.bgeo.sc")
    anim = hd.read(f"{scene}/guides_anim.bgeo.sc")
    deformer = hd.Deformer(groom, guides_rest, mode="swing_slide", max_guides=4)
    cook_ms = median_ms(lambda: deformer.cook(anim))
    out = np.empty((groom.points_num, 3), np.float32)
    motion = {k: anim.point[k] for k in ("v", "accel") if k in anim.point}
    kwargs = {"guide_v": motion.get("v"), "guide_accel": motion.get("accel")}
    cook_into_ms = median_ms(lambda: deformer.cook_into(anim.positions, out, **kwargs))
    print(json.dumps({"curves": groom.curves_num, "points": groom.points_num,
                      "cook_ms": cook_ms, "cook_into_ms": cook_into_ms}))


if __name__ == "__main__":
    main(sys.argv[1])
