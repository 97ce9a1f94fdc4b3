#!/usr/bin/env bash
# Loop closure (issue 12): each sequence mapped with and without loop closure
# (--no-loop-closure), geometry only. Per run: ATE of trajectory.txt (the
# online estimate) and of trajectory_final.txt (after every deformation),
# for the closed synthetic loops the seam: the error of the relative pose
# between the frames 30 from either end (60 frames apart along the path,
# which ends where it began), surfels, loop-closure
# attempts and accepted closures, mean frame time and the loop stage's mean
# and largest time per frame.
# Sequences: the built-in scene on a closed loop (`synth --path loop`, 900
# frames, one turn), once with a 2 % focal-length error written into
# camera.txt (the tracker drifts as with a miscalibrated camera) and once
# without; the room scan (`synth --path room`, 900 frames: one closed turn
# round the table facing out at the walls, at three starts and seeds; the
# early map leaves the view and plain-wall stretches make tracking drift);
# the 300-frame demo arc and TUM fr1_desk (no loops: must be no
# worse); the 600 7-Scenes frames (they return to earlier places).
# Results in build/bench-loop/; table in docs/benchmarks.md.
#   scripts/bench-loop.sh [DATA_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${1:-$root/../shared/data}"
out="$root/build/bench-loop"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
seven="$data/7scenes_redkitchen_0000-0599"
[ -d "$seven" ] || { echo "bench-loop: no data at $seven" >&2; exit 1; }
[ -f "$out/loop-drift/groundtruth.txt" ] || "$bin" synth "$out/loop-drift" --path loop --frames 900 --calibration-error 0.02 > /dev/null
[ -f "$out/loop/groundtruth.txt" ] || "$bin" synth "$out/loop" --path loop --frames 900 > /dev/null
[ -f "$out/room/groundtruth.txt" ] || "$bin" synth "$out/room" --path room --frames 900 > /dev/null
[ -f "$out/room-s2/groundtruth.txt" ] || "$bin" synth "$out/room-s2" --path room --frames 900 --seed 2 --start-angle 1.5 > /dev/null
[ -f "$out/room-a0/groundtruth.txt" ] || "$bin" synth "$out/room-a0" --path room --frames 900 --start-angle 0 > /dev/null
[ -f "$out/arc/groundtruth.txt" ] || "$bin" synth "$out/arc" --frames 300 > /dev/null
run() {  # name sequence closed(0|1) on|off
  local dir="$out/runs/$1-$4" flags=()
  [ "$4" = off ] && flags=(--no-loop-closure)
  "$bin" run "$2" --out "$dir" --overwrite --threads 2 --quiet --detections none --no-masks --report-points 0 "${flags[@]}"
  /usr/bin/python3 - "$dir" "$2" "$3" "$1-$4" <<'PY'
import csv, json, sys
import numpy as np
d, seq, closed, name = sys.argv[1], sys.argv[2], sys.argv[3] == "1", sys.argv[4]
r = json.load(open(f"{d}/report.json"))
t = list(csv.DictReader(open(f"{d}/frame_times.csv")))
loop = [float(x["loop_ms"]) for x in t]
total = [float(x["total_ms"]) for x in t]
lc = r["loop_closure"]
res = {"run": name, "ate_online_mm": round(1000 * r["ate"]["rmse"], 2), "ate_final_mm": round(1000 * r["ate_final"]["rmse"], 2),
       "surfels": r["surfels"]["total"], "frames_lost": r["frames_lost"], "attempts": lc["attempts"], "accepted": lc["accepted"],
       "mean_ms": round(float(np.mean(total)), 1), "loop_mean_ms": round(float(np.mean(loop)), 2),
       "loop_max_ms": round(max(loop), 1)}
if closed:
    def load(p):
        return np.array([[float(v) for v in l.split()[1:]] for l in open(p) if l.strip() and not l.startswith("#")])
    def T(q):
        x, y, z, w = q[3:7]
        M = np.eye(4)
        M[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        M[:3, 3] = q[:3]
        return M
    gt = load(f"{seq}/groundtruth.txt")
    for key, f in (("seam_online_mm", "trajectory.txt"), ("seam_final_mm", "trajectory_final.txt")):
        e = load(f"{d}/{f}")
        # Frames 30 from each end, 60 apart along the path through its seam
        # (the first frames' poses still settle as the map grows).
        a, b = 30, len(e) - 31
        E = np.linalg.inv(np.linalg.inv(T(gt[b])) @ T(gt[a])) @ (np.linalg.inv(T(e[b])) @ T(e[a]))
        res[key] = round(1000 * float(np.linalg.norm(E[:3, 3])), 1)
print(json.dumps(res))
PY
}
# With and without loop closure one after the other for each sequence, so
# that a change in the shared machine's load falls on both alike.
{
for m in on off; do run loop-drift "$out/loop-drift" 1 $m; done
for m in on off; do run loop "$out/loop" 1 $m; done
for r in room room-s2 room-a0; do for m in on off; do run $r "$out/$r" 1 $m; done; done
for m in on off; do run arc "$out/arc" 0 $m; done
for m in on off; do run fr1_desk "$data/tum_fr1_desk_9" 0 $m; done
for m in on off; do run 7scenes "$seven" 0 $m; done
} | tee "$out/results.jsonl"
