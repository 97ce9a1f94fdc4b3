#!/usr/bin/env bash
# Main job on the built-in synthetic scene: installs missing packages, builds
# (Release) and runs `instamap demo`. Extra arguments go to the demo.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
"$root/scripts/install-deps.sh"
"$root/scripts/build.sh" release
exec "$root/build/release/apps/instamap" demo --work "$root/build/demo" "$@"
