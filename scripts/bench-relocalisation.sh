#!/usr/bin/env bash
# Relocalisation (issue 12): sequences with 45 consecutive frames removed from
# their lists (scripts/make-gap-sequence.sh), mapped with and without
# relocalisation (relocalisation.enabled), and the same sequences whole, for
# what relocalisation costs where nothing is lost. Per run: frames lost, the
# first tracked frame after the gap, ATE of the tracked frames from there on,
# ATE of the whole trajectory.txt, surfels, median total time and the loop
# stage's median, p95 and largest time per frame.
# Results in build/bench-reloc/; table in docs/benchmarks.md.
#   scripts/bench-relocalisation.sh [DATA_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
data="${1:-$root/../shared/data}"
out="$root/build/bench-reloc"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" release
bin="$root/build/release/apps/instamap"
mkdir -p "$out"
echo '{"relocalisation": {"enabled": false}}' > "$out/off.json"
[ -f "$out/synthetic/groundtruth.txt" ] || "$bin" synth "$out/synthetic" --frames 300 --seed 1 > /dev/null
seven="$data/7scenes_redkitchen_0000-0599"
[ -d "$seven" ] || { echo "bench-relocalisation: no data at $seven" >&2; exit 1; }
gap() {  # name src first
  [ -d "$out/$1" ] || "$root/scripts/make-gap-sequence.sh" "$2" "$out/$1" "$3" 45
}
gap syn-gap60 "$out/synthetic" 60
gap syn-gap150 "$out/synthetic" 150
gap syn-gap200 "$out/synthetic" 200
gap 7sc-gap300 "$seven" 300
run() {  # name sequence first_after_gap(-1 = none) on|off
  local dir="$out/runs/$1-$4" cfg=()
  [ "$4" = off ] && cfg=(--config "$out/off.json")
  "$bin" run "$2" --out "$dir" --overwrite --threads 2 --quiet --detections none --no-masks --report-points 0 "${cfg[@]}"
  /usr/bin/python3 - "$dir" "$3" "$bin" "$2" "$1-$4" <<'PY'
import csv, json, subprocess, sys
d, first, bin_, seq, name = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
r = json.load(open(f"{d}/report.json"))
lost = {l["frame"] for l in r["lost"]}
lines = [l for l in open(f"{d}/trajectory.txt") if not l.startswith("#")]
loop = [float(x["loop_ms"]) for x in csv.DictReader(open(f"{d}/frame_times.csv"))]
res = {"run": name, "frames": len(lines), "lost": len(lost), "lost_at_end": r["lost_at_end"],
       "relocalisations": len(r["relocalisations"]), "keyframes": r["keyframes"],
       "ate_whole": round(r["ate"]["rmse"], 4), "surfels": r["surfels"]["total"],
       "total_median_ms": round(r["time_per_frame_ms"]["total"]["median"], 1),
       "loop_median_ms": round(r["time_per_frame_ms"]["loop"]["median"], 2),
       "loop_p95_ms": round(r["time_per_frame_ms"]["loop"]["p95"], 2), "loop_max_ms": round(max(loop), 1)}
if first >= 0:
    resumed = next((i for i in range(first, len(lines)) if i not in lost), None)
    res["resumed_after_gap_frames"] = None if resumed is None else resumed - first
    if resumed is not None:
        after = [l for i, l in enumerate(lines) if i >= resumed and i not in lost]
        open(f"{d}/after_gap.txt", "w").writelines(after)
        o = subprocess.run([bin_, "eval", "ate", f"{seq}/groundtruth.txt", f"{d}/after_gap.txt"], capture_output=True, text=True).stdout
        res["ate_after_gap"] = float(o.split()[2]) if o.startswith("ATE") else None
print(json.dumps(res))
PY
}
{
for m in on off; do
  run syn-gap60 "$out/syn-gap60" 60 $m
  run syn-gap150 "$out/syn-gap150" 150 $m
  run syn-gap200 "$out/syn-gap200" 200 $m
  run 7sc-gap300 "$out/7sc-gap300" 300 $m
  run syn-whole "$out/synthetic" -1 $m
  run 7sc-whole "$seven" -1 $m
done
} | tee "$out/results.jsonl"
