#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan + UBSan, coverage-instrumented
# parsers) into build/fuzz and runs each for a bounded time on a working copy
# of its seed corpus (tests/fuzz/corpus/<target>, plus generated binary seeds).
# The targets run in FUZZ_QUEUES parallel queues (default $(nproc)).
# Every target runs; the script then fails if any found a crash, leak,
# timeout or out-of-memory, and the input that caused it is left in
# build/fuzz/artifacts/.
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     (default 25 s, all targets)
# Longer local runs: scripts/fuzz.sh 1800 ply    (docs/fuzzing.md)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-25}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(json config rgb_weight_model predictions ply tum camera ycb_meta)
build="$root/build/fuzz"
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
CC=clang CXX=clang++ cmake -S "$root" -B "$build" "${gen[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  "-DCMAKE_CXX_FLAGS_RELWITHDEBINFO=-O2 -gline-tables-only -DNDEBUG" \
  -DINSTAMAP_FUZZ=ON -DINSTAMAP_BUILD_TESTS=OFF >/dev/null
cmake --build "$build" --parallel "$(nproc)" --target fuzz_make_seeds "${targets[@]/#/fuzz_}"
"$build/tests/fuzz/fuzz_make_seeds" "$build/seeds"
mkdir -p "$build/artifacts"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
queues="${FUZZ_QUEUES:-$(nproc)}"
for t in "${targets[@]}"; do
  corpus="$build/corpus/$t"
  mkdir -p "$corpus"
  rm -f "$build/fuzz_$t.log"
  cp -n "$root/tests/fuzz/corpus/$t/"* "$corpus/" 2>/dev/null || true
  [ -d "$build/seeds/$t" ] && cp -n "$build/seeds/$t/"* "$corpus/" 2>/dev/null || true
done
# One libFuzzer process is single-threaded: the targets run in parallel
# queues, each target still for the full SECONDS. Every target runs; each
# finding is reported at the end.
run_queue() {
  local q="$1" i t
  for ((i = q; i < ${#targets[@]}; i += queues)); do
    t="${targets[$i]}"
    "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
      -print_final_stats=1 -artifact_prefix="$build/artifacts/${t}-" "$build/corpus/$t" \
      >"$build/fuzz_$t.log" 2>&1 || echo "$t" >"$build/fuzz_$t.failed"
  done
}
echo "== ${#targets[@]} targets for ${seconds} s each, ${queues} at a time"
rm -f "$build"/fuzz_*.failed
pids=()
for ((q = 0; q < queues && q < ${#targets[@]}; ++q)); do
  run_queue "$q" &
  pids+=("$!")
done
for pid in "${pids[@]}"; do wait "$pid"; done
status=0
for t in "${targets[@]}"; do
  log="$build/fuzz_$t.log"
  [ -f "$log" ] || continue
  echo "fuzz_$t: $(grep -E "stat::number_of_executed_units|stat::peak_rss_mb" "$log" | tr '\n' ' ')"
done
for t in "${targets[@]}"; do
  [ -f "$build/fuzz_$t.failed" ] || continue
  tail -n 60 "$build/fuzz_$t.log"
  echo "fuzz_$t: FAILED (input in $build/artifacts/)" >&2
  status=1
done
[ "$status" -eq 0 ] || exit 1
echo "fuzz: ${#targets[@]} targets, ${seconds} s each, no finding"
