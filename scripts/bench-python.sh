#!/usr/bin/env bash
# The Python API's cost per frame over the C++ path (issue 13), 640x480,
# 2 threads: bench/python_overhead.py on the 7-Scenes frames (geometry only)
# and on the synthetic scene with its detections passed in memory (float32
# and uint8 masks); and, in
# the same run, `instamap run` on the same frames for the pipeline's median.
# Results in build/bench-python/; table in docs/benchmarks.md.
#   scripts/bench-python.sh [DATA_DIR] [FRAMES=300]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${1:-$root/../shared/data}"
frames="${2:-300}"
out="$root/build/bench-python"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
export PYTHONPATH="$root/build/release/python"
mkdir -p "$out"
seven="$data/7scenes_redkitchen_0000-0599"
[ -d "$seven" ] || { echo "bench-python: no data at $seven" >&2; exit 1; }
[ -f "$out/synthetic/groundtruth.txt" ] || "$bin" synth "$out/synthetic" --frames "$frames" --seed 1 > /dev/null
/usr/bin/python3 "$root/bench/python_overhead.py" "$seven" --frames "$frames" | tee "$out/7scenes.json"
"$bin" run "$seven" --frames "$frames" --out "$out/cli-7scenes" --overwrite --threads 2 --quiet --detections none
for dt in float32 uint8; do
  /usr/bin/python3 "$root/bench/python_overhead.py" "$out/synthetic" --frames "$frames" --detections --masks $dt \
    | tee "$out/synthetic-$dt.json"
done
"$bin" run "$out/synthetic" --frames "$frames" --out "$out/cli-synthetic" --overwrite --threads 2 --quiet
for r in cli-7scenes cli-synthetic; do
  /usr/bin/python3 -c "import json,sys; t=json.load(open(sys.argv[1]))['time_per_frame_ms']['total']; print(sys.argv[2], 'CLI pipeline median', round(t['median'],2), 'p95', round(t['p95'],2))" "$out/$r/report.json" "$r"
done
