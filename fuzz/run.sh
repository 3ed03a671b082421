#!/usr/bin/env bash
# Fuzzes dermis's loaders (OBJ, texture, scene) with cargo-fuzz, each for a bounded time.
# Usage: fuzz/run.sh [seconds per target, default 60]
# Needs cargo-fuzz (cargo install cargo-fuzz). libFuzzer needs nightly features; on a
# stable toolchain RUSTC_BOOTSTRAP=1 enables them. Not part of CI (it runs for minutes).
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
export RUSTC_BOOTSTRAP=1
mkdir -p corpus/obj corpus/texture corpus/scene
# Seeds: the shipped scenes, a small OBJ and a PNG.
cp ../assets/*.toml corpus/scene/ 2>/dev/null || true
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n' > corpus/obj/tri.obj
printf '\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01\0\0\0\x01\x08\x00\0\0\0\x3a\x7e\x9b\x55\0\0\0\nIDATx\x9cc\xf8\x0f\0\x01\x01\x01\0\x18\xdd\x8d\xb0\0\0\0\0IEND\xaeB`\x82' > corpus/texture/one.png
mkdir -p logs
status=0
for t in obj texture scene; do
  echo "== fuzzing $t for ${secs}s (log: fuzz/logs/$t.log)"
  if cargo fuzz run --release "$t" "corpus/$t" -- -max_total_time="$secs" -rss_limit_mb=4096 > "logs/$t.log" 2>&1; then
    grep -E "^Done [0-9]+ runs" "logs/$t.log" || tail -n 2 "logs/$t.log"
  else
    echo "!! $t crashed; see fuzz/logs/$t.log and fuzz/artifacts/$t/"
    grep -E "panicked|SUMMARY|Test unit written" "logs/$t.log" | head -n 5
    status=1
  fi
done
exit $status
