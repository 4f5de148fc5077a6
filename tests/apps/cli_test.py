#!/usr/bin/python3
"""End-to-end checks of the hairdeform command line: output, exit status, and that errors are
one clear line naming the file and leave no file behind.

Usage: cli_test.py HAIRDEFORM DATA_DIR
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

HAIRDEFORM = ""
DATA = ""


def run(*args, cwd=None):
    return subprocess.run([HAIRDEFORM, *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def read_bytes(*path):
    with open(os.path.join(*path), "rb") as f:
        return f.read()


def fixture(name):
    path = os.path.join(DATA, "houdini", name)
    if not os.path.exists(path):
        raise AssertionError(f"TEST DATA MISSING: {path}")
    return path


class Info(unittest.TestCase):
    def test_text_lists_counts_and_attributes(self):
        r = run("info", fixture("curve_branches.1.bgeo.sc"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("points      11387", r.stdout)
        self.assertIn("1036 open curves", r.stdout)
        self.assertRegex(r.stdout, r"point +Cd +float32\[3\] +color")

    def test_json_is_complete(self):
        r = run("info", "--json", fixture("splatter.15.bgeo.sc"))
        self.assertEqual(r.returncode, 0, r.stderr)
        info = json.loads(r.stdout)
        self.assertEqual(info["points"], 13883)
        self.assertEqual(info["closed_polygons"], 12854)
        attrs = {(a["domain"], a["name"]): a for a in info["attributes"]}
        self.assertEqual(attrs[("point", "P")]["qualifier"], "point")
        self.assertTrue(attrs[("point", "neighbors")]["array"])
        self.assertEqual(attrs[("vertex", "uv")]["size"], 3)
        self.assertEqual(len(info["groups"]), 2)

    def test_point_cache(self):
        path = os.path.join(DATA, "tressfx_bear/bear_body_walk_41f.pc2.sc")
        info = json.loads(run("info", "--json", path).stdout)
        self.assertEqual(info["samples"], 41)
        self.assertEqual(info["points"], 21481)


class Convert(unittest.TestCase):
    def test_all_writable_formats(self):
        with tempfile.TemporaryDirectory() as d:
            for ext in ("geo", "bgeo", "bgeo.sc", "obj", "vtp"):
                out = os.path.join(d, "spiral." + ext)
                r = run("convert", fixture("spiral.1.bgeo.sc"), out)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertGreater(os.path.getsize(out), 0)
            # What we wrote reads back with the same counts.
            for ext in ("geo", "bgeo", "bgeo.sc", "obj"):
                info = json.loads(run("info", "--json", os.path.join(d, "spiral." + ext)).stdout)
                self.assertEqual((info["points"], info["primitives"]), (188, 4), ext)

    def test_indexpair_attributes_round_trip_and_are_named_where_they_cannot_go(self):
        # boneCapture (a Houdini indexpair) survives .bgeo.sc -> .geo -> .bgeo.sc byte for byte;
        # a .vtp cannot hold it, and the warning names it.
        with tempfile.TemporaryDirectory() as d:
            a, geo, b = (os.path.join(d, n) for n in ("a.bgeo.sc", "a.geo", "b.bgeo.sc"))
            for src, dst in ((fixture("repair.1.bgeo.sc"), a), (a, geo), (geo, b)):
                r = run("convert", src, dst)
                self.assertEqual(r.returncode, 0, r.stderr)
                self.assertNotIn("boneCapture", r.stderr)
            with open(a, "rb") as f, open(b, "rb") as g:
                self.assertEqual(f.read(), g.read())
            info = json.loads(run("info", "--json", b).stdout)
            capture = [x for x in info["attributes"] if x["name"] == "boneCapture"]
            self.assertEqual(capture, [{"domain": "point", "name": "boneCapture", "type": "indexpair",
                                        "size": 9, "array": False, "qualifier": "52 objects"}])
            r = run("convert", fixture("skinning_converter.10.bgeo.sc"), os.path.join(d, "s.vtp"))
            self.assertEqual(r.returncode, 0, r.stderr)
            self.assertIn("'boneCapture' (Houdini indexpair) not written", r.stderr)

    def test_identical_input_gives_identical_bytes(self):
        with tempfile.TemporaryDirectory() as d:
            for name in ("a", "b"):
                run("convert", fixture("curve_branches.1.bgeo.sc"), os.path.join(d, name + ".bgeo.sc"))
            with open(os.path.join(d, "a.bgeo.sc"), "rb") as a, open(os.path.join(d, "b.bgeo.sc"), "rb") as b:
                self.assertEqual(a.read(), b.read())

    def test_truncated_input_is_one_line_and_writes_nothing(self):
        with tempfile.TemporaryDirectory() as d:
            with open(fixture("curve_branches.1.bgeo.sc"), "rb") as f:
                data = f.read()
            bad = os.path.join(d, "cut.bgeo.sc")
            with open(bad, "wb") as f:
                f.write(data[: len(data) // 2])
            out_dir = os.path.join(d, "out")
            os.mkdir(out_dir)
            r = run("convert", bad, os.path.join(out_dir, "x.bgeo.sc"))
            self.assertNotEqual(r.returncode, 0)
            lines = r.stderr.strip().splitlines()
            self.assertEqual(len(lines), 1, r.stderr)
            self.assertIn("cut.bgeo.sc", lines[0])
            self.assertEqual(os.listdir(out_dir), [])

    def test_missing_and_unknown_files(self):
        r = run("convert", "/no/such/groom.bgeo.sc", "/tmp/x.geo")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("/no/such/groom.bgeo.sc: no such file", r.stderr)
        r = run("convert", fixture("spiral.1.bgeo.sc"), "/tmp/x.abc")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("x.abc", r.stderr)
        r = run("info", fixture("physics_painter.1.bgeo.sc"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("PackedGeometry", r.stderr)

    def test_sequence_stops_at_the_missing_frame(self):
        with tempfile.TemporaryDirectory() as d:
            for f in (1, 2):
                run("convert", fixture("spiral.1.bgeo.sc"), os.path.join(d, f"in.{f:04d}.bgeo.sc"))
            r = run("convert", os.path.join(d, "in.$F4.bgeo.sc"), os.path.join(d, "out.####.geo"), "--frames", "1-3")
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("in.0003.bgeo.sc", r.stderr)
            self.assertTrue(os.path.exists(os.path.join(d, "out.0002.geo")))
            self.assertFalse(os.path.exists(os.path.join(d, "out.0003.geo")))


class Deform(unittest.TestCase):
    """The deformer end to end on a small built-in scene."""

    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        cls.dir = cls.tmp.name
        r = run("demo", "--out", os.path.join(cls.dir, "demo"), "--curves", "800", "--frames", "3")
        if r.returncode != 0:
            raise AssertionError(r.stderr)
        cls.inputs = os.path.join(cls.dir, "demo", "inputs")

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def args(self, out, frames="1-3", *extra):
        i = self.inputs
        return ["deform", "--groom", os.path.join(i, "groom.bgeo.sc"),
                "--guides-rest", os.path.join(i, "guides_rest.bgeo.sc"),
                "--guides-anim", os.path.join(i, "guides_anim.$F4.bgeo.sc"), "--frames", frames,
                "--out", os.path.join(out, "groom.$F4.bgeo.sc"), *extra]

    def test_demo_wrote_every_output(self):
        d = os.path.join(self.dir, "demo")
        for name in ("groom.0003.bgeo.sc", "uncaptured.0003.bgeo.sc", "debug.0003.bgeo.sc",
                     "vtk/groom.0003.vtp", "vtk/groom.pvd", "report.json", "inputs/skin_rest.obj"):
            self.assertTrue(os.path.exists(os.path.join(d, name)), name)

    def test_demo_inputs_only_writes_the_scene_and_stops(self):
        d = os.path.join(self.dir, "demo_inputs")
        r = run("demo", "--curves", "300", "--frames", "2", "--inputs-only", "--out", d)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(os.listdir(d)), ["inputs"])
        self.assertEqual(sorted(os.listdir(os.path.join(d, "inputs"))),
                         ["groom.bgeo.sc", "guides_anim.0001.bgeo.sc", "guides_anim.0002.bgeo.sc",
                          "guides_rest.bgeo.sc", "skin_anim.0001.bgeo.sc", "skin_anim.0002.bgeo.sc",
                          "skin_rest.obj"])
        info = json.loads(run("info", "--json", os.path.join(d, "inputs", "groom.bgeo.sc")).stdout)
        self.assertEqual(info["open_curves"], 300)
        r = run("demo", "--scene", "bear", "--inputs-only", "--out", d)
        self.assertEqual(r.returncode, 2)

    def test_a_skin_without_polygons_is_reported_against_the_skin_file(self):
        skin = os.path.join(self.dir, "flat_skin.obj")
        with open(skin, "w") as f:
            f.write("v 0 0 0\nv 1 0 0\nv 0 1 0\n")
        r = run(*self.args(os.path.join(self.dir, "noskin"), "1"), "--skin-rest", skin,
                "--skin-anim", os.path.join(self.inputs, "skin_anim.$F4.bgeo.sc"))
        self.assertEqual(r.returncode, 1, r.stderr)
        self.assertEqual(r.stderr.strip(), "error: %s: the skin has no polygons" % skin)

    def test_outputs_attributes_and_report(self):
        out = os.path.join(self.dir, "plain")
        report = os.path.join(out, "run.json")
        r = run(*self.args(out), "--report", report)
        self.assertEqual(r.returncode, 0, r.stderr)
        info = json.loads(run("info", "--json", os.path.join(out, "groom.0002.bgeo.sc")).stdout)
        attrs = {(a["domain"], a["name"]): a for a in info["attributes"]}
        self.assertEqual(attrs[("point", "v")]["qualifier"], "vector")
        self.assertEqual(attrs[("point", "accel")]["qualifier"], "vector")
        for name in ("id", "guides", "weights", "capture_iteration"):
            self.assertIn(("primitive", name), attrs)
        self.assertTrue(attrs[("primitive", "guides")]["array"])
        with open(report) as f:
            rep = json.load(f)
        for key in ("version", "blend_kernel", "params", "capture", "frames", "velocity", "warnings"):
            self.assertIn(key, rep)
        self.assertEqual(rep["velocity"], "centred")
        self.assertEqual(rep["capture"]["curves"], 800)
        self.assertEqual(set(rep["capture"]["uncaptured"]), {"degenerate", "no_candidate"})
        self.assertEqual([f["frame"] for f in rep["frames"]], [1, 2, 3])
        for f in rep["frames"]:
            for key in ("read_s", "deform_s", "velocity_s", "write_s", "max_segment_error", "max_tightening_move"):
                self.assertIn(key, f)
            self.assertLess(f["max_segment_error"], 1e-3)
        self.assertLess(rep["startup_s"], rep["seconds"])
        # Every input file was read whole: at least the sum of their sizes, less than twice it.
        i = self.inputs
        inputs = ["groom.bgeo.sc", "guides_rest.bgeo.sc"] + \
            ["guides_anim.%04d.bgeo.sc" % f for f in (1, 2, 3)]
        size = sum(os.path.getsize(os.path.join(i, n)) for n in inputs)
        self.assertGreaterEqual(rep["read_bytes"], size)
        self.assertLess(rep["read_bytes"], 2 * size)

    def test_identical_for_any_thread_count(self):
        # --threads goes before the subcommand or after it (SPEC §11 writes it after).
        outs = []
        for name, where, threads in (("before1", "before", "1"), ("after1", "after", "1"), ("after2", "after", "2")):
            out = os.path.join(self.dir, "threads_" + name)
            args = ["--threads", threads, *self.args(out, "2")] if where == "before" else \
                [*self.args(out, "2"), "--threads", threads]
            r = run(*args)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(out, "groom.0002.bgeo.sc"), "rb") as f:
                outs.append(f.read())
        self.assertEqual(outs[0], outs[1])
        self.assertEqual(outs[0], outs[2])

    def peak_threads(self, *args):
        """Runs hairdeform and returns the most threads its process had at once (sampled)."""
        p = subprocess.Popen([HAIRDEFORM, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        peak = 0
        while p.poll() is None:
            try:
                peak = max(peak, len(os.listdir(f"/proc/{p.pid}/task")))
            except FileNotFoundError:
                break
            time.sleep(0.0005)
        _, err = p.communicate()
        self.assertEqual(p.returncode, 0, err)
        return peak

    def test_one_thread_means_one_thread(self):
        # With --threads 1 reading, cooking and writing take turns on the main thread. The same
        # sampling sees the reader and writer threads of a run without the limit.
        out = os.path.join(self.dir, "one_thread")
        self.assertEqual(self.peak_threads(*self.args(out, "1-3"), "--out", os.path.join(out, "g.$F4.vtp"),
                                           "--threads", "1"), 1)
        self.assertGreater(self.peak_threads(*self.args(out + "_many", "1-3"), "--threads", "2"), 1)

    def test_identical_for_every_blend_kernel(self):
        # HAIR_SIMD picks the compiled blend; the report names the one that ran, and the bytes
        # (positions, v and accel) are the same whichever it was. A kernel this CPU lacks falls
        # back to the widest it has, so only the kernels that ran are compared.
        outs = {}
        for kernel in ("generic", "avx2", "avx512"):
            out = os.path.join(self.dir, "kernel_" + kernel)
            report = os.path.join(out, "run.json")
            env = dict(os.environ, HAIR_SIMD=kernel)
            r = subprocess.run([HAIRDEFORM, *self.args(out, "2"), "--report", report], capture_output=True,
                               text=True, timeout=120, env=env)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(report) as f:
                ran = json.load(f)["blend_kernel"]
            self.assertIn(ran, ("generic", "avx2", "avx512"))
            with open(os.path.join(out, "groom.0002.bgeo.sc"), "rb") as f:
                outs[ran] = f.read()
        self.assertIn("generic", outs)
        for ran, data in outs.items():
            self.assertEqual(data, outs["generic"], ran)

    def test_skip_existing_cooks_only_the_missing_frames(self):
        out = os.path.join(self.dir, "skip")
        extra = ("--out", os.path.join(out, "vtk", "groom.$F4.vtp"))
        r = run(*self.args(out, "1-3", *extra))
        self.assertEqual(r.returncode, 0, r.stderr)
        names = ["groom.%04d.bgeo.sc" % f for f in (1, 2, 3)] + ["vtk/groom.%04d.vtp" % f for f in (1, 2, 3)]
        first = {n: read_bytes(out, n) for n in names + ["vtk/groom.pvd"]}
        stamps = {n: os.stat(os.path.join(out, n)).st_mtime_ns for n in names}
        os.remove(os.path.join(out, "vtk", "groom.0002.vtp"))  # frame 2 lacks one of its outputs
        report = os.path.join(self.dir, "skip.json")
        r = run(*self.args(out, "1-3", *extra), "--skip-existing", "--report", report)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("skipping 2 of 3 frames (their outputs exist): 1, 3", r.stderr)
        with open(report) as f:
            rep = json.load(f)
        self.assertEqual(rep["skipped_frames"], [1, 3])
        self.assertEqual([f["frame"] for f in rep["frames"]], [2])
        for n in names + ["vtk/groom.pvd"]:
            self.assertEqual(read_bytes(out, n), first[n], n)
        for n in names:
            if "0002" not in n:
                self.assertEqual(os.stat(os.path.join(out, n)).st_mtime_ns, stamps[n], n + " rewritten")
        # Every frame there: nothing is read, not even the rest groom.
        args = self.args(out, "1-3", *extra)
        args[args.index("--groom") + 1] = os.path.join(self.dir, "no-such-groom.bgeo.sc")
        r = run(*args, "--skip-existing", "--report", report)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(report) as f:
            rep = json.load(f)
        self.assertEqual((rep["skipped_frames"], rep["frames"], rep["capture"]), ([1, 2, 3], [], None))
        self.assertEqual(read_bytes(out, "vtk/groom.pvd"), first["vtk/groom.pvd"])
        # A layer holding the whole run cannot be partly skipped.
        r = run(*self.args(out, "1-3", "--out", os.path.join(out, "all.usda")), "--skip-existing")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("--skip-existing: output", r.stderr)
        self.assertIn("all.usda", r.stderr)
        self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)

    def test_cached_capture_is_named_by_content_and_deforms_as_capturing(self):
        cache = os.path.join(self.dir, "cache")
        groom = os.path.join(self.inputs, "groom.bgeo.sc")
        guides = os.path.join(self.inputs, "guides_rest.bgeo.sc")
        capture = lambda g, *extra: run("capture", "--groom", g, "--guides-rest", guides,
                                        "--out-dir", cache, *extra)
        r = capture(groom)
        self.assertEqual(r.returncode, 0, r.stderr)
        path = r.stdout.strip()
        self.assertRegex(os.path.basename(path), r"^capture-[0-9a-f]{64}\.bgeo\.sc$")
        stamp = os.stat(path).st_mtime_ns
        again = capture(groom)
        self.assertEqual((again.returncode, again.stdout.strip()), (0, path))
        self.assertIn("capture: cached", again.stderr)
        self.assertEqual(os.stat(path).st_mtime_ns, stamp)
        # Named by content: a copy under another name hits the same file; other bytes or other
        # parameters name another.
        copy = os.path.join(self.dir, "groom_copy.bgeo.sc")
        shutil.copy(groom, copy)
        self.assertEqual(capture(copy).stdout.strip(), path)
        self.assertNotEqual(capture(groom, "--set", "max_guides=3").stdout.strip(), path)
        other = os.path.join(self.dir, "groom_other.geo")
        self.assertEqual(run("convert", groom, other).returncode, 0)
        self.assertNotEqual(capture(other).stdout.strip(), path)
        # Deforming from the cached capture writes the bytes of deforming from the groom.
        plain, cached = os.path.join(self.dir, "uncached"), os.path.join(self.dir, "cached")
        self.assertEqual(run(*self.args(plain)).returncode, 0)
        args = self.args(cached)
        args[args.index("--groom") + 1] = path
        r = run(*args)
        self.assertEqual(r.returncode, 0, r.stderr)
        for f in (1, 2, 3):
            name = "groom.%04d.bgeo.sc" % f
            self.assertEqual(read_bytes(cached, name), read_bytes(plain, name), name)
        self.assertEqual(run("capture", "--groom", groom, "--guides-rest", guides).returncode, 2)
        self.assertEqual(run("capture", "--groom", groom, "--guides-rest", guides, "--out-dir",
                             cache, "--out", os.path.join(self.dir, "x.bgeo.sc")).returncode, 2)

    def test_velocity_from_frames_does_not_depend_on_the_chunks(self):
        # Guides without v (OBJ keeps positions only), as a plain cache would have them.
        plain = os.path.join(self.dir, "plain_guides")
        os.makedirs(plain, exist_ok=True)
        for f in (1, 2, 3):
            r = run("convert", os.path.join(self.inputs, "guides_anim.%04d.bgeo.sc" % f),
                    os.path.join(plain, "guides.%04d.obj" % f))
            self.assertEqual(r.returncode, 0, r.stderr)

        def deform(out, frames, *extra):
            args = self.args(out, frames, "--set", "velocity_source=frames", *extra)
            args[args.index("--guides-anim") + 1] = os.path.join(plain, "guides.$F4.obj")
            r = run(*args)
            self.assertEqual(r.returncode, 0, r.stderr)
            return r

        whole = os.path.join(self.dir, "vel_whole")
        r = deform(whole, "1-3")
        self.assertNotIn("no velocity", r.stderr)
        info = json.loads(run("info", "--json", os.path.join(whole, "groom.0002.bgeo.sc")).stdout)
        names = {a["name"] for a in info["attributes"] if a["domain"] == "point"}
        self.assertTrue({"v", "accel"} <= names, names)
        chunked = os.path.join(self.dir, "vel_chunked")
        deform(chunked, "1-2", "--shot-frames", "1-3")
        deform(chunked, "3", "--shot-frames", "1-3")
        for f in (1, 2, 3):
            name = "groom.%04d.bgeo.sc" % f
            self.assertEqual(read_bytes(chunked, name), read_bytes(whole, name), name)
        # Without the shot, a chunk's last frame is an end: one-sided there, other bytes.
        alone = os.path.join(self.dir, "vel_alone")
        deform(alone, "1-2")
        self.assertNotEqual(read_bytes(alone, "groom.0002.bgeo.sc"), read_bytes(whole, "groom.0002.bgeo.sc"))
        # A missing neighbour is named; a one-frame shot is refused.
        args = self.args(os.path.join(self.dir, "vel_bad"), "3", "--set", "velocity_source=frames",
                         "--shot-frames", "1-4")
        args[args.index("--guides-anim") + 1] = os.path.join(plain, "guides.$F4.obj")
        r = run(*args)
        self.assertEqual(r.returncode, 1)
        self.assertIn("guides.0004.obj", r.stderr)
        args[args.index("--shot-frames") + 1] = "3"
        self.assertEqual(run(*args).returncode, 2)

    def test_assemble_makes_what_one_run_writes_from_chunks(self):
        one, chunks = os.path.join(self.dir, "asm_one"), os.path.join(self.dir, "asm_chunks")
        r = run(*self.args(one, "1-3", "--out", os.path.join(one, "all.usda"),
                           "--out", os.path.join(one, "vtk", "groom.$F4.vtp")))
        self.assertEqual(r.returncode, 0, r.stderr)
        reports = []
        for frames in ("1-2", "3"):
            reports.append(os.path.join(self.dir, "asm_%s.json" % frames))
            r = run(*self.args(chunks, frames, "--out", os.path.join(chunks, "groom.$F4.usda"),
                               "--out", os.path.join(chunks, "vtk", "groom.$F4.vtp"),
                               "--report", reports[-1]))
            self.assertEqual(r.returncode, 0, r.stderr)
        shot = os.path.join(self.dir, "asm_shot.json")
        r = run("assemble", "--frames", "1-3", "--in", os.path.join(chunks, "groom.$F4.usda"),
                "--out", os.path.join(chunks, "all.usda"), "--reports", *reports, "--report", shot)
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run("assemble", "--frames", "1-3", "--in", os.path.join(chunks, "vtk", "groom.$F4.vtp"),
                "--out", os.path.join(chunks, "vtk", "groom.pvd"))
        self.assertEqual(r.returncode, 0, r.stderr)
        # The chunks' last .pvd listed only frame 3; assembled, it is the single run's.
        self.assertEqual(read_bytes(chunks, "all.usda"), read_bytes(one, "all.usda"))
        self.assertEqual(read_bytes(chunks, "vtk", "groom.pvd"), read_bytes(one, "vtk", "groom.pvd"))
        with open(shot) as f:
            rep = json.load(f)
        self.assertEqual([f["frame"] for f in rep["frames"]], [1, 2, 3])
        self.assertEqual((rep["chunks"], rep["capture"]["curves"]), (2, 800))
        self.assertEqual([c["frames"] for c in rep["chunk_runs"]], ["1-2", "3"])
        self.assertEqual(rep["read_bytes"], sum(c["read_bytes"] for c in rep["chunk_runs"]))
        # A missing frame is named, and nothing is written.
        r = run("assemble", "--frames", "1-4", "--in", os.path.join(chunks, "groom.$F4.usda"),
                "--out", os.path.join(chunks, "four.usda"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("groom.0004.usda", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(chunks, "four.usda")))
        # The same frame in two chunk reports is an error.
        r = run("assemble", "--reports", reports[0], reports[0], "--report", shot)
        self.assertEqual(r.returncode, 1)
        self.assertIn("frame 1 is in two of the chunk reports", r.stderr)

    def test_assemble_takes_the_fps_from_the_runs_params(self):
        one, chunks = os.path.join(self.dir, "fps_one"), os.path.join(self.dir, "fps_chunks")
        params = os.path.join(self.dir, "fps30.json")
        with open(params, "w") as f:
            json.dump({"fps": 30}, f)
        r = run(*self.args(one, "1-2", "--params", params, "--out", os.path.join(one, "all.usda")))
        self.assertEqual(r.returncode, 0, r.stderr)
        r = run(*self.args(chunks, "1-2", "--params", params,
                           "--out", os.path.join(chunks, "groom.$F4.usda")))
        self.assertEqual(r.returncode, 0, r.stderr)
        layer = os.path.join(chunks, "groom.$F4.usda")
        r = run("assemble", "--frames", "1-2", "--in", layer, "--params", params,
                "--out", os.path.join(chunks, "all.usda"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(read_bytes(chunks, "all.usda"), read_bytes(one, "all.usda"))
        # At the default 24 fps the layer's time codes differ from the run's.
        r = run("assemble", "--frames", "1-2", "--in", layer, "--out", os.path.join(chunks, "at24.usda"))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertNotEqual(read_bytes(chunks, "at24.usda"), read_bytes(one, "all.usda"))
        r = run("assemble", "--frames", "1-2", "--in", layer, "--params", params, "--fps", "30",
                "--out", os.path.join(chunks, "both.usda"))
        self.assertEqual(r.returncode, 2)

    def check_args(self, guides_anim, frames="1-3", report=None):
        i = self.inputs
        args = ["check", "--groom", os.path.join(i, "groom.bgeo.sc"),
                "--guides-rest", os.path.join(i, "guides_rest.bgeo.sc"), "--guides-anim", guides_anim,
                "--frames", frames, "--skin-rest", os.path.join(i, "skin_rest.obj"),
                "--skin-anim", os.path.join(i, "skin_anim.$F4.bgeo.sc")]
        return args + (["--report", report] if report else [])

    def test_check_passes_the_shot_and_names_the_first_bad_frame(self):
        report = os.path.join(self.dir, "check.json")
        r = run(*self.check_args(os.path.join(self.inputs, "guides_anim.$F4.bgeo.sc"), "1-3", report))
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(report) as f:
            rep = json.load(f)
        self.assertEqual((rep["ok"], rep["frames_checked"], rep["velocity"]), (True, 3, "v and accel"))
        anim = sum(os.path.getsize(os.path.join(self.inputs, "guides_anim.%04d.bgeo.sc" % f)) for f in (1, 2, 3))
        self.assertGreaterEqual(rep["read_bytes"], anim)
        self.assertGreater(rep["guides"]["curves"], 0)
        # A shot whose frame 2 is bad in each way check looks for: the first bad frame is named.
        shots = os.path.join(self.dir, "shots")
        os.makedirs(shots, exist_ok=True)
        frame = lambda n: os.path.join(self.inputs, "guides_anim.%04d.bgeo.sc" % n)
        bad = {"other_topology": os.path.join(self.inputs, "groom.bgeo.sc"),
               "no_v": os.path.join(self.inputs, "guides_rest.bgeo.sc")}
        for name, second in bad.items():
            for n, source in ((1, frame(1)), (2, second), (3, frame(3))):
                shutil.copy(source, os.path.join(shots, "%s.%04d.bgeo.sc" % (name, n)))
        expected = {"other_topology": "the animated guides have", "no_v": "has no point 'v' but frame 1 has it"}
        for name, message in expected.items():
            r = run(*self.check_args(os.path.join(shots, name + ".$F4.bgeo.sc"), "1-3", report))
            self.assertEqual(r.returncode, 1, name)
            self.assertIn(name + ".0002.bgeo.sc", r.stderr, name)
            self.assertIn(message, r.stderr, name)
            self.assertEqual(len(r.stderr.strip().splitlines()), 1, r.stderr)
            with open(report) as f:
                rep = json.load(f)
            self.assertEqual((rep["ok"], rep["bad_frame"], rep["frames_checked"]), (False, 2, 1), name)
            self.assertEqual(rep["error"], r.stderr.strip()[len("error: "):], name)
        # A missing frame, and a non-finite v (float32 overflow in an ASCII file).
        r = run(*self.check_args(os.path.join(self.inputs, "guides_anim.$F4.bgeo.sc"), "2-5"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("guides_anim.0004.bgeo.sc", r.stderr)
        geo = os.path.join(shots, "inf.0002.geo")
        self.assertEqual(run("convert", frame(2), geo).returncode, 0)
        with open(geo) as f:
            d = json.load(f)
        attrs = d[d.index("attributes") + 1]
        v = next(a for a in attrs[attrs.index("pointattributes") + 1] if a[0][5] == "v")[1]
        values = v[v.index("values") + 1]
        values[values.index("tuples") + 1][5][1] = 1e39
        with open(geo, "w") as f:
            json.dump(d, f)
        r = run(*self.check_args(os.path.join(shots, "inf.$F4.geo"), "2"))
        self.assertEqual(r.returncode, 1)
        self.assertIn("inf.0002.geo: guide 0, point 5: attribute 'v' is not finite", r.stderr)

    def test_missing_frame_keeps_finished_frames_and_names_the_file(self):
        out = os.path.join(self.dir, "missing")
        r = run(*self.args(out, "2-5"))
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("guides_anim.0004.bgeo.sc", r.stderr)
        self.assertEqual(sorted(os.listdir(out)), ["groom.0002.bgeo.sc", "groom.0003.bgeo.sc"])

    def test_guides_that_do_not_match_the_rest_guides(self):
        out = os.path.join(self.dir, "topology")
        bad = os.path.join(self.dir, "bad_guides.0001.bgeo.sc")
        run("convert", os.path.join(self.inputs, "groom.bgeo.sc"), bad)
        args = self.args(out, "1")
        args[args.index("--guides-anim") + 1] = os.path.join(self.dir, "bad_guides.$F4.bgeo.sc")
        r = run(*args)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("bad_guides.0001.bgeo.sc", r.stderr)
        self.assertIn("curves", r.stderr)
        self.assertFalse(os.path.exists(out) and os.listdir(out))

    def test_non_finite_positions_name_file_and_line(self):
        guides = os.path.join(self.dir, "nan_guides.0001.obj")
        with open(guides, "w") as f:
            f.write("v 0 0 0\nv 0 nan 1\nl 1 2\n")
        args = self.args(os.path.join(self.dir, "nan"), "1")
        args[args.index("--guides-anim") + 1] = os.path.join(self.dir, "nan_guides.$F4.obj")
        r = run(*args)
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("nan_guides.0001.obj: line 2", r.stderr)

    def test_unknown_debug_ids_are_listed(self):
        r = run(*self.args(os.path.join(self.dir, "dbg"), "1"), "--set", "debug=guide_selection",
                "--set", "debug_ids=3,99999,123456")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("99999, 123456", r.stderr)

    def test_skin_mode_needs_a_skin(self):
        r = run(*self.args(os.path.join(self.dir, "skin"), "1"), "--set", "uncaptured=skin")
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("skin", r.stderr)

    def test_capture_and_prepare_write_their_attributes(self):
        out = os.path.join(self.dir, "captured.bgeo.sc")
        r = run("capture", "--groom", os.path.join(self.inputs, "groom.bgeo.sc"),
                "--guides-rest", os.path.join(self.inputs, "guides_rest.bgeo.sc"), "--out", out)
        self.assertEqual(r.returncode, 0, r.stderr)
        names = {a["name"] for a in json.loads(run("info", "--json", out).stdout)["attributes"]}
        self.assertTrue({"guides", "weights", "capture_iteration", "id"} <= names)
        # The captured groom deforms exactly as capturing anew (only capture_iteration differs:
        # SPEC says an existing capture reports 0).
        points = []
        for name, groom in (("recap_a", os.path.join(self.inputs, "groom.bgeo.sc")), ("recap_b", out)):
            args = self.args(os.path.join(self.dir, name), "2")
            args[args.index("--groom") + 1] = groom
            args[args.index("--out") + 1] = os.path.join(self.dir, name, "groom.$F4.geo")
            self.assertEqual(run(*args).returncode, 0)
            with open(os.path.join(self.dir, name, "groom.0002.geo")) as f:
                doc = json.load(f)
            attributes = doc[doc.index("attributes") + 1]
            points.append(attributes[attributes.index("pointattributes") + 1])
        self.assertEqual(points[0], points[1])
        prepared = os.path.join(self.dir, "prepared.geo")
        r = run("prepare", "--groom", os.path.join(self.inputs, "groom.bgeo.sc"),
                "--skin", os.path.join(self.inputs, "skin_rest.obj"), "--out", prepared)
        self.assertEqual(r.returncode, 0, r.stderr)
        names = {a["name"] for a in json.loads(run("info", "--json", prepared).stdout)["attributes"]}
        self.assertTrue({"skinprim", "skinprimuv"} <= names)


class RealScenes(unittest.TestCase):
    """demo --scene: the real TressFX grooms, deformed from guides chosen from the fur."""

    def run_scene(self, name, *extra, default_data=False):
        """Runs `demo --scene name`: with --data DATA, or (default_data) with neither --data nor
        $HAIRDEFORM_DATA, from a folder outside the checkout, so the program must find data/ of
        its checkout itself."""
        if not os.path.isdir(os.path.join(DATA, "tressfx_" + name)):
            raise AssertionError(f"TEST DATA MISSING: {DATA}/tressfx_{name}")
        work = tempfile.mkdtemp(prefix="scene_")
        # A real scene's output is most of a gigabyte: removed when the test ends, pass or fail.
        self.addCleanup(shutil.rmtree, work, ignore_errors=True)
        out = os.path.join(work, name)
        env = dict(os.environ)
        env.pop("HAIRDEFORM_DATA", None)
        data_args = [] if default_data else ["--data", DATA]
        r = subprocess.run([HAIRDEFORM, "demo", "--scene", name, *data_args, "--out", out, *extra],
                           capture_output=True, text=True, timeout=600, cwd=work, env=env)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(out, "deviation.json")) as f:
            return out, json.load(f), r.stdout

    def test_ponytail_rigid_head_motion_keeps_the_shape_in_swing_modes(self):
        out, study, stdout = self.run_scene("ponytail", default_data=True)
        self.assertEqual((study["strands"], study["frames"]), (4933, 48))
        self.assertIn("swing_slide", stdout)
        modes = study["modes"]
        # The head moves rigidly, so every guide does: the swing modes keep each strand's shape
        # (SPEC: rigid guide motion moves the groom rigidly), translate cannot rotate strands.
        for mode in ("swing_pinned", "swing_slide"):
            self.assertLess(modes[mode]["shape"]["p95_relative_to_length"], 1e-4, mode)
        self.assertGreater(modes["translate"]["shape"]["p95_relative_to_length"], 0.05)
        self.assertTrue(os.path.exists(os.path.join(out, "fur.0048.bgeo.sc")))
        self.assertTrue(os.path.exists(os.path.join(out, "vtk", "fur.pvd")))

    def test_bear_walk_with_every_strand_a_guide_follows_the_skin(self):
        # The walk deforms the body non-rigidly; with every strand its own guide (moved with its
        # skin triangle), each deformed strand must be that strand moved rigidly with its own
        # triangle: the deformer adds nothing of its own (SPEC §2: a curve on a guide follows it).
        out, study, stdout = self.run_scene("bear", "--guides", "48113")
        self.assertEqual((study["strands"], study["guides"], study["frames"]), (48113, 48113, 41))
        for mode in ("translate", "swing_pinned", "swing_slide"):
            shape = study["modes"][mode]["shape"]
            self.assertLess(shape["p95_relative_to_length"], 1e-5, mode)
            self.assertLess(shape["max"], 1e-3, mode)  # the bear is about 260 units long
        self.assertTrue(os.path.exists(os.path.join(out, "fur.0041.bgeo.sc")))
        with open(os.path.join(out, "report.json")) as f:
            report = json.load(f)
        self.assertEqual(len(report["frames"]), 41)
        self.assertEqual(report["velocity"], "centred")

    def test_every_strand_a_guide_follows_its_skin(self):
        # With each strand its own guide, the deformed fur is the skin-rigid fur (shape to 1e-5
        # of the strand length): the study measures the deformer, not its own set-up.
        _, study, _ = self.run_scene("ponytail", "--guides", "4933")
        for mode in ("translate", "swing_pinned", "swing_slide"):
            self.assertLess(study["modes"][mode]["shape"]["p95_relative_to_length"], 1e-5, mode)


class Params(unittest.TestCase):
    def test_prints_every_key_with_its_default(self):
        r = run("params")
        self.assertEqual(r.returncode, 0, r.stderr)
        params = json.loads(r.stdout)
        # Every key of SPEC §10's table, no other.
        spec = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "docs", "SPEC.md")
        with open(spec, encoding="utf-8") as f:
            text = f.read()
        table = text[text.index("## 10. Parameters"):text.index("## 11. Command line")]
        keys = set()
        for line in table.splitlines():
            if line.startswith("| `"):
                cells = [c.strip() for c in line.strip("|").split("|")]
                keys.update(c.strip("`") for c in (cells[0], cells[4] if len(cells) > 4 else "") if c)
        self.assertEqual(set(params), keys)
        self.assertEqual(params["mode"], "swing_slide")
        self.assertEqual(params["max_guides"], 4)
        self.assertEqual(params["max_angle_relaxed"], 1.5708)
        self.assertEqual(params["debug_ids"], [])

    def test_overrides_and_files(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "p.json")
            with open(path, "w") as f:
                json.dump({"mode": "translate", "max_guides": 6}, f)
            r = run("params", "--params", path, "--set", "max_guides=8", "--set", "debug_ids=3,17")
            self.assertEqual(r.returncode, 0, r.stderr)
            params = json.loads(r.stdout)
            self.assertEqual((params["mode"], params["max_guides"], params["debug_ids"]), ("translate", 8, [3, 17]))
            with open(path, "w") as f:
                json.dump({"max_guidez": 6}, f)
            r = run("params", "--params", path)
            self.assertNotEqual(r.returncode, 0)
            self.assertIn("p.json", r.stderr)
            self.assertIn("'max_guidez'", r.stderr)

    def test_a_bad_parameter_exits_2_from_a_file_or_from_set(self):
        # SPEC §9: the same bad parameter, the same status, and the message names its source.
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "p.json")
            for key, value, text in (("max_guides", 0, "0"), ("tightening", 2, "2"), ("mode", "swing", "swing"),
                                     ("bogus", 1, "1"), ("use_twist", 3, "3")):
                with open(path, "w") as f:
                    json.dump({key: value}, f)
                from_file = run("params", "--params", path)
                from_set = run("params", "--set", f"{key}={text}")
                self.assertEqual((from_file.returncode, from_set.returncode), (2, 2), key)
                self.assertIn("p.json", from_file.stderr, key)
                self.assertIn(f"'{key}'", from_file.stderr, key)
                self.assertIn(f"--set {key}={text}", from_set.stderr, key)
                self.assertEqual(len(from_file.stderr.strip().splitlines()), 1, from_file.stderr)
            # A file that is not a JSON object is bad input, not a bad parameter.
            with open(path, "w") as f:
                f.write('{"radius": 1e309}')
            r = run("params", "--params", path)
            self.assertEqual(r.returncode, 1, r.stderr)
            self.assertIn("p.json", r.stderr)

    def test_usage_errors_exit_2(self):
        self.assertEqual(run("info").returncode, 2)
        self.assertEqual(run("no-such-command").returncode, 2)
        self.assertEqual(run("deform", "--groom", "g.bgeo.sc").returncode, 2)
        self.assertEqual(run("--help").returncode, 0)

    def test_out_of_range_names_the_key(self):
        for assignment, key in (("max_guides=0", "max_guides"), ("tightening=2", "tightening"),
                                ("mode=swing", "mode"), ("bogus=1", "bogus")):
            r = run("params", "--set", assignment)
            self.assertNotEqual(r.returncode, 0, assignment)
            self.assertIn(f"'{key}'", r.stderr, assignment)
            self.assertEqual(r.stdout, "", assignment)


if __name__ == "__main__":
    HAIRDEFORM, DATA = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0], "-v"])
