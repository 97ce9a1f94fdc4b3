#!/usr/bin/env bash
# The whole test suite: installs missing packages, then builds and runs
# ctest in two configurations: Release with warnings as errors (all tests,
# including the installed-package consumer and the `realdata` tests on
# ../shared/data), and ASan+UBSan (all but the package tests); then every
# libFuzzer target for a bounded time (clang, ASan+UBSan; FUZZ_SECONDS, 25 s each).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
jobs="$(nproc)"
"$root/scripts/install-deps.sh"

# ctest -j N runs N tests at once, each with N OpenMP threads, on N cores:
# threads that spin while they wait (libgomp's default) take the cores the
# other tests need. Passive waiting took the Release ctest from 169 s to
# 111 s on 2 cores (2026-12-20); it changes no result.
export OMP_WAIT_POLICY=passive

echo "== Release (-O3, -Werror)"
"$root/scripts/build.sh" release
(cd "$root/build/release" && ctest --output-on-failure -j "$jobs")

echo "== ASan + UBSan"
"$root/scripts/build.sh" asan
# intercept_tls_get_addr=0: the sanitizer runtime of GCC 12 can take a block of
# glibc's dynamic TLS for a bogus range and crash in LeakSanitizer's tracer at
# exit ("Tracer caught signal 11", google/sanitizers#1322); it did for one
# layout of `instamap run --detections none` on 2026-12-20. Dynamic TLS then
# goes unscanned, which could only add leak reports, never hide one.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:intercept_tls_get_addr=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
(cd "$root/build/asan" && ctest --output-on-failure -j "$jobs" -LE package)

echo "== Fuzzing (${FUZZ_SECONDS:-25} s per target)"
"$root/scripts/fuzz.sh" "${FUZZ_SECONDS:-25}"
