#!/usr/bin/env bash
# Builds pneuforce with its tests and benchmarks and runs the whole GoogleTest suite with ctest.
# Installs what is missing first (scripts/setup.sh). Exit code 0 only when every test passed.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PNEUFORCE_BUILD_DIR:-$ROOT/build}"
"$ROOT/scripts/setup.sh" --tests
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$(nproc)" --timeout 600
