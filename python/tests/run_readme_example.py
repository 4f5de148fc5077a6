"""Runs the README's Python example (the block after its marker) on fresh demo inputs.

usage: run_readme_example.py README.md HAIRDEFORM_CLI WORK_DIR
"""

import os
import re
import shutil
import subprocess
import sys

import numpy as np

import hairdeform as hd


def main():
    readme, cli, work = sys.argv[1:4]
    text = open(readme, encoding="utf-8").read()
    match = re.search(r"<!-- README python example[^\n]*-->\n```python\n(.*?)```", text, re.S)
    if match is None:
        sys.exit(f"{readme}: no Python example after the marker")
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    subprocess.run([cli, "demo", "--curves", "2000", "--frames", "3", "--out",
                    os.path.join(work, "out", "demo")], check=True, capture_output=True)
    os.chdir(work)
    scope = {}
    exec(compile(match.group(1), readme + " (Python example)", "exec"), scope)
    # What it wrote is what it cooked: the last frame's file holds cook_into's points.
    written = hd.read("groom_py.0003.bgeo.sc")
    assert np.array_equal(written.positions, scope["points"]), "file and cook_into differ"
    print("README example ran:", ", ".join(sorted(f for f in os.listdir(".") if f.endswith(".sc"))))


if __name__ == "__main__":
    main()
