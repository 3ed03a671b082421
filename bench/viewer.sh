#!/usr/bin/env bash
# Frame rates of `dermis view` in a 1024x768 window: still, orbiting, and with the key light
# turning (which relights and blurs every frame), at the scene's quality and each preset,
# culling off and on. Uses $DISPLAY, or starts an Xvfb of its own. Prints a Markdown table.
# Usage: bench/viewer.sh [scene.toml]   (default: the built-in head)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
bin=target/release/dermis
scene=${1:-}
if [ -z "${DISPLAY:-}" ]; then
  command -v Xvfb >/dev/null || { echo "no DISPLAY and no Xvfb (apt-get install xvfb)" >&2; exit 1; }
  exec 3< <(exec Xvfb -displayfd 1 -screen 0 1280x1024x24 -nolisten tcp 2>/dev/null)
  xvfb_pid=$!
  trap 'kill "$xvfb_pid" 2>/dev/null || true' EXIT
  read -r n <&3
  export DISPLAY=":$n"
fi
echo "| motion | quality | culling | frames | fps | GPU ms/frame (mean) |"
echo "|---|---|---|---:|---:|---:|"
run() { # motion quality culling frames keys
  local out
  out=$($bin view $scene --size 1024x768 --frames "$4" --keys "h,$5" 2>/dev/null | tail -1)
  # "N frames in S s: F fps, GPU G ms/frame, light map L^2, ..."
  local fps gpu
  fps=$(sed -E 's/.*: ([0-9.]+) fps.*/\1/' <<<"$out")
  gpu=$(sed -E 's/.*GPU ([0-9.]+) ms.*/\1/' <<<"$out")
  echo "| $1 | $2 | $3 | $4 | $fps | $gpu |"
}
run still "scene" off 60 ""
run "camera orbits" "scene" off 40 "o"
run "camera orbits" "scene" on 40 "o,5"
for q in "scene:" "fast:p" "default:p,p" "high:p,p,p"; do
  name=${q%%:*}; keys=${q#*:}
  run "light turns" "$name" off 20 "l${keys:+,$keys}"
  run "light turns" "$name" on 20 "l${keys:+,$keys},5"
done
