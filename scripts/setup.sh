#!/usr/bin/env bash
# Installs the Debian packages pneuforce needs when they are missing, then configures and builds
# (Release, ccache when present). Sourced by scripts/demo.sh and scripts/test.sh; run as root on a
# fresh Debian 12 machine from the repository root. Usage: scripts/setup.sh [--tests] [TARGET...]
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PNEUFORCE_BUILD_DIR:-$ROOT/build}"
# ccache keys on paths relative to the checkout, so a fresh clone elsewhere (CI) reuses the cache.
export CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=true

BUILD_PACKAGES=(g++ cmake ninja-build ccache pkg-config git libeigen3-dev libceres-dev libnlopt-cxx-dev
  libsqlite3-dev sqlite3 libcli11-dev nlohmann-json3-dev libtomlplusplus-dev libcomedi-dev
  libmatio-dev)
TEST_PACKAGES=(libgtest-dev libgmock-dev libbenchmark-dev fuzzylite chromium clang libclang-rt-14-dev)

install_missing() {
  local missing=()
  for pkg in "$@"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "setup: installing ${missing[*]}" >&2
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq >&2
    apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
  fi
}

with_tests=OFF
if [ "${1:-}" = "--tests" ]; then
  with_tests=ON
  shift
fi
install_missing "${BUILD_PACKAGES[@]}"
if [ "$with_tests" = ON ]; then install_missing "${TEST_PACKAGES[@]}"; fi

cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release \
  -DPNEUFORCE_BUILD_TESTS="$with_tests" -DPNEUFORCE_BUILD_BENCH="$with_tests" >&2
if [ $# -gt 0 ]; then
  cmake --build "$BUILD_DIR" -j"$(nproc)" --target "$@" >&2
else
  cmake --build "$BUILD_DIR" -j"$(nproc)" >&2
fi
