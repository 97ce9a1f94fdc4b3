#!/usr/bin/env bash
# End-to-end comparison for docs/benchmarks.md, measured in one run on this
# machine: instamap on the synthetic scene, TUM fr1_desk (9 frames) and the
# 600 7-Scenes frames, and Open3D's frame-to-frame RGB-D odometry (hybrid
# term, defaults; Debian's python3-open3d, installed here if missing) on the
# same 7-Scenes frames. Prints the Markdown table for docs/benchmarks.md and
# writes it to build/bench-e2e/table.md, with the raw outputs and the per-frame
# time plot (frame_times.png, as docs/img/frame_times_7scenes.png) beside it.
# Usage: scripts/bench-end-to-end.sh [DATA_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${1:-$root/../shared/data}"
out="$root/build/bench-e2e"
"$root/scripts/install-deps.sh"
if ! dpkg-query -W -f='${Status}' python3-open3d 2>/dev/null | grep -q "install ok installed"; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo="sudo"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends python3-open3d
fi
"$root/scripts/build.sh" release -DINSTAMAP_BUILD_BENCH=ON
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
[ -d "$data/7scenes_redkitchen_0000-0599" ] || { echo "bench-end-to-end: no data at $data" >&2; exit 1; }

"$root/build/release/bench/instamap_bench_kernels" --benchmark_format=console | tee "$out/kernels.txt"

[ -f "$out/synthetic/groundtruth.txt" ] || "$bin" synth "$out/synthetic" --frames 300 --seed 1 > /dev/null
run() {  # name sequence [extra args]
  local name=$1 seq=$2; shift 2
  "$bin" run "$seq" --out "$out/$name" --overwrite --threads "${THREADS:-2}" --quiet "$@"
  "$bin" eval ate "$seq/groundtruth.txt" "$out/$name/trajectory.txt" --json "$out/$name/ate.json" > /dev/null
  # trajectory_final.txt (every pose after the loop closures' deformations) is the one to evaluate.
  "$bin" eval ate "$seq/groundtruth.txt" "$out/$name/trajectory_final.txt" --json "$out/$name/ate_final.json" > /dev/null
}
run synthetic_run "$out/synthetic"  # outputs beside, not inside, the sequence
run fr1_desk "$data/tum_fr1_desk_9"
run 7scenes "$data/7scenes_redkitchen_0000-0599"
run 7scenes_icp "$data/7scenes_redkitchen_0000-0599" --rgb-weight const:0
# Issue 11: the same frames on the scalar reference kernels, and on one thread.
INSTAMAP_SIMD=scalar run 7scenes_scalar "$data/7scenes_redkitchen_0000-0599"
THREADS=1 run 7scenes_1thread "$data/7scenes_redkitchen_0000-0599"
/usr/bin/python3 "$root/bench/open3d_odometry.py" "$data/7scenes_redkitchen_0000-0599" --out "$out/open3d_7scenes.txt" \
  | tee "$out/open3d.txt"
"$bin" eval ate "$data/7scenes_redkitchen_0000-0599/groundtruth.txt" "$out/open3d_7scenes.txt" --json "$out/open3d_ate.json" > /dev/null

"$root/build/release/bench/instamap_bench_frame_time_plot" "$out/frame_times.png" \
  "SIMD, 2 threads=$out/7scenes" "SIMD, 1 thread=$out/7scenes_1thread" "scalar reference, 2 threads=$out/7scenes_scalar"
/usr/bin/python3 - "$out" <<'PY' | tee "$out/table.md"
import csv, json, statistics, sys
out = sys.argv[1]
def ate(name): return json.load(open(f"{out}/{name}/ate_final.json"))["rmse_m"]  # trajectory_final.txt
def ate_online(name): return json.load(open(f"{out}/{name}/ate.json"))["rmse_m"]  # trajectory.txt
def both(name): return f"{ate(name)*1000:.2f} mm (online {ate_online(name)*1000:.2f} mm)"
def rep(name): return json.load(open(f"{out}/{name}/report.json"))
def times(name):
    rows = list(csv.DictReader(open(f"{out}/{name}/frame_times.csv")))
    return [float(r["track_ms"]) + float(r["fuse_ms"]) for r in rows], [float(r["total_ms"]) for r in rows]
o3d_ate = json.load(open(f"{out}/open3d_ate.json"))["rmse_m"]
o3d_ms = float(open(f"{out}/open3d.txt").read().split("ms/frame")[1].split()[0])
tf, tot = times("7scenes")
early, late = statistics.median(tot[50:150]), statistics.median(tot[-100:])
print("ATE of trajectory_final.txt; in brackets, of trajectory.txt (the online estimate).")
print()
print("| measure | value | target |")
print("|---|---|---|")
print(f"| ATE synthetic (300 frames, kinect noise) | {both('synthetic_run')} | <= 10 mm |")
print(f"| ATE TUM fr1_desk (9 frames) | {both('fr1_desk')} | <= 10 mm |")
print(f"| ATE 7-Scenes 600 frames, instamap (ICP + RGB) | {both('7scenes')} | <= 0.6 x Open3D |")
print(f"| ATE 7-Scenes 600 frames, instamap (ICP only) | {both('7scenes_icp')} | |")
print(f"| ATE 7-Scenes 600 frames, Open3D odometry | {o3d_ate*1000:.2f} mm | |")
print(f"| ATE ratio instamap / Open3D | {ate('7scenes')/o3d_ate:.2f} | <= 0.6 |")
print(f"| median track + fuse, 7-Scenes, 2 threads | {statistics.median(tf):.1f} ms | <= 33 ms |")
print(f"| median whole frame, 7-Scenes | {statistics.median(tot):.1f} ms | |")
print(f"| Open3D odometry per frame | {o3d_ms:.1f} ms | |")
print(f"| speed-up per frame vs Open3D | {o3d_ms/statistics.median(tot):.2f}x | >= 10x |")
print(f"| frame time frames 500-599 / frames 50-150 | {late/early:.2f} ({late:.1f} / {early:.1f} ms) | <= 1.3 |")
r = rep("7scenes")
print(f"| surfels after 600 frames (stable) | {r['surfels']['total']} ({r['surfels']['stable']}) | |")
print(f"| peak resident memory | {r['peak_resident_bytes']/2**20:.0f} MiB | |")
# Issue 11: the SLAM frame (preprocess + predict + track + fuse) per configuration.
def slam(name):
    rows = list(csv.DictReader(open(f"{out}/{name}/frame_times.csv")))
    return [float(x["preprocess_ms"]) + float(x["predict_ms"]) + float(x["track_ms"]) + float(x["fuse_ms"]) for x in rows]
def p95(v): return sorted(v)[int(0.95 * (len(v) - 1))]
print()
print(f"SIMD target dispatched: {r['simd']['target']} (compiled: {r['simd']['compiled']})")
print()
print("| 7-Scenes 600 frames | SLAM frame median | p95 | frames 500-599 / 50-150 | vs Open3D | ATE final (online) |")
print("|---|---|---|---|---|---|")
for name, label in [("7scenes", "SIMD, 2 threads"), ("7scenes_1thread", "SIMD, 1 thread"), ("7scenes_scalar", "scalar reference, 2 threads")]:
    v = slam(name)
    e, l = statistics.median(v[50:150]), statistics.median(v[-100:])
    print(f"| {label} | {statistics.median(v):.1f} ms | {p95(v):.1f} ms | {l/e:.2f} ({l:.1f} / {e:.1f} ms) | {o3d_ms/statistics.median(v):.2f}x | {both(name)} |")
PY
