#!/usr/bin/env bash
# Instance maps over whole sequences (issue 10), in one run on this machine.
# Sequences of the built-in scene: its 300-frame arc (seed 1) with the three
# simulated detector error models (under-segmenting, bleeding, Mask R-CNN-like
# coarse masks), and its 1200-frame full orbit (seed 3, under-segmenting).
# Each is mapped with
#   paper   - the paper's association (U against the rendered map) and p_o average
#   extent  - association against each instance's 3D footprint, merging
#   default - extent + p_o that ignores frames missing an established instance
#   cut     - default + masks cut at depth edges and creases (semantics.geometric_cut)
# then `eval iou` (per object: IoU, precision, recall, instances, area) and
# `eval recon`. Prints the Markdown tables and writes build/bench-inst/table.md.
# Usage: scripts/bench-instances.sh [THREADS]   (default 2)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
threads="${1:-2}"
out="$root/build/bench-inst"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
[ -f "$out/arc/groundtruth.txt" ] || "$bin" synth "$out/arc" --frames 300 --seed 1 > /dev/null
[ -f "$out/arc-bleed/groundtruth.txt" ] || "$bin" synth "$out/arc-bleed" --frames 300 --seed 1 --detector bleed > /dev/null
[ -f "$out/arc-coarse/groundtruth.txt" ] || "$bin" synth "$out/arc-coarse" --frames 300 --seed 1 --detector coarse > /dev/null
[ -f "$out/orbit/groundtruth.txt" ] || "$bin" synth "$out/orbit" --frames 1200 --seed 3 > /dev/null
echo '{"semantics": {"extent_association": false, "skip_missed_frames": false}}' > "$out/paper.json"
echo '{"semantics": {"skip_missed_frames": false}}' > "$out/extent.json"
echo '{"semantics": {"geometric_cut": true}}' > "$out/cut.json"
runs=(arc:paper arc:extent arc:default arc:cut arc-bleed:paper arc-bleed:default arc-bleed:cut
      arc-coarse:paper arc-coarse:default arc-coarse:cut orbit:paper orbit:extent orbit:default orbit:cut)
for rv in "${runs[@]}"; do
  seq="${rv%%:*}" v="${rv##*:}"
  dir="$out/runs/$seq-$v"
  cfg=()
  [ "$v" != default ] && cfg=(--config "$out/$v.json")
  # A finished run is kept (delete build/bench-inst/runs to map again); the evaluations always rerun.
  grep -qs '"state": "complete"' "$dir/.instamap.json" ||
    "$bin" run "$out/$seq" --out "$dir" --overwrite --threads "$threads" --quiet "${cfg[@]}"
  "$bin" eval iou "$out/$seq" "$dir" --json "$dir/iou.json" > /dev/null
  "$bin" eval recon "$dir" "$out/$seq/models" --gt-trajectory "$out/$seq/groundtruth.txt" --json "$dir/recon.json" > /dev/null
done
/usr/bin/python3 - "$out" "${runs[@]}" <<'PY' | tee "$out/table.md"
import json, sys
out, runs = sys.argv[1], [r.split(":") for r in sys.argv[2:]]
def j(seq, v, f): return json.load(open(f"{out}/runs/{seq}-{v}/{f}"))
print("| sequence | variant | single-frame IoU | map IoU | gain | small objects: single / map / gain | instances output | min precision | min recall | recon mm | semantics ms median / p95 |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for seq, v in runs:
    i, r, rep = j(seq, v, "iou.json"), j(seq, v, "recon.json"), j(seq, v, "report.json")
    t = rep["time_per_frame_ms"]["semantics"]
    objs = i["objects"]
    small = [o for o in objs if o.get("area_fraction", 1) < 0.01]
    if small:
        ss = sum(o["single_frame_iou"] * o["frames"] for o in small) / sum(o["frames"] for o in small)
        sm = sum(o["map_iou"] * o["frames"] for o in small) / sum(o["frames"] for o in small)
        st = f"{ss:.3f} / {sm:.3f} / {sm - ss:+.3f} ({len(small)})"
    else:
        st = "none"
    n = sum(o["map_instances"] for o in objs)
    print(f"| {seq} | {v} | {i['single_frame_iou']:.3f} | {i['map_iou']:.3f} | {i['map_iou'] - i['single_frame_iou']:+.3f} "
          f"| {st} | {n} for {len(objs)} objects | {min(o['map_precision'] for o in objs):.3f} "
          f"| {min(o['map_recall'] for o in objs):.3f} | {r['mean_mm']:.2f} | {t['median']:.2f} / {t['p95']:.2f} |")
for seq in sorted({s for s, _ in runs}):
    print()
    print(f"Per object, {seq}, default:")
    print()
    print("| gt id | class | image share | single-frame IoU | map IoU | precision | recall | instances |")
    print("|---|---|---|---|---|---|---|---|")
    for o in j(seq, "default", "iou.json")["objects"]:
        print(f"| {o['gt_id']} | {o['class']} | {100 * o.get('area_fraction', 0):.1f} % | {o['single_frame_iou']:.3f} "
              f"| {o['map_iou']:.3f} | {o['map_precision']:.3f} | {o['map_recall']:.3f} | {o['map_instances']} |")
PY
