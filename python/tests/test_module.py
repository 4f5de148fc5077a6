"""The hairdeform Python module against the command line on the demo's inputs.

Run by ctest (python.module) with HAIRDEFORM_CLI naming the `hairdeform` program and PYTHONPATH
the build tree's package; the demo inputs are made once per session with `hairdeform demo`.
"""

import filecmp
import os
import subprocess
import threading

import numpy as np
import pytest

import hairdeform as hd

CLI = os.environ.get("HAIRDEFORM_CLI", "hairdeform")
MODES = ["translate", "swing_pinned", "swing_slide"]
FRAMES = [1, 2, 3]


@pytest.fixture(scope="session")
def demo(tmp_path_factory):
    """The built-in scene's inputs: groom, guides, skin, 3 animated frames."""
    out = tmp_path_factory.mktemp("demo")
    subprocess.run([CLI, "demo", "--curves", "3000", "--frames", str(len(FRAMES)), "--out",
                    str(out)], check=True, capture_output=True)
    return out / "inputs"


def guides_anim(demo, frame):
    return str(demo / f"guides_anim.{frame:04d}.bgeo.sc")


def skin_anim(demo, frame):
    return str(demo / f"skin_anim.{frame:04d}.bgeo.sc")


def cli_deform(demo, out_dir, mode, skin=True):
    args = [CLI, "deform", "--groom", str(demo / "groom.bgeo.sc"), "--guides-rest",
            str(demo / "guides_rest.bgeo.sc"), "--guides-anim",
            str(demo / "guides_anim.$F4.bgeo.sc"), "--frames", f"{FRAMES[0]}-{FRAMES[-1]}",
            "--set", f"mode={mode}", "--out", str(out_dir / "groom.$F4.bgeo.sc"),
            "--out", str(out_dir / "groom.$F4.vtp")]
    if skin:
        args += ["--skin-rest", str(demo / "skin_rest.obj"), "--skin-anim",
                 str(demo / "skin_anim.$F4.bgeo.sc")]
    subprocess.run(args, check=True, capture_output=True)


def rest_inputs(demo):
    return (hd.read(str(demo / "groom.bgeo.sc")), hd.read(str(demo / "guides_rest.bgeo.sc")),
            hd.read_mesh(str(demo / "skin_rest.obj")))


@pytest.mark.parametrize("mode", MODES)
def test_files_are_byte_identical_to_the_cli(demo, tmp_path, mode):
    cli_deform(demo, tmp_path, mode)
    groom, guides, skin = rest_inputs(demo)
    deformer = hd.Deformer(groom, guides, skin, mode=mode)
    fps = hd.params()["fps"]
    for frame in FRAMES:
        out = deformer.cook(hd.read(guides_anim(demo, frame)),
                            hd.read_mesh(skin_anim(demo, frame)).positions)
        for suffix in ("bgeo.sc", "vtp"):
            ours = tmp_path / f"py.{frame:04d}.{suffix}"
            hd.write(str(ours), out, time=frame / fps)  # the CLI's time of a frame
            theirs = tmp_path / f"groom.{frame:04d}.{suffix}"
            assert filecmp.cmp(ours, theirs, shallow=False), (frame, suffix)


@pytest.mark.parametrize("mode", MODES)
def test_cook_into_gives_the_bits_of_cook(demo, mode):
    groom, guides, skin = rest_inputs(demo)
    a = hd.Deformer(groom, guides, skin, mode=mode)
    b = hd.Deformer(groom, guides, skin, mode=mode)
    out = np.empty((groom.points_num, 3), np.float32)
    v = np.empty_like(out)
    accel = np.empty_like(out)
    for frame in FRAMES:
        anim = hd.read(guides_anim(demo, frame))
        skin_points = hd.read_mesh(skin_anim(demo, frame)).positions
        cooked = a.cook(anim, skin_points)
        b.cook_into(anim.positions, out=out, v=v, accel=accel, guide_v=anim.point["v"],
                    guide_accel=anim.point["accel"], skin_anim=skin_points)
        # Every curve is captured in the demo, so output 1 is the groom in groom order.
        assert cooked.points_num == groom.points_num
        assert np.array_equal(cooked.positions, out)
        assert np.array_equal(cooked.point["v"], v)
        assert np.array_equal(cooked.point["accel"], accel)


def test_cook_into_writes_every_point_of_the_callers_arrays(demo):
    # The groom's first curve once more, turned inside out, so that no guide captures it.
    groom, guides, skin = rest_inputs(demo)
    inward = groom.positions[: groom.offsets[1]][::-1].copy()
    offsets = np.append(groom.offsets, groom.offsets[-1] + len(inward)).astype(np.int32)
    with_inward = hd.Curves(offsets, np.concatenate([groom.positions, inward]))
    deformer = hd.Deformer(with_inward, guides, skin)
    assert deformer.capture_stats["uncaptured_curves"] == [with_inward.curves_num - 1]
    out, v, accel = (np.full((with_inward.points_num, 3), np.nan, np.float32) for _ in range(3))
    anim = hd.read(guides_anim(demo, 2))
    skin_points = hd.read_mesh(skin_anim(demo, 2)).positions
    deformer.cook_into(anim.positions, out=out, v=v, accel=accel, guide_v=anim.point["v"],
                       guide_accel=anim.point["accel"], skin_anim=skin_points)
    assert np.isfinite(out).all() and np.isfinite(v).all() and np.isfinite(accel).all()
    assert np.array_equal(out[-len(inward):], inward)
    assert not v[-len(inward):].any() and not accel[-len(inward):].any()
    # A frame without motion: v and accel are zeros.
    deformer = hd.Deformer(with_inward, guides, skin)
    deformer.cook_into(anim.positions, out=out, v=v, accel=accel, skin_anim=skin_points)
    assert not v.any() and not accel.any()
    # The points are only in the caller's arrays: no debug geometry from them.
    with pytest.raises(ValueError, match=r"debug_geometry: the last frame was cooked into the caller"):
        hd.debug_geometry(deformer, [0], "guides")


def test_views_follow_the_frame_buffer_and_copies_keep_their_values(demo):
    groom, guides, skin = rest_inputs(demo)
    deformer = hd.Deformer(groom, guides, skin)
    first = deformer.cook(hd.read(guides_anim(demo, 1)), hd.read_mesh(skin_anim(demo, 1)).positions)
    view = first.positions
    kept = first.copy()
    kept_positions = kept.positions.copy()
    second = deformer.cook(hd.read(guides_anim(demo, 3)),
                           hd.read_mesh(skin_anim(demo, 3)).positions)
    # The view is the deformer's buffer: it now holds frame 3, like the second result.
    assert np.array_equal(view, second.positions)
    assert not np.array_equal(view, kept_positions)
    # The copy still holds frame 1, and equals a fresh deformer's frame 1.
    assert np.array_equal(kept.positions, kept_positions)
    fresh = hd.Deformer(groom, guides, skin).cook(hd.read(guides_anim(demo, 1)),
                                                  hd.read_mesh(skin_anim(demo, 1)).positions)
    assert np.array_equal(fresh.positions, kept_positions)
    # A view outlives the deformer's Python name (it keeps the deformer alive).
    del deformer, first, second
    assert np.isfinite(view).all()


def test_two_deformers_cook_on_two_threads(demo):
    groom, guides, skin = rest_inputs(demo)
    frames = {f: (hd.read(guides_anim(demo, f)), hd.read_mesh(skin_anim(demo, f)).positions)
              for f in FRAMES}
    expected = {}
    single = hd.Deformer(groom, guides, skin, mode="swing_pinned")
    for f in FRAMES:
        expected[f] = single.cook(*frames[f]).positions.copy()
    results = {0: {}, 1: {}}
    errors = []

    def run(k):
        try:
            d = hd.Deformer(groom, guides, skin, mode="swing_pinned")
            for _ in range(3):
                for f in FRAMES:
                    results[k][f] = d.cook(*frames[f]).positions.copy()
        except Exception as e:  # reported below
            errors.append(e)

    threads = [threading.Thread(target=run, args=(k,)) for k in (0, 1)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for k in (0, 1):
        for f in FRAMES:
            assert np.array_equal(results[k][f], expected[f])


def test_wrong_arrays_are_refused_with_the_argument_named(demo):
    groom, guides, _ = rest_inputs(demo)
    deformer = hd.Deformer(groom, guides)
    anim = hd.read(guides_anim(demo, 1))
    out = np.empty((groom.points_num, 3), np.float32)
    with pytest.raises(TypeError, match=r"guide_positions: expected a float32 .*float64"):
        deformer.cook_into(anim.positions.astype(np.float64), out=out)
    with pytest.raises(TypeError, match=r"out: expected a float32 C-contiguous .*non-contiguous"):
        wide = np.empty((groom.points_num, 6), np.float32)
        deformer.cook_into(anim.positions, out=wide[:, :3])
    with pytest.raises(TypeError, match=r"out: expected .*shape \(%d, 3\)" % groom.points_num):
        deformer.cook_into(anim.positions, out=out[:-1])
    with pytest.raises(TypeError, match=r"positions: expected a float32"):
        hd.Curves(np.array([0, 2], np.int32), np.zeros((2, 3), np.float64))
    with pytest.raises(TypeError, match=r"offsets: expected a int32"):
        hd.Curves(np.array([0, 2], np.int64), np.zeros((2, 3), np.float32))


def test_errors_carry_the_cli_messages(demo, tmp_path):
    groom, guides, _ = rest_inputs(demo)
    with pytest.raises(hd.ParameterError, match=r"max_guides=0\): parameter 'max_guides' = 0"):
        hd.Deformer(groom, guides, max_guides=0)
    with pytest.raises(hd.ParameterError, match=r"unknown value 'swirl'"):
        hd.Deformer(groom, guides, mode="swirl")
    with pytest.raises(hd.ParameterError, match=r"'velocity_source' = 'frames' needs the neighbouring"):
        hd.Deformer(groom, guides, velocity_source="frames")
    bad = tmp_path / "bad.geo"
    bad.write_text("[\"fileversion\",")
    cli = subprocess.run([CLI, "info", str(bad)], capture_output=True, text=True)
    assert cli.returncode != 0
    with pytest.raises(hd.InputError) as error:
        hd.read(str(bad))
    assert str(error.value) in cli.stderr
    assert issubclass(hd.InputError, ValueError) and issubclass(hd.ParameterError, ValueError)
    deformer = hd.Deformer(groom, guides)
    with pytest.raises(hd.InputError, match="guide"):
        deformer.cook(groom)  # the groom is not the guides' topology


def test_curves_round_trip_with_attributes(tmp_path):
    offsets = np.array([0, 3, 5], np.int32)
    positions = np.arange(15, dtype=np.float32).reshape(5, 3)
    width = np.linspace(0.1, 0.5, 5).astype(np.float32)
    curves = hd.Curves(offsets, positions, point={"width": width},
                       prim={"id": np.array([7, 9], np.int32), "name": ["a", "b"]})
    path = tmp_path / "c.bgeo.sc"
    hd.write(str(path), curves)
    back = hd.read(str(path))
    assert np.array_equal(back.offsets, offsets)
    assert np.array_equal(back.positions, positions)
    assert np.array_equal(back.point["width"], width)
    assert list(back.prim["id"]) == [7, 9] and back.prim["name"] == ["a", "b"]
    assert not back.offsets.flags.writeable


def test_params_are_the_cli_defaults():
    cli = subprocess.run([CLI, "params"], capture_output=True, text=True, check=True)
    import json
    assert hd.params() == json.loads(cli.stdout)


def test_param_choices_are_what_the_cli_accepts(tmp_path):
    choices = hd.param_choices()
    assert choices["mode"] == ["swing_slide", "swing_pinned", "translate"]
    assert set(choices) == {k for k, v in hd.params().items() if isinstance(v, str)}
    # The CLI names the same set when a value is not one of them.
    cli = subprocess.run([CLI, "params", "--set", "mode=bogus"], capture_output=True, text=True)
    assert cli.returncode != 0
    assert "expected one of " + ", ".join(choices["mode"]) in cli.stderr


def test_help_and_stubs_show_every_parameter_with_its_default():
    import ast
    import pathlib

    def keywords(init):
        assert [a.arg for a in init.args.kwonlyargs] == list(hd.params())
        return {a.arg: ast.literal_eval(d) for a, d in zip(init.args.kwonlyargs, init.args.kw_defaults)}

    # help(): the signature nanobind puts first in the docstring.
    signature = hd.Deformer.__init__.__doc__.splitlines()[0]
    assert keywords(ast.parse(f"def {signature}: pass").body[0]) == hd.params()
    # The stubs an IDE reads.
    stub = pathlib.Path(hd._hairdeform.__file__).with_name("_hairdeform.pyi")
    tree = ast.parse(stub.read_text())
    deformer = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Deformer")
    init = next(n for n in deformer.body if isinstance(n, ast.FunctionDef) and n.name == "__init__")
    assert keywords(init) == hd.params()


def test_mesh_from_arrays_deforms_as_the_read_skin(demo):
    groom, guides, skin = rest_inputs(demo)
    built = hd.Mesh(skin.positions.copy(), skin.face_offsets.copy(), skin.corner_points.copy())
    assert (built.points_num, built.faces_num) == (skin.points_num, skin.faces_num)
    anim = hd.read(guides_anim(demo, 2))
    skin_points = hd.read_mesh(skin_anim(demo, 2)).positions
    expected = hd.Deformer(groom, guides, skin).cook(anim, skin_points).positions.copy()
    got = hd.Deformer(groom, guides, built).cook(anim, skin_points).positions
    assert np.array_equal(got, expected)


def test_bad_mesh_arrays_name_the_element():
    points = np.zeros((4, 3), np.float32)
    with pytest.raises(ValueError, match=r"face_offsets: face 1 has fewer than 3 corners"):
        hd.Mesh(points, np.array([0, 3, 5], np.int32), np.array([0, 1, 2, 0, 1], np.int32))
    with pytest.raises(ValueError, match=r"corner_points: corner 2 names point 4, not one of the 4"):
        hd.Mesh(points, np.array([0, 3], np.int32), np.array([0, 1, 4], np.int32))
    with pytest.raises(ValueError, match=r"face_offsets: ends at 3 but corner_points has 4"):
        hd.Mesh(points, np.array([0, 3], np.int32), np.array([0, 1, 2, 3], np.int32))
    with pytest.raises(TypeError, match=r"face_offsets: expected a int32"):
        hd.Mesh(points, np.array([0, 3], np.int64), np.array([0, 1, 2], np.int32))


def test_debug_geometry_holds_the_curve_and_its_guides(demo):
    groom, guides, skin = rest_inputs(demo)
    deformer = hd.Deformer(groom, guides, skin)
    deformer.cook(hd.read(guides_anim(demo, 2)), hd.read_mesh(skin_anim(demo, 2)).positions)
    curve = 5
    k = deformer.capture["offsets"][curve + 1] - deformer.capture["offsets"][curve]
    start, end = deformer.capture["offsets"][curve], deformer.capture["offsets"][curve + 1]
    debug = hd.debug_geometry(deformer, [curve], "guides")
    # The curve deformed, and each of its guides at rest and animated, with its weight.
    assert debug.curves_num == 1 + 2 * k
    roles = debug.prim["debug_role"]
    assert roles[0] == "curve" and sorted(roles[1:]) == ["guide_anim"] * k + ["guide_rest"] * k
    assert list(debug.prim["debug_curve"]) == [curve] * (1 + 2 * k)
    guide_ids = deformer.capture["guides"][start:end]
    assert sorted(debug.prim["guide"][1:]) == sorted(list(guide_ids) * 2)
    n = groom.offsets[curve + 1] - groom.offsets[curve]
    cooked = deformer.cook(hd.read(guides_anim(demo, 2)), hd.read_mesh(skin_anim(demo, 2)).positions)
    assert np.array_equal(debug.positions[:n], cooked.positions[groom.offsets[curve]:][:n])
    with pytest.raises(ValueError, match="not in the groom"):
        hd.debug_geometry(deformer, [groom.curves_num], "guides")
