#!/usr/bin/env bash
# The built-in head beside the scan, each from the same camera relative to its head (the
# scan's centre is 1.2 units higher): the default view, a profile, backlit, a close-up of the
# mouth, and a backlit close-up of the ear. Writes PNGs into bench/builtin_head/ (or $1). Needs the scan in
# ../shared/assets/lee-perry-smith/ and a release build.
set -euo pipefail
cd "$(dirname "$0")/../.."
out="${1:-bench/builtin_head}"
mkdir -p "$out"
bin=target/release/dermis
# name: scene-kind  camera offset from the head's centre (x y z)  target offset (x y z)
views="default:front:5.0,1.0,12.0:0,0,0
profile:front:12.5,0.5,0.0:0,0,0
backlit:back:8.0,0.9,7.5:0,0,0
mouth:front:1.6,-0.7,6.5:0,-1.1,1.6
ear:back:5.0,0.4,-0.4:0,0.3,-0.3"
while IFS=: read -r name kind cam tgt; do
  for head in builtin scan; do
    if [ "$head" = builtin ]; then
      cy=0.2
      [ "$kind" = front ] && src=assets/default.toml || src=assets/default-backlit.toml
    else
      cy=1.4
      [ "$kind" = front ] && src=assets/lee-perry-smith.toml || src=assets/lee-perry-smith-backlit.toml
    fi
    IFS=, read -r px py pz <<<"$cam"; IFS=, read -r tx ty tz <<<"$tgt"
    ty=$(awk -v a="$cy" -v b="$ty" 'BEGIN { printf "%.3f", a + b }'); py=$(awk -v a="$ty" -v b="$py" 'BEGIN { printf "%.3f", a + b }')
    tmp="assets/.view-$head-$name.toml"
    awk -v p="position = [$px, $py, $pz]" -v t="target = [$tx, $ty, $tz]" '
      /^\[camera\]/ { print; print p; print t; print "fov_deg = 30.0"; skip = 1; next }
      /^\[/ { skip = 0 }
      skip && /^(position|target|fov_deg)/ { next }
      { print }' "$src" | sed -e 's/^width = .*/width = 640/' -e 's/^height = .*/height = 640/' >"$tmp"
    "$bin" render "$tmp" -o "$out/${head}_$name.png" >/dev/null
    rm -f "$tmp"
  done
done <<<"$views"
echo "wrote $out/{builtin,scan}_{default,profile,backlit,mouth,ear}.png"
