#!/usr/bin/env bash
# Texture space against screen space (issue #18): every diffusion path on both heads, front-lit
# at the bench's five views and 512², 1024², 2048², and backlit at each scene's own camera
# with the ear's box measured apart. The image errors need the truths in the cache first
# (`truths` below; 3-20 minutes each on the 2-core machine, and the sweep uses what is
# there). Writes bench/paths/{builtin,real,builtin_backlit,real_backlit}/. Needs the scan in
# ../shared/assets/lee-perry-smith/ and a release build. Run it on an idle machine: the
# times are GPU timestamps, and lavapipe's share of 2 cores is what they measure.
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=target/release/dermis

# The ear's box in each backlit scene's own 512² image (x0,y0,x1,y1, fractions, y down),
# read off its truth_full.png.
builtin_ear=0.72,0.33,0.89,0.65
real_ear=0.60,0.40,0.76,0.62

if [ "${1:-}" = truths ]; then
  for v in front profile back close far; do
    $bin truth assets/default.toml --view $v --size 512x512 --no-compare -o /tmp/truth-builtin-$v
    $bin truth assets/lee-perry-smith.toml --view $v --size 512x512 --no-compare -o /tmp/truth-real-$v
  done
  for s in 1024 2048; do
    $bin truth assets/default.toml --view far --size ${s}x$s --no-compare -o /tmp/truth-builtin-far-$s
    $bin truth assets/lee-perry-smith.toml --view far --size ${s}x$s --no-compare -o /tmp/truth-real-far-$s
  done
  $bin truth assets/default-backlit.toml --size 512x512 --no-compare -o /tmp/truth-builtin-backlit
  $bin truth assets/lee-perry-smith-backlit.toml --size 512x512 --no-compare -o /tmp/truth-real-backlit
  exit 0
fi

$bin sweep --paths assets/default.toml -o bench/paths/builtin
$bin sweep --paths assets/lee-perry-smith.toml -o bench/paths/real
$bin sweep --paths assets/default-backlit.toml --views scene --sizes 512 --region $builtin_ear -o bench/paths/builtin_backlit
$bin sweep --paths assets/lee-perry-smith-backlit.toml --views scene --sizes 512 --region $real_ear -o bench/paths/real_backlit
