#!/usr/bin/env bash
# Ablation of the photometric weight for docs/benchmarks.md: ATE RMSE with
# w_rgb = 0 (ICP only), the constant pipeline.rgb_weight, and the learned
# model (models/rgb_weight.json), on sequences not used for its training:
# two synthetic sequences with hard photometric stretches (other seeds and
# orbit starts than the training ones), the clean synthetic scene, the 600
# 7-Scenes frames (colour not registered to depth) and TUM fr1_desk.
# Writes build/bench-w/table.md and build/bench-w/weights.png (the learned
# weight over time on the first hard sequence, hard stretches shaded).
# Usage: scripts/bench-rgb-weight.sh [DATA_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${1:-$root/../shared/data}"
out="$root/build/bench-w"
"$root/scripts/build.sh" release > /dev/null
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
[ -d "$data/7scenes_redkitchen_0000-0599" ] || { echo "bench-rgb-weight: no data at $data" >&2; exit 1; }
for spec in "hard201 201 -1.0" "hard202 202 2.0"; do
  set -- $spec
  [ -f "$out/$1/groundtruth.txt" ] || "$bin" synth "$out/$1" --frames 300 --seed "$2" --start-angle "$3" \
    --stretches exposure,blur,low-texture > /dev/null
done
[ -f "$out/clean/groundtruth.txt" ] || "$bin" synth "$out/clean" --frames 300 --seed 1 > /dev/null
declare -A seqs=([hard201]="$out/hard201" [hard202]="$out/hard202" [clean]="$out/clean"
                 [7scenes]="$data/7scenes_redkitchen_0000-0599" [fr1_desk]="$data/tum_fr1_desk_9")
for name in hard201 hard202 clean 7scenes fr1_desk; do
  for mode in icp const learned; do
    case $mode in icp) w=const:0 ;; const) w="" ;; learned) w=learned ;; esac
    "$bin" run "${seqs[$name]}" --out "$out/runs/$name-$mode" --overwrite --threads 2 --quiet --detections none \
      ${w:+--rgb-weight $w}
    "$bin" eval ate "${seqs[$name]}/groundtruth.txt" "$out/runs/$name-$mode/trajectory.txt" \
      --json "$out/runs/$name-$mode/ate.json" > /dev/null
  done
done

/usr/bin/python3 - "$out" <<'PY' | tee "$out/table.md"
import csv, json, sys
import cv2, numpy as np
out = sys.argv[1]
names = ["hard201", "hard202", "clean", "7scenes", "fr1_desk"]
modes = ["icp", "const", "learned"]
ate = {(n, m): json.load(open(f"{out}/runs/{n}-{m}/ate.json"))["rmse_m"] * 1000 for n in names for m in modes}
def weights(n, m):
    return [float(r["w_rgb"]) for r in csv.DictReader(open(f"{out}/runs/{n}-{m}/frame_times.csv"))]
print("| sequence | ICP only (w = 0) | constant w | learned w | learned / better fixed | mean learned w |")
print("|---|---|---|---|---|---|")
worst = 0.0
for n in names:
    best = min(ate[(n, "icp")], ate[(n, "const")])
    r = ate[(n, "learned")] / best
    worst = max(worst, r)
    w = weights(n, "learned")
    print(f"| {n} | {ate[(n, 'icp')]:.2f} mm | {ate[(n, 'const')]:.2f} mm | {ate[(n, 'learned')]:.2f} mm | {r:.2f} | {np.mean(w):.4f} |")
mean = {m: np.mean([ate[(n, m)] for n in names]) for m in modes}
print(f"| **mean** | {mean['icp']:.2f} mm | {mean['const']:.2f} mm | {mean['learned']:.2f} mm | worst {worst:.2f} | |")
print()
print(f"lowest mean ATE: {min(mean, key=mean.get)}; learned within 10% of the better fixed choice on every sequence: {worst <= 1.10}")
# Plot: learned w_rgb over frames of hard201, hard stretches shaded.
w = weights("hard201", "learned")
kinds = [l.split()[1] for l in open(f"{out}/hard201/stretches.txt") if not l.startswith("#")]
H, W, m = 300, 900, 40
img = np.full((H, W, 3), 255, np.uint8)
colours = {"exposure": (200, 200, 255), "blur": (200, 255, 200), "low_texture": (255, 220, 200)}
n = len(w); wmax = max(max(w), 1e-9)
x = lambda i: int(m + (W - 2 * m) * i / max(n - 1, 1))
y = lambda v: int(H - m - (H - 2 * m) * v / wmax)
for i, k in enumerate(kinds[:n]):
    if k in colours: cv2.rectangle(img, (x(i), m), (x(i + 1), H - m), colours[k], -1)
cv2.rectangle(img, (m, m), (W - m, H - m), (0, 0, 0), 1)
pts = np.array([[x(i), y(v)] for i, v in enumerate(w)], np.int32)
cv2.polylines(img, [pts], False, (160, 40, 0), 2)
cv2.putText(img, f"learned w_rgb per frame (0..{wmax:.3g}), hard201; shaded: exposure (red), blur (green), low texture (blue)",
            (m, 25), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 1)
cv2.imwrite(f"{out}/weights.png", img)
PY
