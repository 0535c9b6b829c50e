#!/usr/bin/env bash
# luxel render beside Mitsuba 3 on Mitsuba's Cornell box, one command from a clean clone:
#   benches/peers/render/run.sh              (SPPS="64 1024" REPEAT=3 LUXEL=target/release/luxel)
# Installs the peers (benches/peers/setup.sh, plus mitsuba and Debian's libllvm19 for the llvm
# variant), renders cornell-box.xml from ../shared/data/ref with luxel and with Mitsuba's
# scalar_rgb and llvm_ad_rgb at each spp on all cores, and prints seconds, Msamples/s and the
# relative MSE of each image against Mitsuba's 16384-spp reference.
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
        "$luxel" render -q -o "$out/luxel.exr" --spp "$spp" --seed "$r"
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
