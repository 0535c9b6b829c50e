#!/usr/bin/env bash
# Runs every fuzz target for SECONDS each (default 600), one after another, on one core.
# Usage: fuzz/run.sh [SECONDS]        (needs nightly Rust and `cargo install cargo-fuzz`)
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-600}"
for t in obj mtl ply mesh_ops npy accel scene_toml scene_xml; do
  mkdir -p "corpus/$t"
  echo "== $t: ${secs}s" >&2
  cargo +nightly fuzz run "$t" "corpus/$t" "seeds/$t" -- \
    -max_total_time="$secs" -max_len=20000 -rss_limit_mb=2048 -print_final_stats=1
done
