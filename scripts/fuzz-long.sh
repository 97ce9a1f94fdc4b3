#!/usr/bin/env bash
# Long local fuzzing: every target for SECONDS (default 1800) in QUEUES
# parallel queues (default 2), niced; scripts/fuzz.sh does the work (logs in
# build/fuzz/fuzz_<target>.log, findings in build/fuzz/artifacts/).
#   scripts/fuzz-long.sh [SECONDS] [QUEUES]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
FUZZ_QUEUES="${2:-2}" exec nice -n 19 "$root/scripts/fuzz.sh" "${1:-1800}"
