#!/usr/bin/env bash
# Fuzzes dermis's loaders (OBJ, texture, scene, glTF) with cargo-fuzz, each for a bounded time.
# Usage: fuzz/run.sh [seconds per target, default 60]
# Needs cargo-fuzz (cargo install cargo-fuzz). libFuzzer needs nightly features; on a
# stable toolchain RUSTC_BOOTSTRAP=1 enables them. Not part of CI (it runs for minutes).
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-60}"
export RUSTC_BOOTSTRAP=1
mkdir -p corpus/obj corpus/texture corpus/scene corpus/gltf
# Seeds: the shipped scenes, a small OBJ and a PNG.
cp ../assets/*.toml corpus/scene/ 2>/dev/null || true
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\n' > corpus/obj/tri.obj
printf '\x89PNG\r\n\x1a\n\0\0\0\rIHDR\0\0\0\x01\0\0\0\x01\x08\x00\0\0\0\x3a\x7e\x9b\x55\0\0\0\nIDATx\x9cc\xf8\x0f\0\x01\x01\x01\0\x18\xdd\x8d\xb0\0\0\0\0IEND\xaeB`\x82' > corpus/texture/one.png
# glTF seeds: the built-in head's GLB written by `dermis export` (when a dermis binary is at
# hand) and a one-triangle glTF with a data URI.
if [ -x ../target/release/dermis ] && [ ! -f corpus/gltf/head.glb ]; then
  ../target/release/dermis export builtin -o /tmp/dermis-fuzz-export --bake-size 16 > /dev/null && cp /tmp/dermis-fuzz-export/head.glb corpus/gltf/
fi
cat > corpus/gltf/tri.gltf <<'GLTF'
{"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0, "scale": [2, 2, 2]}],
 "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
 "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
               {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
 "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
 "buffers": [{"byteLength": 42, "uri": "data:application/octet-stream;base64,AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIA"}]}
GLTF
mkdir -p logs
status=0
for t in obj texture scene gltf; do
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
