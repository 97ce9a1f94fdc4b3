#!/usr/bin/env bash
# Instance maps over whole sequences (issue 10), in one run on this machine:
# the built-in scene's 300-frame arc (seed 1) and its 1200-frame full orbit
# (seed 3), each mapped with
#   paper   - the paper's association (U against the rendered map) and p_o average
#   extent  - association against each instance's 3D footprint, merging
#   default - extent + p_o that ignores frames missing the instance (the default)
# then `eval iou` (per object: IoU, precision, recall, instances) and `eval recon`.
# Prints the Markdown tables and writes them to build/bench-inst/table.md.
# Usage: scripts/bench-instances.sh [THREADS]   (default 2)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
threads="${1:-2}"
out="$root/build/bench-inst"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
[ -f "$out/arc/groundtruth.txt" ] || "$bin" synth "$out/arc" --frames 300 --seed 1 > /dev/null
[ -f "$out/orbit/groundtruth.txt" ] || "$bin" synth "$out/orbit" --frames 1200 --seed 3 > /dev/null
echo '{"semantics": {"extent_association": false, "skip_missed_frames": false}}' > "$out/paper.json"
echo '{"semantics": {"skip_missed_frames": false}}' > "$out/extent.json"
for seq in arc orbit; do
  for v in paper extent default; do
    cfg=()
    [ "$v" != default ] && cfg=(--config "$out/$v.json")
    "$bin" run "$out/$seq" --out "$out/runs/$seq-$v" --overwrite --threads "$threads" --quiet "${cfg[@]}"
    "$bin" eval iou "$out/$seq" "$out/runs/$seq-$v" --json "$out/runs/$seq-$v/iou.json" > /dev/null
    "$bin" eval recon "$out/runs/$seq-$v" "$out/$seq/models" --gt-trajectory "$out/$seq/groundtruth.txt" \
      --json "$out/runs/$seq-$v/recon.json" > /dev/null
  done
done
/usr/bin/python3 - "$out" <<'PY' | tee "$out/table.md"
import json, sys
out = sys.argv[1]
def j(seq, v, f): return json.load(open(f"{out}/runs/{seq}-{v}/{f}"))
print("| sequence | variant | single-frame IoU | map IoU | gain | instances output | min precision | min recall | recon mm | semantics ms median / p95 |")
print("|---|---|---|---|---|---|---|---|---|---|")
for seq in ("arc", "orbit"):
    for v in ("paper", "extent", "default"):
        i, r, rep = j(seq, v, "iou.json"), j(seq, v, "recon.json"), j(seq, v, "report.json")
        t = rep["time_per_frame_ms"]["semantics"]
        objs = i["objects"]
        n = sum(o["map_instances"] for o in objs)
        print(f"| {seq} | {v} | {i['single_frame_iou']:.3f} | {i['map_iou']:.3f} | {i['map_iou'] - i['single_frame_iou']:+.3f} "
              f"| {n} for {len(objs)} objects | {min(o['map_precision'] for o in objs):.3f} "
              f"| {min(o['map_recall'] for o in objs):.3f} | {r['mean_mm']:.2f} | {t['median']:.2f} / {t['p95']:.2f} |")
for seq in ("arc", "orbit"):
    print()
    print(f"Per object, {seq}, default:")
    print()
    print("| gt id | class | single-frame IoU | map IoU | precision | recall | instances |")
    print("|---|---|---|---|---|---|---|")
    for o in j(seq, "default", "iou.json")["objects"]:
        print(f"| {o['gt_id']} | {o['class']} | {o['single_frame_iou']:.3f} | {o['map_iou']:.3f} | {o['map_precision']:.3f} "
              f"| {o['map_recall']:.3f} | {o['map_instances']} |")
PY
