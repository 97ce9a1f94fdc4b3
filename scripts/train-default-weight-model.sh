#!/usr/bin/env bash
# Trains the shipped learned-weight model, models/rgb_weight.json, from two
# synthetic sequences with hard photometric stretches (fixed seeds and orbit
# start angles; none of them is used in the ablation of docs/benchmarks.md).
# Rerunning it reproduces the file (2 threads, deterministic reductions).
# Usage: scripts/train-default-weight-model.sh [OUT.json]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="${1:-$root/models/rgb_weight.json}"
work="$root/build/weight-train"
"$root/scripts/build.sh" release > /dev/null
bin="$root/build/release/apps/instamap"
mkdir -p "$work"
for spec in "a 101 -2.4" "b 102 0.6"; do
  set -- $spec
  [ -f "$work/$1/groundtruth.txt" ] || "$bin" synth "$work/$1" --frames 300 --seed "$2" --start-angle "$3" \
    --stretches exposure,blur,low-texture > /dev/null
done
"$bin" train-weight "$work/a" "$work/b" --out "$out" --threads 2 --seed 1 --quiet
