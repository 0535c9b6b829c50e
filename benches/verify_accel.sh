#!/usr/bin/env bash
# Every accelerator against the others, and against brute force, on millions of rays over
# every mesh of the shared corpus: beyond what `cargo test` can afford in CI.
#
#   benches/verify_accel.sh [RAYS_PER_KIND]     (default 500000 camera + 500000 random per mesh)
#
# For each mesh in ../shared/data/meshes: `luxel bench accel --write-rays` makes the camera
# and random rays; `luxel raycast` casts them with every accelerator; compare.py (from
# benches/peers/accel, run in the peers' venv made by benches/peers/setup.sh) checks each
# against the wide BVH (t within 1e-5 relative, the same triangle except ties, no miss
# disagreement); brute force is checked on the first 10,000 rays of each set. Prints one line
# per comparison; exits 1 if any disagrees.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
n="${1:-500000}"
bash benches/peers/setup.sh >&2
py="$root/benches/peers/.venv/bin/python"
cargo build --release -p luxel >&2
luxel="${CARGO_TARGET_DIR:-$root/target}/release/luxel"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
failed=0
total=0
for mesh in ../shared/data/meshes/*.obj; do
    name="$(basename "$mesh" .obj)"
    for kind in camera random; do
        rays="$work/$name-$kind.npy"
        "$luxel" bench accel "$mesh" --rays "$n" --kind "$kind" --accel wide-bvh --repeat 1 \
            --write-rays "$rays" -q > /dev/null
        "$luxel" raycast "$mesh" "$rays" -o "$work/ref.npz" --accel wide-bvh -q
        for accel in bvh kdtree grid octree; do
            "$luxel" raycast "$mesh" "$rays" -o "$work/$accel.npz" --accel "$accel" -q
            if out="$("$py" benches/peers/accel/compare.py "$work/ref.npz" "$work/$accel.npz")"; then
                echo "$name $kind $accel: agrees on $n rays: $(echo "$out" | head -n 1)"
            else
                echo "$name $kind $accel: DISAGREES"; echo "$out"; failed=1
            fi
            total=$((total + n))
        done
        # Brute force on the first 10,000 rays.
        "$py" - "$rays" "$work/ref.npz" "$work/head.npy" "$work/ref-head.npz" <<'PY'
import sys, numpy as np
r = np.load(sys.argv[1])[:10000]
np.save(sys.argv[3], r)
h = np.load(sys.argv[2])
np.savez(sys.argv[4], **{k: h[k][:10000] for k in h.files})
PY
        "$luxel" raycast "$mesh" "$work/head.npy" -o "$work/brute.npz" --accel brute -q
        if out="$("$py" benches/peers/accel/compare.py "$work/ref-head.npz" "$work/brute.npz")"; then
            echo "$name $kind brute: agrees on 10000 rays: $(echo "$out" | head -n 1)"
        else
            echo "$name $kind brute: DISAGREES"; echo "$out"; failed=1
        fi
    done
done
echo "verify_accel: $total accelerator ray queries compared"
exit "$failed"
