#!/usr/bin/env bash
# luxel render beside Mitsuba 3 on the same scene files, one command from a clean clone:
#   benches/peers/render/run.sh              (SPPS="64 1024" REPEAT=3 LUXEL=target/release/luxel
#                                             BIG=1: also the 1M-triangle scene)
# Installs the peers (benches/peers/setup.sh, plus mitsuba and Debian's libllvm19 for the llvm
# variant), renders cornell-box.xml from ../shared/data/ref with luxel (which reads the XML
# file itself) and with Mitsuba's scalar_rgb and llvm_ad_rgb at each spp on all cores, and
# prints seconds, Msamples/s and the relative MSE of each image against Mitsuba's 16384-spp
# reference. With BIG=1 it then writes a scene with a mesh of a million triangles
# (make_big_mesh.py) and times both renderers on it at 64 spp, including loading the mesh,
# the error measured against a Mitsuba render of it at BIG_REF_SPP (1024) spp.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../../.." && pwd)"
cd "$root"
ref="${LUXEL_SHARED_DATA:-$root/../shared/data}/ref"
[ -f "$ref/cornell-box.xml" ] || { echo "run.sh: $ref/cornell-box.xml not found" >&2; exit 1; }
spps="${SPPS:-64 1024}"
repeat="${REPEAT:-3}"
luxel="${LUXEL:-target/release/luxel}"
py="benches/peers/.venv/bin/python"

benches/peers/setup.sh
"$py" -c 'import mitsuba' 2>/dev/null || "$py" -m pip install -q -r benches/peers/render/requirements.txt
if [ ! -e /usr/lib/x86_64-linux-gnu/libLLVM-19.so ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
    apt-get install -y libllvm19 >/dev/null 2>&1 || { apt-get update >/dev/null && apt-get install -y libllvm19 >/dev/null; }
fi
export DRJIT_LIBLLVM_PATH="${DRJIT_LIBLLVM_PATH:-/usr/lib/x86_64-linux-gnu/libLLVM-19.so}"
[ -x "$luxel" ] || cargo build --release -q
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
printf '%-22s %6s %10s %12s %12s\n' tool spp seconds Msamples/s "rel. MSE"
for spp in $spps; do
    # luxel: median of REPEAT renders (different seeds).
    secs=()
    for r in $(seq "$repeat"); do
        t0=$(date +%s.%N)
        "$luxel" render "$ref/cornell-box.xml" -q -o "$out/luxel.exr" --spp "$spp" --seed "$r"
        secs+=("$(echo "$(date +%s.%N) - $t0" | bc -l)")
    done
    med=$(printf '%s\n' "${secs[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    err=$("$luxel" img diff "$out/luxel.exr" "$ref/cornell-box-mitsuba.exr" | awk '{print $3}')
    printf '%-22s %6s %10.2f %12.2f %12s\n' luxel "$spp" "$med" "$(echo "65536 * $spp / $med / 1000000" | bc -l)" "$err"
    for variant in scalar_rgb llvm_ad_rgb; do
        pass=""
        # Mitsuba's llvm variant is fastest on many samples as passes of 256.
        if [ "$variant" = llvm_ad_rgb ] && [ "$spp" -gt 256 ]; then pass="--pass-spp 256"; fi
        line=$("$py" benches/peers/render/render_mitsuba.py "$ref/cornell-box.xml" --variant "$variant" \
            --spp "$spp" $pass --repeat "$repeat" -o "$out/mi.exr" 2>/dev/null)
        med=$(echo "$line" | sed -E 's/.*median ([0-9.]+) s.*/\1/')
        err=$("$luxel" img diff "$out/mi.exr" "$ref/cornell-box-mitsuba.exr" | awk '{print $3}')
        printf '%-22s %6s %10.2f %12.2f %12s\n' "mitsuba $variant" "$spp" "$med" "$(echo "65536 * $spp / $med / 1000000" | bc -l)" "$err"
    done
done

if [ "${BIG:-0}" = 1 ]; then
    python3 benches/peers/render/make_big_mesh.py "$out/big" --triangles 1000000 >/dev/null
    scene="$out/big/big-mesh.xml"
    "$py" benches/peers/render/render_mitsuba.py "$scene" --variant llvm_ad_rgb --spp "${BIG_REF_SPP:-1024}" \
        --pass-spp 256 --repeat 1 -o "$out/big/ref.exr" >/dev/null 2>&1
    echo "1M-triangle scene (256 x 256, 64 spp, max_depth 8; seconds from start to image written):"
    secs=()
    for r in $(seq "$repeat"); do
        t0=$(date +%s.%N)
        "$luxel" render "$scene" -q -o "$out/big/luxel.exr" --spp 64 --seed "$r"
        secs+=("$(echo "$(date +%s.%N) - $t0" | bc -l)")
    done
    med=$(printf '%s\n' "${secs[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
    err=$("$luxel" img diff "$out/big/luxel.exr" "$out/big/ref.exr" | awk '{print $3}')
    printf '%-22s %6s %10.2f %12.2f %12s\n' luxel 64 "$med" "$(echo "65536 * 64 / $med / 1000000" | bc -l)" "$err"
    for variant in scalar_rgb llvm_ad_rgb; do
        # Mitsuba's time: loading the scene plus one render, as a user running once sees it
        # (kernel compilation included; no warm-up render), median of REPEAT runs.
        secs=()
        for r in $(seq "$repeat"); do
            line=$("$py" benches/peers/render/render_mitsuba.py "$scene" --variant "$variant" --spp 64 \
                --repeat 1 --no-warmup -o "$out/big/mi.exr" 2>/dev/null)
            secs+=("$(echo "$line" | sed -E 's/.*median ([0-9.]+) s.*load ([0-9.]+) s.*/\1 + \2/' | bc -l)")
        done
        med=$(printf '%s\n' "${secs[@]}" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}')
        err=$("$luxel" img diff "$out/big/mi.exr" "$out/big/ref.exr" | awk '{print $3}')
        printf '%-22s %6s %10.2f %12.2f %12s\n' "mitsuba $variant" 64 "$med" "$(echo "65536 * 64 / $med / 1000000" | bc -l)" "$err"
    done
fi
