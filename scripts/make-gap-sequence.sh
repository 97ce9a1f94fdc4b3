#!/usr/bin/env bash
# A sequence with frames missing, as after a covered lens or a dropped second
# of a recording: DST gets SRC's lists without frames FIRST..FIRST+COUNT-1
# (rgb.txt, depth.txt, associations.txt), copies of its small files, and
# symbolic links to its image folders. Nothing of SRC is written or copied.
#   scripts/make-gap-sequence.sh SRC DST FIRST COUNT
set -euo pipefail
[ $# -eq 4 ] || { echo "usage: $0 SRC DST FIRST COUNT" >&2; exit 2; }
[ -d "$1" ] || { echo "$0: $1: sequence folder not found" >&2; exit 1; }
[ ! -e "$2" ] || { echo "$0: $2: exists; choose a new folder" >&2; exit 1; }
src=$(realpath "$1"); dst="$2"; first=$3; count=$4
mkdir -p "$dst"
for d in rgb depth labels predictions models; do [ -e "$src/$d" ] && ln -s "$src/$d" "$dst/$d"; done
for f in camera.txt groundtruth.txt instances.json; do [ -e "$src/$f" ] && cp "$src/$f" "$dst/"; done
for f in rgb.txt depth.txt associations.txt; do
  [ -e "$src/$f" ] || continue
  awk -v a=$first -v n=$count '/^#/ {print; next} {if (i < a || i >= a + n) print; i++}' "$src/$f" > "$dst/$f"
done
