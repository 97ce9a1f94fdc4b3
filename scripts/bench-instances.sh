#!/usr/bin/env bash
# Instance maps over whole sequences (issue 10), in one run on this machine.
# Sequences of the built-in scene: its 300-frame arc (seed 1) with the three
# simulated detector error models (under-segmenting, bleeding, Mask R-CNN-like
# coarse masks), and its 1200-frame full orbit (seed 3, under-segmenting).
#
# The arcs are mapped with every combination of
#   boundary: outline (masks moved to depth edges and creases, then the
#             paper's refinement, and label islands dropped; the default) |
#             paper (the paper's refinement only) | none
#   p_o:      new (frames that missed an established instance are skipped;
#             the default) | paper (averaged over every observing frame)
# plus `outline-new-nogate` (the default map, masks the plain reprojection
# without the depth gate), and the orbit with `paper` (the paper's
# association, p_o, refinement and plain reprojected masks), `default` and
# `default-nogate`. Every run uses THREADS OpenMP threads, JOBS runs at a time;
# then the arc's and the orbit's defaults are mapped once more alone with 2
# threads for the semantic step's time. Each run is followed by `eval iou` (per object: IoU,
# precision, recall, instances, area) and `eval recon`. Prints the Markdown
# tables and writes build/bench-inst/table.md.
# Usage: scripts/bench-instances.sh [THREADS] [JOBS]   (default 1 2)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
threads="${1:-1}"
jobs="${2:-2}"
out="$root/build/bench-inst"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out/config"
[ -f "$out/arc/groundtruth.txt" ] || "$bin" synth "$out/arc" --frames 300 --seed 1 > /dev/null
[ -f "$out/arc-bleed/groundtruth.txt" ] || "$bin" synth "$out/arc-bleed" --frames 300 --seed 1 --detector bleed > /dev/null
[ -f "$out/arc-coarse/groundtruth.txt" ] || "$bin" synth "$out/arc-coarse" --frames 300 --seed 1 --detector coarse > /dev/null
[ -f "$out/orbit/groundtruth.txt" ] || "$bin" synth "$out/orbit" --frames 1200 --seed 3 > /dev/null
cfg() { echo "{\"semantics\": {$2}}" > "$out/config/$1.json"; }
cfg default ''
cfg paper '"extent_association": false, "skip_missed_frames": false, "outline": false, "islands": false, "mask_depth_gate": false'
cfg default-nogate '"mask_depth_gate": false'
cfg outline-new ''
cfg outline-new-nogate '"mask_depth_gate": false'
cfg outline-paper '"skip_missed_frames": false'
cfg paper-new '"outline": false, "islands": false'
cfg paper-paper '"outline": false, "skip_missed_frames": false, "islands": false'
cfg none-new '"outline": false, "refine": false, "islands": false'
cfg none-paper '"outline": false, "refine": false, "skip_missed_frames": false, "islands": false'
runs=()
for seq in arc arc-bleed arc-coarse; do
  for v in outline-new outline-new-nogate outline-paper paper-new paper-paper none-new none-paper; do runs+=("$seq:$v"); done
done
runs+=(orbit:paper orbit:default orbit:default-nogate)
map_one() {  # SEQ:VARIANT [THREADS] [RUN-NAME]
  local seq="${1%%:*}" v="${1##*:}" t="${2:-$threads}" name="${3:-${1%%:*}-${1##*:}}"
  local dir="$out/runs/$name"
  # A finished run of this binary is kept (delete build/bench-inst/runs to map again).
  if ! grep -qs '"state": "complete"' "$dir/.instamap.json" || [ "$bin" -nt "$dir/report.json" ]; then
    "$bin" run "$out/$seq" --out "$dir" --overwrite --threads "$t" --quiet --config "$out/config/$v.json"
  fi
  "$bin" eval iou "$out/$seq" "$dir" --json "$dir/iou.json" > /dev/null
  "$bin" eval recon "$dir" "$out/$seq/models" --gt-trajectory "$out/$seq/groundtruth.txt" --json "$dir/recon.json" > /dev/null
}
export -f map_one
export out bin threads
# The orbit runs first: they are the longest.
printf '%s\n' orbit:paper orbit:default orbit:default-nogate "${runs[@]:0:21}" | xargs -P "$jobs" -I{} bash -c 'map_one "$@"' _ {}
map_one arc:default 2 arc-default-2threads
map_one orbit:default 2 orbit-default-2threads
/usr/bin/python3 - "$out" "${runs[@]}" <<'PY' | tee "$out/table.md"
import json, sys
out, runs = sys.argv[1], [r.split(":") for r in sys.argv[2:]]
def j(name, f): return json.load(open(f"{out}/runs/{name}/{f}"))
def row(seq, v, name):
    i, r, rep = j(name, "iou.json"), j(name, "recon.json"), j(name, "report.json")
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
    mp = sum(o["map_precision"] for o in objs) / len(objs)
    mr = sum(o["map_recall"] for o in objs) / len(objs)
    print(f"| {seq} | {v} | {i['single_frame_iou']:.3f} | {i['map_iou']:.3f} | {i['map_iou'] - i['single_frame_iou']:+.3f} "
          f"| {st} | {n} for {len(objs)} | {mp:.3f} / {min(o['map_precision'] for o in objs):.3f} "
          f"| {mr:.3f} / {min(o['map_recall'] for o in objs):.3f} | {r['mean_mm']:.2f} | {t['median']:.2f} / {t['p95']:.2f} |")
print("| sequence | boundary-p_o | single-frame IoU | map IoU | gain | small objects: single / map / gain | instances | precision mean / min | recall mean / min | recon mm | semantics ms median / p95 |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for seq, v in runs:
    row(seq, v, f"{seq}-{v}")
row("arc", "outline-new, 2 threads alone", "arc-default-2threads")
row("orbit", "default, 2 threads alone", "orbit-default-2threads")
for seq, v in [("arc", "outline-new"), ("arc-bleed", "outline-new"), ("arc-coarse", "outline-new"), ("orbit", "default")]:
    print()
    print(f"Per object, {seq}, default:")
    print()
    print("| gt id | class | image share | single-frame IoU | map IoU | precision | recall | instances |")
    print("|---|---|---|---|---|---|---|---|")
    for o in j(f"{seq}-{v}", "iou.json")["objects"]:
        print(f"| {o['gt_id']} | {o['class']} | {100 * o.get('area_fraction', 0):.1f} % | {o['single_frame_iou']:.3f} "
              f"| {o['map_iou']:.3f} | {o['map_precision']:.3f} | {o['map_recall']:.3f} | {o['map_instances']} |")
PY
