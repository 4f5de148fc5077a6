"""The Blender add-on, headless in `bpy`, against the command line on the demo's inputs.

Run by ctest (blender.addon) in the project's .venv (bpy 5.0.1), with PYTHONPATH naming the
build tree's `hairdeform` package and `blender/`, and HAIRDEFORM_CLI the `hairdeform` program.
The guides and the skin reach Blender as a real cache: an animated USD stage (written by
usd-core in make_usd_cache.py) that Blender's importer reads through MeshSequenceCache
modifiers. The groom is a hair Curves object built from the demo's groom.
"""

import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import bpy
import hairdeform as hd
import hairdeform_blender as hdb
from hairdeform_blender import bridge

CLI = os.environ.get("HAIRDEFORM_CLI", "hairdeform")
HERE = Path(__file__).resolve().parent
FRAMES = [1, 2, 3]
MODES = ["translate", "swing_pinned", "swing_slide"]


@pytest.fixture(scope="session", autouse=True)
def addon():
    hdb.register()
    yield
    hdb.unregister()


@pytest.fixture(scope="session")
def demo(tmp_path_factory):
    """The demo inputs and their USD cache (guides and skin, rest at time 0)."""
    out = tmp_path_factory.mktemp("demo")
    subprocess.run([CLI, "demo", "--curves", "2000", "--frames", str(len(FRAMES)), "--out", str(out)],
                   check=True, capture_output=True)
    inputs = out / "inputs"
    subprocess.run([sys.executable, str(HERE / "make_usd_cache.py"), str(inputs), str(out / "cache.usda"),
                    str(len(FRAMES))], check=True)
    return inputs


def new_scene(demo, groom_curves=None):
    """A fresh file with the cached guides and skin and a groom Curves object (identity
    transforms, so that Blender's numbers are the files' numbers)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.usd_import(filepath=str(demo.parent / "cache.usda"))
    scene = bpy.context.scene
    guides, skin = bpy.data.objects["guides"], bpy.data.objects["skin"]
    assert guides.type == "CURVES" and skin.type == "MESH"
    assert any(m.type == "MESH_SEQUENCE_CACHE" for m in guides.modifiers)
    data = bpy.data.hair_curves.new("groom")
    bridge.to_blender(data, groom_curves or hd.read(str(demo / "groom.bgeo.sc")))
    groom = bpy.data.objects.new("groom", data)
    scene.collection.objects.link(groom)
    for ob in (guides, skin):
        assert np.array_equal(np.array(ob.matrix_world), np.eye(4)), ob.name
    groom.hairdeform.guides = guides
    groom.hairdeform.skin = skin
    return scene, groom


def deformed(groom):
    """The groom's evaluated points (what the viewport, render and exporters see)."""
    evaluated = groom.evaluated_get(bpy.context.evaluated_depsgraph_get())
    assert bridge.DEFORMED_ATTRIBUTE not in evaluated.data.attributes
    return bridge.curves_positions(evaluated.data)


def cli_frames(demo, out_dir, params):
    """The command line's output 1 for FRAMES, with `params` (the add-on's parameters)."""
    import json

    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "params.json").write_text(json.dumps(params))
    subprocess.run([CLI, "deform", "--groom", str(demo / "groom.bgeo.sc"), "--guides-rest",
                    str(demo / "guides_rest.bgeo.sc"), "--guides-anim", str(demo / "guides_anim.$F4.bgeo.sc"),
                    "--skin-rest", str(demo / "skin_rest.obj"), "--skin-anim",
                    str(demo / "skin_anim.$F4.bgeo.sc"), "--frames", f"{FRAMES[0]}-{FRAMES[-1]}",
                    "--params", str(out_dir / "params.json"), "--out", str(out_dir / "groom.$F4.bgeo.sc")],
                   check=True, capture_output=True)
    return {f: hd.read(str(out_dir / f"groom.{f:04d}.bgeo.sc")) for f in FRAMES}


def curve_lengths(curves):
    p, o = curves.positions.astype(np.float64), curves.offsets
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
    within = np.ones(len(seg), bool)
    within[o[1:-1] - 1] = False  # the step from one curve's tip to the next curve's root
    per_point = np.concatenate([[0.0], np.cumsum(np.where(within, seg, 0.0))])
    return per_point[o[1:] - 1] - per_point[o[:-1]]


def worst_relative(a, b, curves):
    """The largest point distance between `a` and `b`, per curve in units of its rest length."""
    d = np.linalg.norm(a.astype(np.float64) - b.astype(np.float64), axis=1)
    per_curve = np.maximum.reduceat(d, curves.offsets[:-1])
    return float(np.max(per_curve / curve_lengths(curves)))


class Recorder:
    """Stands in for a panel's `layout`: records the text of every label drawn."""

    def __init__(self, labels):
        self.labels = labels
        self.alert = False
        self.use_property_split = False

    def label(self, text="", icon="NONE"):
        self.labels.append((text, icon))

    def row(self, **_):
        return Recorder(self.labels)

    box = column = row

    def prop(self, *_, **__):
        pass

    def operator(self, *_, **__):
        pass


def panel_labels(groom):
    labels = []
    context = SimpleNamespace(object=groom)
    hdb.ui.HAIRDEFORM_PT_groom.draw(SimpleNamespace(layout=Recorder(labels)), context)
    return [text for text, _ in labels]


@pytest.mark.parametrize("mode", MODES)
def test_addon_deforms_as_the_cli(demo, tmp_path, mode):
    scene, groom = new_scene(demo)
    groom.hairdeform.mode = mode
    hdb.capture(groom, rest_frame=0)
    assert hdb.status(groom)["uncaptured_curves"] == 0
    expected = cli_frames(demo, tmp_path / "cli", hdb.deform.parameters(groom))
    rest = hd.read(str(demo / "groom.bgeo.sc"))
    for f in FRAMES:
        scene.frame_set(f)
        got = deformed(groom)
        assert not np.array_equal(got, rest.positions), f"frame {f} did not move"
        worst = worst_relative(got, expected[f].positions, rest)
        print(f"[ WORST ] {mode} frame {f}: {worst:.3g} L")
        assert worst <= 1e-6, f"{mode} frame {f}: {worst:.3g} L from the command line"
    # Going back cooks that frame again.
    scene.frame_set(FRAMES[0])
    assert worst_relative(deformed(groom), expected[FRAMES[0]].positions, rest) <= 1e-6


def test_exports_hold_one_time_sample_per_frame(demo, tmp_path):
    scene, groom = new_scene(demo)
    hdb.capture(groom, rest_frame=0)
    cooked = {}
    for f in FRAMES:
        scene.frame_set(f)
        cooked[f] = deformed(groom).copy()
    scene.frame_start, scene.frame_end = FRAMES[0], FRAMES[-1]
    bpy.ops.object.select_all(action="DESELECT")
    usd, abc = tmp_path / "groom.usdc", tmp_path / "groom.abc"
    assert bpy.ops.wm.usd_export(filepath=str(usd), export_animation=True) == {"FINISHED"}
    assert bpy.ops.wm.alembic_export(filepath=str(abc), start=FRAMES[0], end=FRAMES[-1]) == {"FINISHED"}
    rest = hd.read(str(demo / "groom.bgeo.sc"))
    for path in (usd, abc):
        npz = tmp_path / (path.name + ".npz")
        subprocess.run([sys.executable, str(HERE / "read_exports.py"), str(path), "groom", str(npz)], check=True)
        exported = np.load(npz)
        assert np.array_equal(exported["counts"], np.diff(rest.offsets)), path.name
        frames = sorted(int(k.split("_")[1]) for k in exported.files if k.startswith("frame_"))
        assert frames == FRAMES, f"{path.name}: time samples {frames}"
        for f in FRAMES:
            worst = worst_relative(exported[f"frame_{f}"], cooked[f], rest)
            assert worst <= 1e-6, f"{path.name} frame {f}: {worst:.3g} L from what Blender showed"
        # Each sample is its own frame, not one shape repeated.
        assert not np.array_equal(exported[f"frame_{FRAMES[0]}"], exported[f"frame_{FRAMES[-1]}"])


def test_uncaptured_curve_is_listed_in_the_panel_and_rests(demo):
    # The groom's first curve once more, turned inside out: its root direction is more than
    # max_angle_relaxed (90 degrees) from every guide within reach, so no pass captures it.
    groom_curves = hd.read(str(demo / "groom.bgeo.sc"))
    inward = groom_curves.positions[: groom_curves.offsets[1]][::-1].copy()
    offsets = np.append(groom_curves.offsets, groom_curves.offsets[-1] + len(inward)).astype(np.int32)
    with_inward = hd.Curves(offsets, np.concatenate([groom_curves.positions, inward]))
    scene, groom = new_scene(demo, with_inward)
    hdb.capture(groom, rest_frame=0)
    status = hdb.status(groom)
    last = with_inward.curves_num - 1
    assert status["uncaptured_ids"] == [last] and status["curves"] == with_inward.curves_num
    assert status["error"] == ""
    scene.frame_set(2)
    assert np.array_equal(deformed(groom)[-len(inward):], inward)
    assert not np.array_equal(deformed(groom)[: len(inward)], inward[::-1])
    labels = panel_labels(groom)
    assert f"1 uncaptured: curve {last}" in labels, labels
    assert f"{last} of {with_inward.curves_num} curves captured" in labels
    for warning in hdb.status(groom)["warnings"]:
        assert warning in labels


def test_bad_parameter_shows_the_library_message_and_the_groom_rests(demo):
    scene, groom = new_scene(demo)
    hdb.capture(groom, rest_frame=0)
    scene.frame_set(2)
    moved = deformed(groom).copy()
    groom.hairdeform.max_guides = 0  # the property update re-cooks
    with pytest.raises(hd.ParameterError) as library:
        hd.Deformer(hd.read(str(demo / "groom.bgeo.sc")), hd.read(str(demo / "guides_rest.bgeo.sc")),
                    max_guides=0)
    error = hdb.status(groom)["error"]
    assert error == str(library.value)
    assert error in panel_labels(groom)
    rest = hd.read(str(demo / "groom.bgeo.sc")).positions
    assert np.array_equal(deformed(groom), rest)
    groom.hairdeform.max_guides = 4
    assert hdb.status(groom)["error"] == ""
    assert np.array_equal(deformed(groom), moved)


def test_saved_file_deforms_the_same_after_reopening(demo, tmp_path):
    scene, groom = new_scene(demo)
    groom.hairdeform.mode = "swing_pinned"
    hdb.capture(groom, rest_frame=0)
    scene.frame_set(3)
    before = deformed(groom).copy()
    path = tmp_path / "groom.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.open_mainfile(filepath=str(path))
    groom = bpy.data.objects["groom"]
    assert groom.hairdeform.mode == "swing_pinned" and groom.hairdeform.rest_guides is not None
    bpy.context.scene.frame_set(2)
    bpy.context.scene.frame_set(3)
    assert np.array_equal(deformed(groom), before)


def test_guides_in_another_object_space_are_brought_into_the_grooms(demo):
    # The same groom in world space, held by an object moved by M with its curves moved back by
    # M^-1: the deformation, done in the groom's space, is the first one seen through M^-1.
    from mathutils import Matrix

    scene, groom = new_scene(demo)
    hdb.capture(groom, rest_frame=0)
    scene.frame_set(2)
    world = deformed(groom).astype(np.float64)
    move = Matrix.Translation((3.0, -2.0, 1.0)) @ Matrix.Rotation(0.7, 4, "Z")
    inverse = np.array(move.inverted(), np.float64)
    rest = hd.read(str(demo / "groom.bgeo.sc"))
    local = rest.positions.astype(np.float64) @ inverse[:3, :3].T + inverse[:3, 3]
    scene, groom = new_scene(demo, hd.Curves(rest.offsets, local.astype(np.float32)))
    groom.matrix_world = move
    hdb.capture(groom, rest_frame=0)
    scene.frame_set(2)
    expected = world @ inverse[:3, :3].T + inverse[:3, 3]
    d = np.linalg.norm(deformed(groom).astype(np.float64) - expected, axis=1)
    per_curve = np.maximum.reduceat(d, rest.offsets[:-1]) / curve_lengths(rest)
    # Not bit for bit: the moved inputs round differently, and SPEC 5.2 amplifies rounding where
    # a deformed segment nearly collapses (the direction of a near-zero step); a few tips of the
    # demo move by up to ~1e-4 L that way with the module alone. Unmoved guides read in the
    # wrong space are off by whole curve lengths.
    print(f"[ WORST ] moved groom object: {per_curve.max():.3g} L, 99th percentile "
          f"{np.percentile(per_curve, 99):.3g} L")
    assert np.percentile(per_curve, 99) <= 1e-4
    assert per_curve.max() <= 1e-3
