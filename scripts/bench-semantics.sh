#!/usr/bin/env bash
# Semantic mapping measurements for docs/benchmarks.md, in one run on this
# machine: the built-in synthetic scene (300 frames, seed 1) with its
# simulated predictions, mapped with boundary refinement on and off (and with
# the latest-mask labelling rule instead of the majority vote), then
# `eval iou` and `eval recon`. Prints the Markdown table and writes it to
# build/bench-sem/table.md, with the raw outputs beside it.
# Usage: scripts/bench-semantics.sh
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
out="$root/build/bench-sem"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
seq="$out/synthetic"
[ -f "$seq/groundtruth.txt" ] || "$bin" synth "$seq" --frames 300 --seed 1 > /dev/null
echo '{"fusion": {"label_vote": false}}' > "$out/no_vote.json"
run() {  # name [extra args]
  local name=$1; shift
  "$bin" run "$seq" --out "$out/$name" --overwrite --threads 2 --quiet "$@"
  "$bin" eval iou "$seq" "$out/$name" --json "$out/$name/iou.json" > "$out/$name/iou.txt"
  "$bin" eval recon "$out/$name" "$seq/models" --gt-trajectory "$seq/groundtruth.txt" --json "$out/$name/recon.json" \
    > "$out/$name/recon.txt"
  "$bin" eval ate "$seq/groundtruth.txt" "$out/$name/trajectory.txt" --json "$out/$name/ate.json" > /dev/null
}
run refine
run no_refine --no-refine
run no_vote --config "$out/no_vote.json"
"$bin" run "$seq" --out "$out/geometry" --overwrite --threads 2 --quiet --detections none

/usr/bin/python3 - "$out" <<'PY' | tee "$out/table.md"
import json, sys
out = sys.argv[1]
def j(name, f): return json.load(open(f"{out}/{name}/{f}"))
iou = {n: j(n, "iou.json") for n in ("refine", "no_refine", "no_vote")}
rec = {n: j(n, "recon.json") for n in ("refine", "no_refine", "no_vote")}
sem = j("refine", "report.json")["semantics"]
geo = j("geometry", "report.json")["time_per_frame_ms"]["total"]["median"]
tot = j("refine", "report.json")["time_per_frame_ms"]["total"]["median"]
mem = sem["class_probability_memory"]
s = iou["refine"]["single_frame_iou"]
print("| measure | value | target |")
print("|---|---|---|")
print(f"| mean IoU, single-frame predictions | {s:.3f} | |")
print(f"| mean IoU, map reprojected (refinement on) | {iou['refine']['map_iou']:.3f} | >= single-frame + 0.15 |")
print(f"| map minus single-frame | {iou['refine']['map_iou'] - s:+.3f} | >= +0.15 |")
print(f"| mean IoU, map, --no-refine | {iou['no_refine']['map_iou']:.3f} | below refinement on |")
print(f"| mean IoU, map, latest-mask labels (fusion.label_vote false) | {iou['no_vote']['map_iou']:.3f} | |")
for n in ("refine", "no_refine"):
    objs = rec[n]["objects"]
    before = sum(o["aligned_mm"] for o in objs) / max(len(objs), 1)
    print(f"| reconstruction error, {n.replace('_', ' ')} ({len(objs)} objects): after ICP / ATE alignment only "
          f"| {rec[n]['mean_mm']:.2f} / {before:.2f} mm | <= 5 mm |")
print(f"| semantics per frame, median / p95 (2 threads, 640x480) | {sem['semantics_ms']['median']:.2f} / "
      f"{sem['semantics_ms']['p95']:.2f} ms | <= 10 ms |")
print(f"| reading a frame's predictions (PNG masks), median | {sem['detection_input_ms']['median']:.2f} ms | |")
print(f"| whole frame, median, semantic / geometry-only run | {tot:.1f} / {geo:.1f} ms | |")
print(f"| class probabilities: per instance / per-surfel equivalent | {mem['per_instance_bytes']} B / "
      f"{mem['per_surfel_equivalent_bytes']} B = {100 * mem['ratio']:.4f} % | paper: 5.7 % |")
print(f"| instances created / output, detections | {sem['instances']} / {len(rec['refine']['objects']) + len(rec['refine']['unmatched'])}, {sem['detections']} | |")
print()
print("Per object (refinement on):")
print()
print("| gt id | class | frames | single-frame IoU | map IoU | recon mm (model) |")
print("|---|---|---|---|---|---|")
by_model = {o["model"]: o for o in rec["refine"]["objects"]}
for o in iou["refine"]["objects"]:
    r = by_model.get(str(o["gt_id"]))
    rs = f"{r['mean_mm']:.2f}" if r else "-"
    print(f"| {o['gt_id']} | {o['class']} | {o['frames']} | {o['single_frame_iou']:.3f} | {o['map_iou']:.3f} | {rs} |")
PY
