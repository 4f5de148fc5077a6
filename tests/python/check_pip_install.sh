#!/usr/bin/env bash
# ctest python.pip_install: `pip install .` of the repository into a fresh venv gives a module
# whose tests pass, imported from that venv (not from the build tree).
# Usage: check_pip_install.sh SOURCE_DIR HAIRDEFORM_CLI WORK_DIR
set -euo pipefail
source_dir="$1"; cli="$2"; work="$3"
rm -rf "$work"
/usr/bin/python3 -m venv "$work/venv"
"$work/venv/bin/pip" install -q --disable-pip-version-check "$source_dir" pytest==8.3.4 numpy==1.26.4
cd "$work"
"$work/venv/bin/python" -c "
import sys, hairdeform
assert hairdeform.__file__.startswith(sys.prefix), hairdeform.__file__
print('installed:', hairdeform.__file__)"
unset PYTHONPATH
HAIRDEFORM_CLI="$cli" "$work/venv/bin/python" -m pytest -q -p no:cacheprovider \
  "$source_dir/python/tests" --basetemp="$work/pytest"
