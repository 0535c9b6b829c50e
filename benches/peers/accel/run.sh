#!/usr/bin/env bash
# luxel's accelerators against Embree (embreex, one thread) and Open3D's RaycastingScene, on
# the same rays, from a clean clone:
#
#   benches/peers/accel/run.sh [MESH.obj ...]
#
# Default meshes: ../shared/data/meshes/stanford-bunny.obj and ../shared/data/meshes/ogre.obj
# (relative to the repository root). For each mesh and each ray kind (camera, random):
#   1. luxel bench accel MESH --rays $RAYS --kind KIND --json --write-rays RAYS.npy
#   2. peers.py RAYS.npy MESH --json --repeat $REPEAT --hits-dir DIR (embreex, open3d)
#   3. luxel raycast MESH RAYS.npy -o DIR/luxel.npz --accel bvh
#   4. compare.py DIR/luxel.npz DIR/<peer>.npz for each peer
# then prints one markdown table (mesh, kind, tool, threads, build ms, Mrays/s) for
# BENCHMARKS.md, with the machine. Exits 1 at the end if any peer's hits disagree with luxel's.
#
# Environment: LUXEL=path (use this binary; default: cargo build --release -p luxel, then
# ${CARGO_TARGET_DIR:-target}/release/luxel), RAYS (default 1000000), REPEAT (default 5),
# KINDS (default "camera random"), KEEP=dir (keep the rays, hits and JSON there instead of
# in a temporary directory that is removed on exit).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$root"
accel="$root/benches/peers/accel"
rays_n="${RAYS:-1000000}"
repeat="${REPEAT:-5}"
kinds="${KINDS:-camera random}"

if [ "$#" -gt 0 ]; then
    meshes=("$@")
else
    meshes=(../shared/data/meshes/stanford-bunny.obj ../shared/data/meshes/ogre.obj)
fi
for m in "${meshes[@]}"; do
    [ -f "$m" ] || { echo "run.sh: mesh $m not found (from $root); pass mesh paths as arguments" >&2; exit 1; }
done

bash "$root/benches/peers/setup.sh"
py="$root/benches/peers/.venv/bin/python"

if [ -n "${LUXEL:-}" ]; then
    luxel="$LUXEL"
else
    echo "run.sh: cargo build --release -p luxel" >&2
    cargo build --release -p luxel
    luxel="${CARGO_TARGET_DIR:-$root/target}/release/luxel"
fi
[ -x "$luxel" ] || { echo "run.sh: luxel binary $luxel is not executable" >&2; exit 1; }
LUXEL_BIN="$luxel"
export LUXEL_BIN

if [ -n "${KEEP:-}" ]; then
    work="$KEEP"
    mkdir -p "$work"
else
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
fi

export REPEAT="$repeat"
LOAD_BEFORE="$(cut -d' ' -f1-3 /proc/loadavg)"
export LOAD_BEFORE
manifest="$work/manifest.tsv"
: > "$manifest"
failed=0
for mesh in "${meshes[@]}"; do
    name="$(basename "$mesh" .obj)"
    for kind in $kinds; do
        tag="$name-$kind"
        dir="$work/$tag"
        mkdir -p "$dir"
        echo "run.sh: $tag: luxel bench accel" >&2
        "$luxel" bench accel "$mesh" --rays "$rays_n" --kind "$kind" --json \
            --write-rays "$dir/rays.npy" > "$dir/luxel.json"
        echo "run.sh: $tag: peers" >&2
        "$py" "$accel/peers.py" "$dir/rays.npy" "$mesh" --json --repeat "$repeat" \
            --hits-dir "$dir" > "$dir/peers.json"
        echo "run.sh: $tag: luxel raycast --accel bvh" >&2
        "$luxel" raycast "$mesh" "$dir/rays.npy" -o "$dir/luxel.npz" --accel bvh
        # Absolute t tolerance: 1e-6 of the mesh's diagonal (the rays have unit directions),
        # for hits at a tiny t whose relative difference is large.
        atol="$("$py" -c "import sys; sys.path.insert(0, '$accel'); import meshio, numpy as np; v = meshio.load_obj('$mesh')[0]; print(1e-6 * float(np.linalg.norm(v.max(0) - v.min(0))))")"
        line="$(basename "$mesh")\t$kind\t$dir/luxel.json\t$dir/peers.json"
        for peer in embreex open3d; do
            if "$py" "$accel/compare.py" "$dir/luxel.npz" "$dir/$peer.npz" --atol "$atol" \
                --rays "$dir/rays.npy" --mesh "$mesh" > "$dir/compare-$peer.txt"; then
                verdict=AGREE
            else
                verdict=DISAGREE
                failed=1
            fi
            if [ "$verdict" = AGREE ]; then
                head -n 1 "$dir/compare-$peer.txt" | sed 's/^/    /' >&2
            else
                sed 's/^/    /' "$dir/compare-$peer.txt" >&2
            fi
            line="$line\t$peer=$verdict"
        done
        printf '%b\n' "$line" >> "$manifest"
    done
done

echo >&2
"$py" "$accel/table.py" "$manifest"
if [ "$failed" != 0 ]; then
    echo "run.sh: some peers' hits disagree with luxel's (see above)" >&2
    exit 1
fi
