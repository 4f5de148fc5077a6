#!/usr/bin/python3
"""End-to-end checks of the hairdeform command line: output, exit status, and that errors are
one clear line naming the file and leave no file behind.

Usage: cli_test.py HAIRDEFORM SHARED_DIR
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

HAIRDEFORM = ""
SHARED = ""


def run(*args, cwd=None):
    return subprocess.run([HAIRDEFORM, *args], capture_output=True, text=True, cwd=cwd, timeout=120)


def fixture(name):
    path = os.path.join(SHARED, "fixtures/houdini", name)
    if not os.path.exists(path):
        raise AssertionError(f"SHARED TEST DATA MISSING: {path}")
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
        path = os.path.join(SHARED, "data/tressfx_bear/bear_body_walk_41f.pc2")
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


class Params(unittest.TestCase):
    def test_prints_every_key_with_its_default(self):
        r = run("params")
        self.assertEqual(r.returncode, 0, r.stderr)
        params = json.loads(r.stdout)
        self.assertEqual(len(params), 27)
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

    def test_out_of_range_names_the_key(self):
        for assignment, key in (("max_guides=0", "max_guides"), ("tightening=2", "tightening"),
                                ("mode=swing", "mode"), ("bogus=1", "bogus")):
            r = run("params", "--set", assignment)
            self.assertNotEqual(r.returncode, 0, assignment)
            self.assertIn(f"'{key}'", r.stderr, assignment)
            self.assertEqual(r.stdout, "", assignment)


if __name__ == "__main__":
    HAIRDEFORM, SHARED = sys.argv[1], sys.argv[2]
    unittest.main(argv=[sys.argv[0], "-v"])
