#!/usr/bin/env bash
# Long local fuzzing: runs the targets in N parallel queues (default 2), each
# target for SECONDS (default 1800), niced, logging to build/fuzz/long-<target>.log.
#   scripts/fuzz-long.sh [SECONDS] [QUEUES]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-1800}"
queues="${2:-2}"
targets=(json config rgb_weight_model predictions ply tum camera ycb_meta)
"$root/scripts/fuzz.sh" 1 >/dev/null  # build and seed
build="$root/build/fuzz"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:allocator_may_return_null=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
run_queue() {
  local q="$1"
  for ((i = q; i < ${#targets[@]}; i += queues)); do
    local t="${targets[$i]}"
    nice -n 19 "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
      -print_final_stats=1 -artifact_prefix="$build/artifacts/long-${t}-" "$build/corpus/$t" \
      >"$build/long-$t.log" 2>&1 && echo "fuzz_$t: no finding" || echo "fuzz_$t: FINDING (see $build/long-$t.log)"
  done
}
for ((q = 0; q < queues; ++q)); do run_queue "$q" & done
wait
