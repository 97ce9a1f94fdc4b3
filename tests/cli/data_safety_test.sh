#!/usr/bin/env bash
# End-to-end checks that no instamap command destroys or mixes up a user's
# data (issue 9): output-folder policy, atomic outputs on a full disk, thread
# and size bounds, and the one-line errors of bad input.
#   data_safety_test.sh INSTAMAP_EXE WORK_DIR
set -uo pipefail
exe="$1"
work="$2"
rm -rf "$work"
mkdir -p "$work"
failures=0
passes=0

fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
pass() { passes=$((passes + 1)); }

# expect CODE REGEX -- command...: exit status CODE ("nonzero" for any
# failure), stderr matching REGEX on exactly one line.
expect() {
  local code="$1" re="$2"
  shift 3
  local err rc
  err="$("$@" 2>&1 >/dev/null)"
  rc=$?
  if [ "$code" = nonzero ]; then
    [ $rc -ne 0 ] || { fail "expected failure: $* (exit 0)"; return; }
  elif [ $rc -ne "$code" ]; then
    fail "expected exit $code, got $rc: $*"$'\n'"$err"
    return
  fi
  if [ -n "$re" ]; then
    grep -Eq -- "$re" <<<"$err" || { fail "stderr does not match '$re': $*"$'\n'"$err"; return; }
    [ "$(grep -c . <<<"$err")" -le 1 ] || { fail "error is not one line: $*"$'\n'"$err"; return; }
  fi
  pass
}
check() {  # check DESCRIPTION test-expression...
  local what="$1"
  shift
  if "$@"; then pass; else fail "$what"; fi
}
digest() { (cd "$1" && find . -type f ! -name '.instamap.json' -print0 | sort -z | xargs -0 sha256sum); }

seq="$work/seq"
"$exe" synth "$seq" --frames 6 --width 64 --height 48 >/dev/null || { echo "synth failed" >&2; exit 1; }
before="$(digest "$seq")"

# 1. synth never writes over an existing dataset (nor into any non-empty folder).
expect 1 "seq: .*(nothing was written)" -- "$exe" synth "$seq" --frames 2 --width 64 --height 48
mkdir -p "$work/userdata" && echo keep > "$work/userdata/notes.txt"
expect 1 "userdata: is not empty" -- "$exe" synth "$work/userdata" --frames 2 --width 64 --height 48
check "synth left the user's file alone" grep -q keep "$work/userdata/notes.txt"
expect 1 "size 100000x100000 is outside 16\.\.8192 pixels per side" -- "$exe" synth "$work/huge" --width 100000 --height 100000
check "no folder for a refused synth" test ! -e "$work/huge"

# 2. run never writes into, over or around its input sequence.
expect 1 "is the input" -- "$exe" run "$seq" --out "$seq" --quiet
expect 1 "lies inside the input" -- "$exe" run "$seq" --out "$seq/out" --quiet
expect 1 "contains the input" -- "$exe" run "$seq" --out "$work" --quiet
expect 1 "is not empty and holds no instamap run" -- "$exe" run "$seq" --out "$work/userdata" --quiet
check "the sequence is unchanged" test "$(digest "$seq")" = "$before"
check "no output inside the sequence" test ! -e "$seq/out"

# 3. an earlier run is replaced only with --overwrite, and then leaves nothing stale.
"$exe" run "$seq" --out "$work/run" --quiet --threads 2 || fail "first run"
check "5+ masks in the first run" test "$(ls "$work/run/masks" | wc -l)" -eq 6
echo mine > "$work/run/my_notes.txt"
expect 1 "holds an earlier instamap run output; pass --overwrite" -- "$exe" run "$seq" --out "$work/run" --frames 2 --quiet
check "refused run kept the earlier masks" test "$(ls "$work/run/masks" | wc -l)" -eq 6
"$exe" run "$seq" --out "$work/run" --frames 2 --quiet --overwrite --threads 2 || fail "overwrite run"
check "overwrite left exactly 2 masks" test "$(ls "$work/run/masks" | wc -l)" -eq 2
check "overwrite kept the user's own file" grep -q mine "$work/run/my_notes.txt"
check "the run is marked complete" grep -q '"state": "complete"' "$work/run/.instamap.json"
"$exe" eval iou "$seq" "$work/run" >/dev/null || fail "eval iou on the 2-frame run"
"$exe" run "$seq" --out "$work/run" --quiet --overwrite --detections none --threads 2 || fail "geometry-only overwrite"
check "geometry-only run left no instances.json" test ! -e "$work/run/instances.json"
check "geometry-only run left no masks/" test ! -e "$work/run/masks"
check "geometry-only run left no objects/" test ! -e "$work/run/objects"

# 4. a killed run is recognisable, and eval refuses it.
"$exe" synth "$work/long" --frames 200 --width 160 --height 120 >/dev/null || fail "synth long"
"$exe" run "$work/long" --out "$work/killed" --quiet --threads 1 &
pid=$!
for _ in $(seq 1 100); do
  [ -s "$work/killed/trajectory.txt" ] && [ "$(wc -l <"$work/killed/trajectory.txt")" -gt 3 ] && break
  sleep 0.1
done
kill -9 "$pid" 2>/dev/null
wait "$pid" 2>/dev/null
check "a killed run has no report.json" test ! -e "$work/killed/report.json"
check "a killed run's marker says running" grep -q '"state": "running"' "$work/killed/.instamap.json"
expect 1 "the run did not finish" -- "$exe" eval iou "$work/long" "$work/killed"

# 5. a mask missing from a finished run is an error, not a skipped frame.
rm "$work/run/masks/"* 2>/dev/null
"$exe" run "$seq" --out "$work/run" --quiet --overwrite --threads 2 || fail "rerun"
rm "$(ls -d "$work/run/masks/"* | head -n 3 | tail -n 1)"
expect 1 "\.png: missing: the run processed frame 2" -- "$exe" eval iou "$seq" "$work/run"

# 6. a full disk (a file-size limit stands in for it) fails the run, naming the file.
for limit in 0 4 16; do
  out="$work/full_$limit"
  err="$(bash -c 'trap "" XFSZ; ulimit -f '"$limit"'; exec "$0" "$@"' "$exe" run "$seq" --out "$out" --quiet --threads 2 2>&1 >/dev/null)"
  rc=$?
  if [ $rc -eq 0 ]; then
    fail "run under a ${limit} KiB file limit exited 0"
  elif ! grep -Eq "$out/[^:]+: write failed" <<<"$err"; then
    fail "full-disk error does not name the file: $err"
  else
    pass
  fi
  check "full disk ($limit KiB): no report.json passed off as complete" test ! -e "$out/report.json"
  check "full disk ($limit KiB): no zero-byte result" test -z "$(find "$out" -type f -size 0 ! -name trajectory.txt)"
  check "full disk ($limit KiB): no temporaries left" test -z "$(find "$out" -name '.*.tmp-*')"
done
err="$(bash -c 'trap "" XFSZ; ulimit -f 0; exec "$0" "$@"' "$exe" eval ate "$seq/groundtruth.txt" "$seq/groundtruth.txt" --json "$work/ate.json" 2>&1 >/dev/null)"
check "eval --json on a full disk names the file" grep -q "ate.json: write failed" <<<"$err"

# 7. outputs of eval and train-weight never overwrite an input.
expect 1 "groundtruth.txt: is an input" -- "$exe" eval ate "$seq/groundtruth.txt" "$seq/groundtruth.txt" --json "$seq/groundtruth.txt"
expect 1 "lies inside the input folder" -- "$exe" train-weight "$seq" --out "$seq/model.json" --quiet
check "the sequence is still unchanged" test "$(digest "$seq")" = "$before"

# 8. bounds and messages.
expect 2 "--threads: 1000000 is more than the [0-9]+ accepted" -- "$exe" run "$seq" --out "$work/t" --threads 1000000
expect 2 "--threads: 1000000 is more than" -- "$exe" train-weight "$seq" --out "$work/t.json" --threads 1000000
for kv in "map cell_size 0" "map cell_size -1" "map cell_size 1e-9" "tracker iterations_level0 -1" "map capacity 0" \
          "preprocess min_depth 5"; do
  set -- $kv
  printf '{"%s": {"%s": %s}}' "$1" "$2" "$3" >"$work/bad.json"
  expect 1 "bad.json: $1\.$2 (is|must)" -- "$exe" run "$seq" --out "$work/t" --config "$work/bad.json"
done
mkdir -p "$work/notafile"
expect 1 "notafile: is a folder, not a file" -- "$exe" run "$seq" --out "$work/t" --config "$work/notafile"
expect 1 "groundtruth.txt: is a file, not a predictions folder" -- "$exe" run "$seq" --out "$work/t" --predictions "$seq/groundtruth.txt"
expect 2 "--rgb-weight learned: needs a model file name" -- "$exe" run "$seq" --out "$work/t" --rgb-weight learned:
expect 2 "--w-max: must be non-negative" -- "$exe" train-weight "$seq" --out "$work/t.json" --w-max -5
check "refused commands created no output folder" test ! -e "$work/t"

echo "data_safety_test: $passes passed, $failures failed"
[ $failures -eq 0 ]
