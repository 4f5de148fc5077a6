"""Every message for bad input is one clean line (ctest reliability.messages).

Mutates real files of every format hairdeform reads -- the Houdini fixtures in data/ and
.geo/.bgeo/.usda/.obj converted from them by the tool itself, the TressFX data, small cyHair
and PC2 files written here, parameter files -- and runs `hairdeform info` (or `params
--params`) on each, and `convert` to .bgeo on each geometry file `info` read. Whatever the
damage, the run succeeds or fails with: exit status 1 or 2;
one line on stderr that starts with "error: ", names the file, holds only printable ASCII, is
at most 300 characters beyond the file's path, and carries no library text (`json.exception`,
`what():`, `std::`). Nothing hangs (10 s per run); a failed convert leaves no file.

Usage: messages_test.py HAIRDEFORM DATA_DIR [--cases N]  (N mutations per format, default 120)
"""
import concurrent.futures
import os
import random
import re
import struct
import subprocess
import sys
import tempfile
import unittest

from message_form import LIBRARY_TEXT, problem_with

HAIRDEFORM = DATA = None
CASES = 120


def read(path):
    with open(path, "rb") as f:
        return f.read()


def run(*args, timeout=10):
    return subprocess.run([HAIRDEFORM, *args], capture_output=True, timeout=timeout)


def cyhair_file(strands=6, segments=3):
    """A cyHair file with segment counts, points, thickness and colour (flags 1|2|4|16)."""
    counts = [segments + (s % 2) for s in range(strands)]
    points = sum(c + 1 for c in counts)
    header = b"HAIR" + struct.pack("<IIIIfff", strands, points, 1 | 2 | 4 | 16, segments, 0.1, 1.0,
                                   0.0) + struct.pack("<fff", 1, 1, 1)
    header += b"\0" * (128 - len(header))
    body = struct.pack("<%dH" % strands, *counts)
    body += struct.pack("<%df" % (3 * points), *[0.1 * i for i in range(3 * points)])
    body += struct.pack("<%df" % points, *[0.05] * points)
    body += struct.pack("<%df" % (3 * points), *[0.5] * (3 * points))
    return header + body


def pc2_file(points=20, samples=4):
    header = b"POINTCACHE2\0" + struct.pack("<iiffi", 1, points, 1.0, 1.0, samples)
    return header + struct.pack("<%df" % (3 * points * samples),
                                *[0.01 * i for i in range(3 * points * samples)])


NUMBER = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")
HUGE = [b"1e309", b"-1e309", b"nan", b"NaN", b"inf", b"-1", b"2147483648", b"4294967296",
        b"9223372036854775808", b"-2147483649", b"1e30", b"0"]


def mutate(data, rng, text):
    """One damaged copy of `data`: truncation, bit flips, byte runs, inserted or deleted bytes,
    and for text formats numbers made huge / negative / NaN and brackets inserted or removed."""
    b = bytearray(data)
    kinds = ["truncate", "flip", "run", "insert", "delete"]
    if text:
        kinds += ["number", "number", "brackets", "line"]
    kind = rng.choice(kinds)
    n = len(b)
    at = rng.randrange(max(n, 1))
    if kind == "truncate":
        del b[rng.randrange(n):]
    elif kind == "flip":
        for _ in range(rng.choice([1, 1, 2, 8])):
            i = rng.randrange(n)
            b[i] ^= 1 << rng.randrange(8)
    elif kind == "run":
        value = rng.choice([0, 0xFF, 0x7F, 0x80, ord("9"), ord("["), ord("(")])
        length = rng.choice([4, 16, 256, 4096])
        b[at:at + length] = bytes([value]) * length
    elif kind == "insert":
        b[at:at] = bytes(rng.randrange(256) for _ in range(rng.choice([1, 3, 64])))
    elif kind == "delete":
        del b[at:at + rng.choice([1, 3, 64])]
    elif kind == "number":
        matches = list(NUMBER.finditer(bytes(b)))
        if matches:
            m = rng.choice(matches)
            b[m.start():m.end()] = rng.choice(HUGE)
    elif kind == "brackets":
        ch = rng.choice([b"[", b"]", b"{", b"}", b"(", b")", b'"', b","])
        b[at:at] = ch * rng.choice([1, 2, 300, 100000])
    elif kind == "line":
        b[at:at] = rng.choice([b"\n", b"x" * 200000, bytes(range(1, 32)), "é\u2028".encode()])
    return bytes(b)


class Messages(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="hairdeform_messages_")
        cls.dir = cls.tmp.name
        seeds = {}
        houdini = os.path.join(DATA, "houdini")
        fixtures = sorted(f for f in os.listdir(houdini) if f.endswith(".bgeo.sc"))
        # Small fixtures only, so each run is quick: the three smallest that hold curves or polygons.
        fixtures.sort(key=lambda f: os.path.getsize(os.path.join(houdini, f)))
        picked = fixtures[:3]
        for f in picked:
            src = os.path.join(houdini, f)
            seeds.setdefault(".bgeo.sc", []).append(read(src))
            for ext in (".geo", ".bgeo", ".usda", ".obj"):
                out = os.path.join(cls.dir, "seed" + ext)
                r = run("convert", src, out)
                if r.returncode == 0:
                    seeds.setdefault(ext, []).append(read(out))
        ratboy = os.path.join(DATA, "tressfx_ratboy")
        seeds[".tfx"] = [read(os.path.join(ratboy, "Ratboy_mohawk.tfx"))[:200000]]
        seeds[".tfxmesh"] = [read(os.path.join(ratboy, "Ratboy_body.tfxmesh"))]
        seeds[".hair"] = [cyhair_file()]
        seeds[".pc2"] = [pc2_file()]
        params = run("params").stdout
        seeds[".json"] = [params, b'{"mode": "swing_pinned", "debug_ids": [1, 2, 3], "radius": 0.5}']
        cls.seeds = seeds

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def check_format(self, ext):
        seeds = self.seeds.get(ext)
        self.assertTrue(seeds, "no seed for " + ext)
        rng = random.Random(ext)
        text = ext in (".geo", ".usda", ".obj", ".json")
        cases = []
        for i in range(CASES):
            path = os.path.join(self.dir, "m%03d%s" % (i, ext))
            with open(path, "wb") as f:
                f.write(mutate(rng.choice(seeds), rng, text))
            cases.append(path)

        def form(r, path):
            return problem_with(r.returncode, r.stderr, path)

        def one(path):
            args = ("params", "--params", path) if ext == ".json" else ("info", path)
            try:
                r = run(*args)
            except subprocess.TimeoutExpired:
                return path, "hung (over 10 s)"
            if r.returncode != 0:
                return path, form(r, path)
            if ext in (".json", ".pc2"):
                return path, None
            # Read: converting it must work too, or fail in the same form, leaving no file.
            out = path + ".out.bgeo"
            try:
                r = run("convert", path, out)
            except subprocess.TimeoutExpired:
                return path, "convert hung (over 10 s)"
            if r.returncode == 0:
                os.remove(out)
                return path, None
            if os.path.exists(out):
                return path, "convert failed and left " + out
            why = form(r, path)
            return path, why and "convert: " + why

        with concurrent.futures.ThreadPoolExecutor(max_workers=os.cpu_count() or 2) as pool:
            problems = [(p, why) for p, why in pool.map(one, cases) if why]
        for path in cases:
            os.remove(path)
        self.assertEqual([f for f in os.listdir(self.dir) if ".tmp" in f], [])
        report = os.environ.get("HAIR_MESSAGES_REPORT")
        if report:
            with open(report, "a") as f:
                for p, why in problems:
                    f.write("%s\t%s\n" % (ext, why))
        self.assertEqual(len(problems), 0, "%d of %d %s cases:\n%s" % (
            len(problems), CASES, ext, "\n".join(why for _, why in problems[:10])))


for _ext in (".geo", ".bgeo", ".bgeo.sc", ".usda", ".obj", ".tfx", ".tfxmesh", ".hair", ".pc2",
             ".json"):
    setattr(Messages, "test_" + _ext.strip(".").replace(".", "_"),
            lambda self, e=_ext: self.check_format(e))

if __name__ == "__main__":
    HAIRDEFORM, DATA = sys.argv[1], sys.argv[2]
    if "--cases" in sys.argv:
        CASES = int(sys.argv[sys.argv.index("--cases") + 1])
    unittest.main(argv=[sys.argv[0]])
