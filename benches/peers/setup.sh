#!/usr/bin/env bash
# Create benches/peers/.venv with the peer libraries of benches/peers/requirements.txt.
# Idempotent: a second run with the same requirements.txt checks the imports and returns.
#   benches/peers/setup.sh            (PYTHON=python3.11 benches/peers/setup.sh to pick one)
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
venv="$here/.venv"
req="$here/requirements.txt"
py="${PYTHON:-python3}"
stamp="$venv/.requirements.sha256"

die() { echo "setup.sh: $*" >&2; exit 1; }

is_root() { [ "$(id -u)" = 0 ]; }

# Open3D's wheel links libusb-1.0.so.0, which Debian does not install by default.
if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1\.0\.so\.0'; then
    if is_root && command -v apt-get >/dev/null; then
        echo "setup.sh: installing libusb-1.0-0 (needed by open3d)" >&2
        apt-get install -y libusb-1.0-0 >/dev/null 2>&1 \
            || { apt-get update >/dev/null && apt-get install -y libusb-1.0-0 >/dev/null; } \
            || die "could not install libusb-1.0-0; run: sudo apt-get update && sudo apt-get install -y libusb-1.0-0"
    else
        die "open3d needs libusb-1.0.so.0; install it with: sudo apt-get install -y libusb-1.0-0"
    fi
fi

command -v "$py" >/dev/null || die "no $py on PATH (set PYTHON=/path/to/python3.11 or newer)"
"$py" -c 'import sys; sys.exit(sys.version_info < (3, 11))' \
    || die "$py is $("$py" -V 2>&1); numpy 2.4 needs Python 3.11 or newer (set PYTHON=...)"

want="$(sha256sum "$req" | cut -d' ' -f1)"
check='import numpy, embreex.rtcore_scene, embreex.mesh_construction, open3d'
if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ] \
        && "$venv/bin/python" -c "$check" 2>/dev/null; then
    echo "setup.sh: $venv is up to date" >&2
    exit 0
fi

if [ ! -x "$venv/bin/python" ]; then
    if ! "$py" -m venv "$venv" 2>/dev/null; then
        rm -rf "$venv"
        # Debian's python3 ships venv/ensurepip separately (python3-venv).
        pyv="$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')"
        if is_root && command -v apt-get >/dev/null; then
            echo "setup.sh: $py -m venv failed; installing python$pyv-venv" >&2
            apt-get install -y "python$pyv-venv" >/dev/null 2>&1 \
                || { apt-get update >/dev/null && apt-get install -y "python$pyv-venv" >/dev/null; } \
                || die "could not install python$pyv-venv; run: sudo apt-get install -y python3-venv"
            "$py" -m venv "$venv" || die "$py -m venv still fails"
        else
            die "$py -m venv failed (no ensurepip?); install it with: sudo apt-get install -y python3-venv"
        fi
    fi
fi

"$venv/bin/python" -m pip install --disable-pip-version-check -q -r "$req" \
    || die "pip install -r $req failed"
"$venv/bin/python" -c "$check" || die "the peers do not import after installing"
echo "$want" > "$stamp"
"$venv/bin/python" - <<'PY' >&2
from importlib.metadata import version
print("setup.sh: ready:", ", ".join(f"{p} {version(p)}" for p in ("numpy", "embreex", "open3d")))
PY
