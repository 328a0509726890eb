#!/usr/bin/env bash
# Trains the SGM-Forest that ships with aeroscan (stereo/models/), or another:
#   scripts/train_forest.sh [OUT.forest] [-- extra stereo-train options]
# (e.g. -- --leave-out cones).
# Training data: rectified pairs with exact disparity rendered by
# `aeroscan render-pair` from synthetic scenes the demo does not fly (seeds
# 11-13 of block and tower; many viewpoints, slants and baselines), plus the
# shared Middlebury pairs. Figures for a Middlebury pair must come from a
# forest trained without it (bench_stereo trains those itself).
set -euo pipefail
cd "$(dirname "$0")/.."
out=stereo/models/sgm_forest_8paths.forest
if [[ $# -gt 0 && $1 != -- ]]; then out=$1; shift; fi
[[ ${1:-} == -- ]] && shift
bin=${AEROSCAN_BIN:-build/apps/aeroscan}
data=${AEROSCAN_DATA_DIR:-../shared/data}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# FOREST_PAIRS_DIR keeps the rendered pairs (for leave-one-out runs).
pairs=${FOREST_PAIRS_DIR:-$work/pairs}
"$bin" --version >/dev/null
n=0
for scene in block tower; do
  for seed in 11 12 13; do
    for view in "0 60 35 -30 1.5" "70 75 50 -40 3" "140 55 25 -20 1" "210 80 45 -35 2.5" \
                "280 65 30 -25 2"; do
      read -r theta radius alt pitch baseline <<<"$view"
      east=$(awk -v t="$theta" -v r="$radius" 'BEGIN { printf "%.1f", r * sin(t * 3.14159265 / 180) }')
      north=$(awk -v t="$theta" -v r="$radius" 'BEGIN { printf "%.1f", r * cos(t * 3.14159265 / 180) }')
      heading=$(( (theta + 180) % 360 ))
      n=$((n + 1))
      "$bin" render-pair --scene "$scene" --seed "$seed" --image-width 640 \
        --at "$east,$north,$alt" --heading "$heading" --pitch "$pitch" --baseline "$baseline" \
        -o "$pairs/${scene}_${seed}_$theta" >/dev/null
      # Each pair under its own name (render-pair names them all alike).
      sed -i "s/\"name\": \"[^\"]*\"/\"name\": \"${scene}_${seed}_$theta\"/" \
        "$pairs/${scene}_${seed}_$theta/meta.json"
    done
  done
done
echo "rendered $n pairs"
"$bin" stereo-train "$pairs" "$data/stereo" -o "$out" "$@"
