#!/usr/bin/env bash
# Mesh subdivision and simplification peers on the shared meshes, one command from a clean clone:
#   benches/peers/mesh/run.sh [peers.py args: --json --repeat N --tasks loop,catmull-clark,simplify
#                              --tools ... --samples N --no-distances --keep DIR]
#   (REPEAT=5 runs per median, SAMPLES=200000 points per surface, LUXEL_SHARED_DATA=dir with meshes/,
#    LUXEL=path to the luxel binary, default target/release/luxel)
# Creates or updates benches/peers/.venv (benches/peers/setup.sh), installs the peers of
# benches/peers/mesh/requirements.txt into it when they do not import, plus the Debian packages
# they need when run as root (libusb-1.0-0 for open3d, libgl1 for pymeshlab, g++ to build
# meshoptimizer's sdist), then runs peers.py, which prints the machine and a markdown table
# (or JSON lines with --json). Takes about 15 minutes on 2 cores with the defaults.
# luxel is one of the tools: when it is selected (no --tools, or --tools naming it) and $LUXEL is
# unset, target/release/luxel is built with `cargo build --release` if it is missing.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
# A relative $LUXEL is relative to the caller's directory.
if [ -n "${LUXEL:-}" ] && [[ "$LUXEL" != /* ]]; then LUXEL="$PWD/$LUXEL"; fi
cd "$root"
meshes="${LUXEL_SHARED_DATA:-$root/../shared/data}/meshes"
for m in stanford-bunny.obj ogre.obj spot-quadrangulated.obj; do
    [ -f "$meshes/$m" ] || { echo "run.sh: $meshes/$m not found (set LUXEL_SHARED_DATA)" >&2; exit 1; }
done
py="benches/peers/.venv/bin/python"
req="benches/peers/mesh/requirements.txt"

is_root() { [ "$(id -u)" = 0 ]; }
# apt_need SONAME PACKAGE: install PACKAGE when the shared library SONAME is missing.
apt_need() {
    ldconfig -p 2>/dev/null | grep -q "$1" && return 0
    if is_root && command -v apt-get >/dev/null; then
        echo "run.sh: installing $2 (for $1)" >&2
        apt-get install -y "$2" >/dev/null 2>&1 \
            || { apt-get update >/dev/null && apt-get install -y "$2" >/dev/null; }
    else
        echo "run.sh: $1 is missing; install it with: sudo apt-get install -y $2" >&2
        return 1
    fi
}

apt_need 'libusb-1\.0\.so\.0' libusb-1.0-0   # open3d (setup.sh checks it too)
benches/peers/setup.sh
check='import igl, pymeshlab, fast_simplification, meshoptimizer, point_cloud_utils, trimesh, open3d
from pyOpenSubdiv.pysubdivision import pysubdivide'
apt_need 'libGL\.so\.1' libgl1               # pymeshlab links the system libGL
if ! "$py" -c "$check" 2>/dev/null; then
    # meshoptimizer is an sdist: pip compiles it.
    if ! command -v c++ >/dev/null; then
        if is_root && command -v apt-get >/dev/null; then
            echo "run.sh: installing g++ (to build meshoptimizer)" >&2
            apt-get install -y g++ >/dev/null 2>&1 || { apt-get update >/dev/null && apt-get install -y g++ >/dev/null; }
        else
            echo "run.sh: no C++ compiler to build meshoptimizer; install one: sudo apt-get install -y g++" >&2
            exit 1
        fi
    fi
    "$py" -m pip install --disable-pip-version-check -q -r "$req"
    "$py" -c "$check"
fi

# luxel's binary: built only when it is wanted and missing.
want_luxel=1
unset sel_tools
prev=
for a in "$@"; do
    if [[ "$a" == --tools=* ]]; then
        sel_tools="${a#--tools=}"
    elif [ "$prev" = --tools ]; then
        sel_tools="$a"
    fi
    prev="$a"
done
if [ -n "${sel_tools+x}" ] && [[ ",$sel_tools," != *,luxel,* ]]; then want_luxel=0; fi
if [ "$want_luxel" = 1 ]; then
    if [ -n "${LUXEL:-}" ]; then
        [ -x "$LUXEL" ] || { echo "run.sh: LUXEL=$LUXEL is not an executable file" >&2; exit 1; }
    else
        LUXEL="$root/target/release/luxel"
        if [ ! -x "$LUXEL" ]; then
            echo "run.sh: building $LUXEL (cargo build --release)" >&2
            cargo build --release -q
        fi
    fi
    export LUXEL
fi
exec "$py" benches/peers/mesh/peers.py "$@"
