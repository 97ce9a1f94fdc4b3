#!/usr/bin/env bash
# The viewer page (issue 14): time and memory of `instamap view`, the page's
# size, and the time headless Chromium (software WebGL, SwiftShader) takes from
# starting the page's script to its first frame and per frame while orbiting
# (10 frames, each waited for by reading a pixel back), for a synthetic 4 M-surfel map
# (default budget 2 M points and 500 k) and, when it exists, the 1200-frame
# orbit run of scripts/bench-instances.sh. Results in build/bench-viewer/;
# table in docs/benchmarks.md.
#   scripts/bench-viewer.sh [SURFELS=4000000]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
n="${1:-4000000}"
out="$root/build/bench-viewer"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
[ -f "$out/big/map.ply" ] || { rm -rf "$out/big"; /usr/bin/python3 "$root/bench/viewer_map.py" "$out/big" "$n" 20; }
open_page() {  # page -> "ready ..." line of the page's console
  chromium --headless --no-sandbox --disable-gpu --use-gl=swiftshader --enable-unsafe-swiftshader \
    --window-size=1280,800 --virtual-time-budget=60000 --enable-logging=stderr --v=0 \
    --user-data-dir="$out/profile" --screenshot="$2" "file://$1#bench=10" 2>&1 | grep -o 'instamap-view: ready[^"]*' || echo "no ready message"
}
bench() {  # run_dir name max_points
  local page="$out/$2.html"
  rm -f "$page"
  /usr/bin/time -f "%e s wall, %M KB peak" -o "$out/$2.time" "$bin" view "$1" --out "$page" --max-points "$3"
  echo "$2: view $(cat "$out/$2.time"); page $(du -m "$page" | cut -f1) MB; chromium: $(open_page "$page" "$out/$2.png")"
}
bench "$out/big" big-2M 2000000 | tee "$out/results.txt"
bench "$out/big" big-500k 500000 | tee -a "$out/results.txt"
orbit="$root/build/bench-inst/runs/orbit-default-2threads"
[ -f "$orbit/map.ply" ] && bench "$orbit" orbit 2000000 | tee -a "$out/results.txt"
