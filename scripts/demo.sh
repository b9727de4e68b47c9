#!/usr/bin/env bash
# The main job: builds pneuforce (installing what is missing) and runs the workbench's demo in the
# working directory (the simulated rig, pneuforce.db beside you).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PNEUFORCE_BUILD_DIR:-$ROOT/build}"
"$ROOT/scripts/setup.sh" pneuforce
exec "$BUILD_DIR/app/pneuforce" demo "$@"
