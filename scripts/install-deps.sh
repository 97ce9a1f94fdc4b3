#!/usr/bin/env bash
# Installs the Debian 12 packages instamap needs. Idempotent: does nothing
# (and needs no network or root) when every package is already installed.
set -euo pipefail
packages=(
  g++ cmake ninja-build pkg-config
  libeigen3-dev libopencv-dev libpcl-dev libflann-dev libceres-dev libmatio-dev
  zlib1g-dev clang
  libhwy-dev  # Google Highway: the SIMD kernels' runtime dispatch
  libgtest-dev libgmock-dev libbenchmark-dev
  python3-torchvision  # tests of scripts/export_maskrcnn.py
  python3-dev python3-numpy pybind11-dev python3-pybind11 python3-pytest  # the Python API and its tests
  libjs-three  # three.js r111, compiled into the viewer page (docs/viewer.md)
  chromium     # the viewer page's browser tests (label browser)
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "install-deps: installing ${missing[*]}" >&2
sudo=""
[ "$(id -u)" -ne 0 ] && sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
