#!/usr/bin/env bash
# Configures and builds one configuration into build/<name>.
#   scripts/build.sh [release|asan] [extra cmake args...]
#   release: -O3, warnings as errors.  asan: -O1 with ASan + UBSan and line tables
#   only (-g1: stack traces name functions, files and lines; no variable info,
#   which made the build about 1.6x slower).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
kind="${1:-release}"
shift || true
case "$kind" in
  release) args=(-DCMAKE_BUILD_TYPE=Release -DINSTAMAP_WERROR=ON) ;;
  asan) args=(-DCMAKE_BUILD_TYPE=Debug "-DCMAKE_CXX_FLAGS_DEBUG=-O1 -g1" -DINSTAMAP_WERROR=ON -DINSTAMAP_SANITIZE=ON) ;;
  *) echo "build.sh: unknown configuration '$kind' (release|asan)" >&2; exit 2 ;;
esac
gen=()
command -v ninja >/dev/null 2>&1 && gen=(-G Ninja)
cmake -S "$root" -B "$root/build/$kind" "${gen[@]}" "${args[@]}" "$@" >/dev/null
cmake --build "$root/build/$kind" --parallel "$(nproc)"
