#!/usr/bin/env bash
# Installs every system package hairdeform needs to build, test and run on Debian 12, and the
# Python environment of the real-client checks (.venv: usd-core and OpenEXR from PyPI, pinned).
# Idempotent: when everything is present it only runs dpkg queries and one import, and returns
# in about a second. Needs root (or sudo) only when a system package is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config clang-format
  libeigen3-dev libnanoflann-dev libtbb-dev
  libvtk9-dev libopenmpi-dev libopenexr-dev libblosc-dev liblz4-dev libzstd-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libssl-dev
  python3 python3-dev python3-numpy python3-vtk9 python3-venv
  xvfb xauth
  munge slurmctld slurmd slurm-client
  clang libclang-rt-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

setup_venv() {
  # The USD, OpenEXR and Alembic Python packages the ctest checks use as independent clients,
  # and openjd-cli (runs the Open Job Description template, jobs/, locally);
  # nanobind (the Python module's bindings), pytest (its tests) and Blender as a module (bpy, the
  # add-on's tests; it needs Python 3.11, Debian 12's). bpy is looked up, not imported: importing
  # it takes a second.
  local venv
  venv="$(cd "$(dirname "$0")/.." && pwd)/.venv"
  if [ -x "$venv/bin/python" ] && "$venv/bin/python" -c "import importlib.util, pxr.UsdValidation, OpenEXR, alembic3d, numpy, nanobind, pytest, openjd.cli; assert importlib.util.find_spec('bpy')" 2>/dev/null; then
    return 0
  fi
  echo "setup: creating $venv (usd-core, OpenEXR, alembic3d, nanobind, pytest, bpy, openjd-cli)" >&2
  /usr/bin/python3 -m venv "$venv"
  "$venv/bin/pip" install -q --disable-pip-version-check usd-core==25.8 OpenEXR==3.5.3 numpy==1.26.4 \
    alembic3d==1.8.12.1 nanobind==3.1.0 pytest==8.3.4 bpy==5.0.1 openjd-cli==0.8.0
}

if [ ${#missing[@]} -eq 0 ]; then
  setup_venv
  exit 0
fi

echo "setup: installing ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root to install: ${missing[*]}" >&2; exit 1; }
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "setup: done" >&2
setup_venv
