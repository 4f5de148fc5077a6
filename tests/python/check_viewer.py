#!/usr/bin/python3
"""Offscreen checks of hairdeform-view on a small demo scene, under Xvfb: the selected curve's
captured guides appear as blue (rest) and red (deformed) pixels inside the screen boxes the
viewer reports; another selection moves them; the extrapolated-guides mode draws extensions in
their own colours; a wrong id is a clear error.

Usage: check_viewer.py HAIRDEFORM HAIRDEFORM_VIEW WORK_DIR
"""
import os
import json
import shutil
import subprocess
import sys

import numpy as np
import vtk
from vtk.util.numpy_support import vtk_to_numpy

REST = (38, 89, 255)
ANIM = (255, 38, 25)
REST_EXT = (140, 204, 255)
ANIM_EXT = (255, 178, 51)
from checks import check, summary


def xvfb(*args):
    return subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x1024x24", *args],
                          capture_output=True, text=True, timeout=300)


def read_png(path):
    r = vtk.vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    pixels = vtk_to_numpy(img.GetPointData().GetScalars()).reshape(h, w, -1)[:, :, :3]
    return pixels[::-1]  # VTK images start at the bottom row


def mask(pixels, rgb, tolerance=24):
    return np.all(np.abs(pixels.astype(int) - np.array(rgb)) <= tolerance, axis=2)


def inside(m, box, margin=4):
    x0, y0, x1, y1 = box
    return m[max(0, y0 - margin):y1 + margin + 1, max(0, x0 - margin):x1 + margin + 1].sum()


def shot(view, demo, out, *extra):
    r = xvfb(view, demo, "--frame", "3", "--size", "960x720", "--screenshot", out, "--boxes", *extra)
    if r.returncode != 0:
        raise SystemExit(f"viewer failed: {r.stderr}")
    boxes = json.loads(r.stdout.strip().splitlines()[-1])
    return read_png(out), boxes


def main():
    hairdeform, view, work = sys.argv[1:4]
    if shutil.which("xvfb-run") is None:
        raise SystemExit("xvfb-run is missing (scripts/setup.sh installs xvfb)")
    shutil.rmtree(work, ignore_errors=True)
    demo = os.path.join(work, "demo")
    r = subprocess.run([hairdeform, "demo", "--out", demo, "--curves", "2000", "--frames", "3"],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(r.stderr)

    pixels, boxes = shot(view, demo, os.path.join(work, "a.png"), "--select", "17")
    blue, red = mask(pixels, REST), mask(pixels, ANIM)
    check(boxes["guide_rest"] is not None and boxes["guide_anim"] is not None, "selection boxes reported")
    check(inside(blue, boxes["guide_rest"]) > 40, f"blue rest-guide pixels in their box: {inside(blue, boxes['guide_rest'])}")
    check(inside(red, boxes["guide_anim"]) > 40, f"red deformed-guide pixels in their box: {inside(red, boxes['guide_anim'])}")
    check(blue.sum() - inside(blue, boxes["guide_rest"]) < 0.05 * blue.sum() + 5, "blue pixels outside the rest box")
    check(red.sum() - inside(red, boxes["guide_anim"]) < 0.05 * red.sum() + 5, "red pixels outside the deformed box")

    pixels_b, boxes_b = shot(view, demo, os.path.join(work, "b.png"), "--select", "1500")
    check(boxes_b["guide_rest"] != boxes["guide_rest"], "another selection has other boxes")
    changed = np.logical_xor(mask(pixels_b, REST), blue).sum()
    check(changed > 40, f"another selection changes the blue pixels ({changed} changed)")

    none_pixels, none_boxes = shot(view, demo, os.path.join(work, "none.png"))
    check(mask(none_pixels, REST).sum() < 5 and mask(none_pixels, ANIM).sum() < 5,
          "without a selection there are no selection colours")
    check(none_boxes["guide_rest"] is None, "without a selection no boxes")

    ids = ",".join(str(i) for i in range(0, 2000, 97))
    ext_pixels, ext_boxes = shot(view, demo, os.path.join(work, "ext.png"), "--select", ids,
                                 "--debug", "extrapolated_guides")
    ext = mask(ext_pixels, REST_EXT, 20).sum() + mask(ext_pixels, ANIM_EXT, 20).sum()
    check(ext_boxes["blended_rest"] is not None, "extrapolated mode reports the blended guides")
    check(ext > 20, f"extrapolated mode draws the extensions ({ext} pixels)")
    sel_pixels, _ = shot(view, demo, os.path.join(work, "sel.png"), "--select", ids)
    sel_ext = mask(sel_pixels, REST_EXT, 20).sum() + mask(sel_pixels, ANIM_EXT, 20).sum()
    check(sel_ext < ext / 4, f"guide-selection mode has no extension colours ({sel_ext} vs {ext})")

    # Scripted interaction: a click on a selected guide's curve picks a curve; keys change the
    # capture parameters (re-capture) and the mode.
    box = boxes["curve"]
    cx, cy = (box[0] + box[2]) // 2, (box[1] + box[3]) // 2
    # Find a pixel of the groom near the selected curve's box centre to click on: neither
    # background (the corner's colour) nor the selection's colours or labels (the strands are
    # shaded, so their colour varies).
    background = mask(pixels, tuple(int(v) for v in pixels[2, 2]), 16)
    drawn_over = mask(pixels, REST, 60) | mask(pixels, ANIM, 60) | mask(pixels, (255, 255, 255), 60)
    hair_mask = ~background & ~drawn_over
    ys, xs = np.nonzero(hair_mask)
    nearest = np.argmin((xs - cx) ** 2 + (ys - cy) ** 2)
    _, picked = shot(view, demo, os.path.join(work, "pick.png"), "--pick", f"{xs[nearest]}:{ys[nearest]}",
                     "--keys", "plus,plus,m,i")
    check(len(picked["selected"]) == 1, f"a click selects one curve: {picked['selected']}")
    check(picked["guide_rest"] is not None, "the picked curve's guides are drawn")
    check(picked["max_guides"] == 6 and picked["mode"] == 0 and picked["iterations"] == 4,
          f"keys change the parameters: {picked}")
    r = xvfb(view, demo, "--select", "123456789", "--screenshot", os.path.join(work, "bad.png"))
    check(r.returncode != 0, "a wrong id fails")
    check("123456789" in r.stderr, f"the error names the id: {r.stderr.strip()}")
    check(not os.path.exists(os.path.join(work, "bad.png")), "a failed run writes no screenshot")

    return summary()


if __name__ == "__main__":
    sys.exit(main())
