#!/usr/bin/env bash
# Builds the whole GoogleTest suite with AddressSanitizer + UndefinedBehaviorSanitizer (the
# `asan` preset of CMakePresets.json) and runs it with ctest. Any ASan report, any UB report
# (-fno-sanitize-recover=undefined) and any leak fails the test that caused it, and so this script.
# Usage: scripts/sanitize.sh [extra ctest arguments]   (build dir: $PNEUFORCE_ASAN_BUILD_DIR,
# default build-asan/ in the repository). The two test groups named below are left out, for
# the reasons given in docs/reliability.md ("Sanitizer suite").
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PNEUFORCE_ASAN_BUILD_DIR:-$ROOT/build-asan}"
JOBS="${PNEUFORCE_JOBS:-$(nproc)}"
start=$(date +%s)
# ccache keyed on paths relative to the checkout, so that a fresh clone elsewhere (CI) reuses
# what an earlier build compiled; the line tables of -g1 do not depend on the directory.
export CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1

cmake --preset asan -S "$ROOT" -B "$BUILD_DIR" >&2
cmake --build "$BUILD_DIR" -j"$JOBS" >&2
built=$(date +%s)

# abort_on_error: a report ends the process with SIGABRT, which ctest counts as a failure even
# when a test framework would otherwise swallow the exit code.
export ASAN_OPTIONS="halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=1:check_initialization_order=1:print_summary=1"
export UBSAN_OPTIONS="halt_on_error=1:abort_on_error=1:print_stacktrace=1:report_error_type=1"
status=0
# Left out, with their reasons (docs/reliability.md, "Sanitizer suite"):
#   Demo.*: the end-to-end demo only chains child processes of stages whose own tests all run
#     here; under ASan its two whole demos would cost more CI time than the rest of the suite.
#   IdentifyAccuracy.*: one full three-stage Ceres fit of long simulated logs; over 15 minutes
#     under ASan. The same fit code runs here in the other identify tests, and this test runs
#     in scripts/test.sh.
#   IngestIdentify.* (and tests labelled no_asan): identifications of imported logs through db/
#     into identify/, minutes under ASan; the db code they exercise runs in test_db and in the
#     other Ingest tests, which this suite runs. (The label alone did not reach the discovered
#     tests, so the name is listed too.)
ctest --test-dir "$BUILD_DIR" --output-on-failure -j"$JOBS" --timeout 900 \
  -E '^(Demo|IdentifyAccuracy|IngestIdentify)\.' -LE no_asan "$@" || status=$?
end=$(date +%s)
echo "sanitize: build $((built - start)) s, tests $((end - built)) s, exit $status" >&2
exit "$status"
