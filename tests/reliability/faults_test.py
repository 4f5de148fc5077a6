"""Faults survived, nothing lost (ctest reliability.faults).

On a small demo shot: a full disk and a file-size limit while writing, address-space limits
(out of memory), the process killed (SIGTERM, SIGKILL) in the middle of a sequence, an input
frame that becomes unreadable or vanishes mid-run, and four runs writing the same folder at once. Each ends in one clean line naming what failed (or, for a kill, in files
that are each complete), and a rerun completes the shot with the bytes one clean run writes.

The full disk is a 4 MB tmpfs the test mounts (it needs root, as CI runs; without it the test
fails saying so).

Usage: faults_test.py HAIRDEFORM
"""
import os
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

HAIRDEFORM = None
FRAMES = 8


def run(*args, preexec=None, timeout=300):
    return subprocess.run([HAIRDEFORM, *args], capture_output=True, text=True, timeout=timeout,
                          preexec_fn=preexec)


def read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


class Faults(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="hairdeform_faults_")
        cls.dir = cls.tmp.name
        r = run("demo", "--inputs-only", "--curves", "3000", "--frames", str(FRAMES),
                "--out", os.path.join(cls.dir, "demo"))
        assert r.returncode == 0, r.stderr
        cls.inputs = os.path.join(cls.dir, "demo", "inputs")
        # The reference: one clean run of the whole shot.
        cls.clean = os.path.join(cls.dir, "clean")
        r = run(*cls.args(cls.clean))
        assert r.returncode == 0, r.stderr

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    @classmethod
    def args(cls, out, *extra, guides=None, frames="1-%d" % FRAMES, name="groom.$F4.bgeo.sc"):
        i = cls.inputs
        return ["deform", "--groom", os.path.join(i, "groom.bgeo.sc"),
                "--guides-rest", os.path.join(i, "guides_rest.bgeo.sc"),
                "--guides-anim", guides or os.path.join(i, "guides_anim.$F4.bgeo.sc"),
                "--frames", frames, "--out", os.path.join(out, name), *extra]

    def frame_name(self, f):
        return "groom.%04d.bgeo.sc" % f

    def assert_one_clean_line(self, r, *needles):
        self.assertIn(r.returncode, (1, 2), r.stderr)
        lines = r.stderr.strip().splitlines()
        errors = [l for l in lines if l.startswith("error: ")]
        self.assertEqual(len(errors), 1, r.stderr)
        self.assertEqual(errors[0], lines[-1], r.stderr)
        for n in needles:
            self.assertIn(n, errors[0])
        for bad in ("what()", "std::", "terminate called", "bad_alloc"):
            self.assertNotIn(bad, r.stderr)

    def assert_complete_frames(self, out):
        """Every output under a frame's name is byte for byte the clean run's frame."""
        names = sorted(n for n in os.listdir(out) if ".tmp" not in n)
        for n in names:
            self.assertEqual(read_bytes(os.path.join(out, n)), read_bytes(os.path.join(self.clean, n)), n)
        return names

    def assert_rerun_completes(self, out, *extra):
        r = run(*self.args(out, *extra))
        self.assertEqual(r.returncode, 0, r.stderr)
        for f in range(1, FRAMES + 1):
            n = self.frame_name(f)
            self.assertEqual(read_bytes(os.path.join(out, n)), read_bytes(os.path.join(self.clean, n)), n)

    def test_disk_full_names_the_output_and_keeps_the_earlier_frames(self):
        frame_size = os.path.getsize(os.path.join(self.clean, self.frame_name(1)))
        mount = os.path.join(self.dir, "small_disk")
        os.makedirs(mount)
        size_kb = (frame_size * 5 // 2) // 1024  # room for two frames and a half
        m = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=%dk" % size_kb, "tmpfs", mount],
                           capture_output=True, text=True)
        self.assertEqual(m.returncode, 0, "cannot mount a small tmpfs (needs root): " + m.stderr)
        try:
            r = run(*self.args(mount))
            self.assert_one_clean_line(r, "groom.0003.bgeo.sc", "No space left on device")
            self.assertEqual(r.returncode, 1)
            # Frames 1 and 2 are complete and the clean run's; nothing else is there.
            self.assertEqual(self.assert_complete_frames(mount), [self.frame_name(1), self.frame_name(2)])
            self.assertEqual(sorted(os.listdir(mount)), [self.frame_name(1), self.frame_name(2)])
        finally:
            subprocess.run(["umount", mount], check=True)

    def test_file_size_limit_names_the_output_and_leaves_no_file(self):
        out = os.path.join(self.dir, "fsize")

        def limit():
            resource.setrlimit(resource.RLIMIT_FSIZE, (64 * 1024, 64 * 1024))
            signal.signal(signal.SIGXFSZ, signal.SIG_IGN)

        r = run(*self.args(out), preexec=limit)
        self.assert_one_clean_line(r, "groom.0001.bgeo.sc", "File too large")
        self.assertEqual(os.listdir(out) if os.path.exists(out) else [], [])
        self.assert_rerun_completes(out)

    def test_out_of_memory_is_one_line_naming_what_ran_out(self):
        """Address-space limits (ulimit -v) from the least the program starts with to what the
        shot needs: each run completes the shot with the clean run's bytes, or exits 1 with one
        line saying what it was doing when memory ran out; never a signal, never a file left.
        On one thread and on four (threads allocate beside one another, each with its
        compression scratch)."""
        def limited(kb):
            def set_limit():
                resource.setrlimit(resource.RLIMIT_AS, (kb * 1024, kb * 1024))
            return set_limit

        def least(works, low, high):
            """The least limit in KiB (to 1 MiB) at which works(kb) holds; works(high) must."""
            self.assertTrue(works(high))
            while high - low > 1024:
                mid = (low + high) // 2
                if works(mid):
                    high = mid
                else:
                    low = mid
            return high

        starts = least(lambda kb: run("--version", preexec=limited(kb)).returncode == 0,
                       8 * 1024, 8 * 1024 * 1024)
        for threads in ("1", "4"):
            with self.subTest(threads=threads):
                out = os.path.join(self.dir, "oom_probe_" + threads)
                completes = least(
                    lambda kb: run("--threads", threads, *self.args(out),
                                   preexec=limited(kb)).returncode == 0,
                    starts, 8 * 1024 * 1024)
                shutil.rmtree(out)
                steps = 24
                seen = set()
                for k in range(steps):
                    kb = starts + (completes - starts) * k // steps
                    out = os.path.join(self.dir, "oom_%s_%d" % (threads, k))
                    r = run("--threads", threads, *self.args(out), preexec=limited(kb))
                    self.assertIn(r.returncode, (0, 1), "ulimit -v %d: %s" % (kb, r.stderr))
                    written = sorted(os.listdir(out)) if os.path.exists(out) else []
                    self.assertEqual([n for n in written if ".tmp" in n], [], "ulimit -v %d" % kb)
                    if r.returncode == 1:
                        self.assert_one_clean_line(r, "out of memory ", "ulimit -v")
                        seen.add(r.stderr.strip().splitlines()[-1].split(";")[0])
                    self.assert_complete_frames(out) if written else None
                # The sweep ran out of memory in several places (reading, capturing, cooking,
                # writing).
                self.assertGreaterEqual(len(seen), 3, "\n".join(sorted(seen)))

    def kill_midway(self, out, sig):
        """Starts the shot on one thread and sends `sig` while a frame is being written, once
        two frames are complete."""
        p = subprocess.Popen([HAIRDEFORM, "--threads", "1", *self.args(out)],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        deadline = time.time() + 120
        while time.time() < deadline:
            names = os.listdir(out) if os.path.exists(out) else []
            done = [n for n in names if ".tmp" not in n]
            if len(done) >= 2 and len(done) < len(names):
                break
            time.sleep(0.001)
        os.kill(p.pid, sig)
        p.wait(timeout=60)
        self.assertEqual(p.returncode, -sig)
        names = self.assert_complete_frames(out)
        self.assertLess(len(names), FRAMES, "the run ended before the signal")
        return names

    def test_sigterm_leaves_only_complete_files_and_a_rerun_completes_the_shot(self):
        out = os.path.join(self.dir, "term")
        self.kill_midway(out, signal.SIGTERM)
        # The handler removed the temporary files of the writes in progress.
        self.assertEqual([n for n in os.listdir(out) if ".tmp" in n], [])
        self.assert_rerun_completes(out, "--skip-existing")

    def test_sigkill_leaves_complete_files_and_reruns_complete_the_shot(self):
        out = os.path.join(self.dir, "kill")
        self.kill_midway(out, signal.SIGKILL)
        # SIGKILL cannot be handled: the write in progress leaves its temporary file.
        self.assertEqual(len([n for n in os.listdir(out) if ".tmp" in n]), 1)
        copy = os.path.join(self.dir, "kill_copy")
        shutil.copytree(out, copy)
        # With --skip-existing or without it, the shot completes with the clean run's bytes.
        self.assert_rerun_completes(out, "--skip-existing")
        self.assert_rerun_completes(copy)

    def test_an_input_frame_that_goes_away_mid_run_is_named(self):
        for how in ("unreadable", "deleted"):
            with self.subTest(how=how):
                anim = os.path.join(self.dir, "anim_" + how)
                shutil.copytree(self.inputs, anim)
                victim = os.path.join(anim, "guides_anim.0005.bgeo.sc")
                out = os.path.join(self.dir, "gone_" + how)
                p = subprocess.Popen([HAIRDEFORM, "--threads", "1",
                                      *self.args(out, guides=os.path.join(anim, "guides_anim.$F4.bgeo.sc"))],
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                while not os.path.exists(os.path.join(out, self.frame_name(1))) and p.poll() is None:
                    time.sleep(0.005)
                if how == "deleted":
                    os.remove(victim)
                elif os.geteuid() == 0:
                    # root reads a mode-0 file anyway: a folder in its place cannot be read.
                    os.remove(victim)
                    os.mkdir(victim)
                else:
                    os.chmod(victim, 0)
                _, err = p.communicate(timeout=120)
                r = subprocess.CompletedProcess(p.args, p.returncode, "", err)
                self.assert_one_clean_line(r, "guides_anim.0005.bgeo.sc")
                self.assertEqual(p.returncode, 1)
                names = self.assert_complete_frames(out)
                self.assertEqual(names, [self.frame_name(f) for f in range(1, 5)])

    def test_four_concurrent_runs_into_one_folder_write_identical_files(self):
        out = os.path.join(self.dir, "concurrent")
        procs = [subprocess.Popen([HAIRDEFORM, "--threads", "1", *self.args(out)],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
                 for _ in range(4)]
        for p in procs:
            _, err = p.communicate(timeout=600)
            self.assertEqual(p.returncode, 0, err)
        self.assertEqual(sorted(os.listdir(out)), [self.frame_name(f) for f in range(1, FRAMES + 1)])
        self.assert_complete_frames(out)


if __name__ == "__main__":
    HAIRDEFORM = sys.argv[1]
    unittest.main(argv=[sys.argv[0]])
