"""Adversarial inputs for every reader (ctest reliability.adversarial).

Files built to find recursion, unbounded allocation and quadratic work: a 100 MB line, 10^6
nested brackets, counts of 2^31 that the file cannot hold, for every format that has such a
construct. Each run of `hairdeform info` (or `params --params`) must end within the time limit
(a hang guard, not a speed test) in success or one clean line (message_form), and its peak
memory may not exceed what the program starts with, plus 64 MB, plus 8 bytes per byte of the
file. (.bgeo shares the .geo reader's checks after its JSON is decoded.)

Usage: adversarial_test.py HAIRDEFORM
"""
import os
import struct
import subprocess
import sys
import tempfile
import threading
import unittest

from message_form import problem_with

HAIRDEFORM = None
MB = 1000 * 1000
LINE = 100 * MB
DEPTH = 1000 * 1000
COUNT = 2 ** 31


def write(path, *parts):
    """Writes the parts (bytes, or (bytes, times) to repeat) without holding the whole file."""
    with open(path, "wb") as f:
        for part in parts:
            if isinstance(part, tuple):
                chunk, times = part
                block = chunk * max(1, (1 << 20) // len(chunk))
                per_block = len(block) // len(chunk)
                full, rest = divmod(times, per_block)
                for _ in range(full):
                    f.write(block)
                f.write(chunk * rest)
            else:
                f.write(part)


def measure(args, timeout=300):
    """(exit code, stderr bytes, peak RSS in bytes) of one hairdeform run; killed after
    `timeout` seconds (a hang)."""
    with tempfile.TemporaryFile() as err:
        p = subprocess.Popen([HAIRDEFORM, *args], stdout=subprocess.DEVNULL, stderr=err)
        timer = threading.Timer(timeout, p.kill)
        timer.start()
        try:
            _, status, usage = os.wait4(p.pid, 0)
        finally:
            timer.cancel()
        p.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        return p.returncode, err.read(), usage.ru_maxrss * 1024


def case_file(name, directory):
    """Writes the adversarial file `name` into `directory`; returns its path."""
    path = os.path.join(directory, name)
    if name == "long_line.geo":        # one JSON array of 50 M numbers on one line
        write(path, b"[", (b"0,", LINE // 2), b"0]")
    elif name == "long_string.geo":    # a 100 MB string
        write(path, b'["fileversion","', (b"a", LINE), b'"]')
    elif name == "deep.geo":
        write(path, (b"[", DEPTH))
    elif name == "huge_count.geo":
        write(path, b'["fileversion","19.0","pointcount",%d,"vertexcount",0,"primitivecount",0,'
                    b'"topology",["pointref",["indices",[]]],"attributes",["pointattributes",[]]]'
              % COUNT)
    elif name == "long_line.usda":     # 12.5 M points on one line
        write(path, b'#usda 1.0\ndef BasisCurves "c" {\n    int[] curveVertexCounts = [2]\n'
                    b"    point3f[] points = [", (b"(0,0,0),", LINE // 8), b"(0,0,0)]\n}\n")
    elif name == "deep_tuples.usda":
        write(path, b'#usda 1.0\ndef "a" {\n    custom float x = ', (b"(", DEPTH), b"\n}\n")
    elif name == "deep_prims.usda":
        write(path, b"#usda 1.0\n", (b'def "a" {\n', DEPTH))
    elif name == "huge_count.usda":
        write(path, b'#usda 1.0\ndef BasisCurves "c" {\n    int[] curveVertexCounts = [%d]\n'
                    b"    point3f[] points = [(0,0,0), (1,1,1)]\n}\n" % COUNT)
    elif name == "long_line.obj":      # one vertex line of 50 M numbers
        write(path, b"v", (b" 1", LINE // 2), b"\n")
    elif name == "many_faces.obj":     # one face of 25 M corners
        write(path, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf", (b" 1", LINE // 2), b"\n")
    elif name == "long_line.tfxmesh":
        write(path, b"numOfBones 1\n", (b"x", LINE), b"\n")
    elif name == "huge_count.tfxmesh":  # a count the file's 100 MB of lines cannot hold
        write(path, b"numOfBones 0\nnumOfVertices 90000000\n", (b"\n", LINE))
    elif name == "huge_count.tfx":
        write(path, struct.pack("<fII", 4.0, COUNT, 16), bytes(256))
    elif name == "huge_count.hair":
        header = b"HAIR" + struct.pack("<IIIIfff", 1, COUNT, 2, 1, 0.1, 1.0, 0.0)
        write(path, header + bytes(128 - len(header)), bytes(64))
    elif name == "huge_count.pc2":
        write(path, b"POINTCACHE2\0" + struct.pack("<iiffi", 1, COUNT - 1, 1.0, 1.0, 1), bytes(64))
    elif name == "long_string.json":
        write(path, b'{"mode": "', (b"a", LINE), b'"}')
    elif name == "deep.json":
        write(path, (b"[", DEPTH))
    elif name == "long_array.json":
        write(path, b'{"debug_ids": [', (b"1,", LINE // 2), b"1]}")
    else:
        raise ValueError(name)
    return path


CASES = ["long_line.geo", "long_string.geo", "deep.geo", "huge_count.geo",
         "long_line.usda", "deep_tuples.usda", "deep_prims.usda", "huge_count.usda",
         "long_line.obj", "many_faces.obj", "long_line.tfxmesh", "huge_count.tfxmesh",
         "huge_count.tfx", "huge_count.hair", "huge_count.pc2", "long_string.json", "deep.json",
         "long_array.json"]


class Adversarial(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="hairdeform_adversarial_")
        _, _, cls.baseline = measure(["--version"])

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check(self, name):
        path = case_file(name, self.tmp.name)
        size = os.path.getsize(path)
        args = ["params", "--params", path] if name.endswith(".json") else ["info", path]
        try:
            code, err, rss = measure(args)
        finally:
            os.remove(path)
        if code != 0:
            why = problem_with(code, err, path)
            self.assertIsNone(why, name + ": " + str(why))
        limit = self.baseline + 64 * MB + 8 * size
        self.assertLessEqual(rss, limit, "%s: peak memory %.0f MB for a %.0f MB file (limit %.0f MB)"
                             % (name, rss / MB, size / MB, limit / MB))
        print("%-20s %7.1f MB file  exit %d  peak %6.0f MB  %s" % (
            name, size / MB, code, rss / MB, err.decode(errors="replace").strip()[:100]),
            file=sys.stderr)


for _name in CASES:
    setattr(Adversarial, "test_" + _name.replace(".", "_"),
            lambda self, n=_name: self.check(n))

if __name__ == "__main__":
    HAIRDEFORM = sys.argv[1]
    unittest.main(argv=[sys.argv[0]])
