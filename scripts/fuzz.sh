#!/usr/bin/env bash
# Runs every libFuzzer target of fuzz/ for SECONDS each and exits non-zero when one of them
# found a crash, a sanitizer report, a leak, an input slower than 10 s (an endless loop) or an
# escaped exception. Builds with clang (the `fuzz` preset) in its own build directory.
# Usage: scripts/fuzz.sh SECONDS [TARGET...]
#   PNEUFORCE_FUZZ_BUILD_DIR  build directory (default build-fuzz/ in the repository)
#   PNEUFORCE_FUZZ_PARALLEL   how many targets run at once (default 1; the machine has 2 cores)
#   PNEUFORCE_FUZZ_SEED       libFuzzer's -seed (default: a new random seed each run). CI fixes
#                             it, so that its short runs try the same mutations on every commit and
#                             a red CI is a fault of the commit, not of the draw.
# Each target starts from its seed corpus fuzz/corpus/<target>/ and fuzz/regressions/<target>/;
# new inputs go to BUILD/corpus/<target>/ (the repository is not written), crashes to
# BUILD/artifacts/<target>/, the full log to BUILD/logs/<target>.log. A crash found here belongs
# in fuzz/regressions/<target>/, where the replay tests of the asan suite keep running it.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PNEUFORCE_FUZZ_BUILD_DIR:-$ROOT/build-fuzz}"
PARALLEL="${PNEUFORCE_FUZZ_PARALLEL:-1}"
if [ $# -lt 1 ] || ! [[ "$1" =~ ^[0-9]+$ ]]; then
  echo "usage: scripts/fuzz.sh SECONDS [TARGET...]" >&2
  exit 2
fi
SECONDS_EACH="$1"
shift
# ccache keyed on paths relative to the checkout, so that a fresh clone elsewhere (CI) reuses
# what an earlier build compiled; the line tables of -g1 do not depend on the directory.
export CCACHE_BASEDIR="$ROOT" CCACHE_NOHASHDIR=1

cmake --preset fuzz -S "$ROOT" -B "$BUILD_DIR" >&2
cmake --build "$BUILD_DIR" -j"$(nproc)" --target fuzz_all >&2

if [ $# -gt 0 ]; then
  targets=("$@")
else
  mapfile -t targets < <(cd "$ROOT/fuzz/corpus" && ls -d -- */ | tr -d /)
fi

run_one() {
  local name="$1"
  local exe="$BUILD_DIR/fuzz/fuzz_$name"
  local work="$BUILD_DIR/corpus/$name" artifacts="$BUILD_DIR/artifacts/$name/" log="$BUILD_DIR/logs/$name.log"
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  local seeds=("$ROOT/fuzz/corpus/$name")
  [ -d "$ROOT/fuzz/regressions/$name" ] && seeds+=("$ROOT/fuzz/regressions/$name")
  local seed_option=()
  [ -n "${PNEUFORCE_FUZZ_SEED:-}" ] && seed_option=(-seed="$PNEUFORCE_FUZZ_SEED")
  local dict=()
  [ -f "$ROOT/fuzz/dict/$name.dict" ] && dict=(-dict="$ROOT/fuzz/dict/$name.dict")
  local status=0
  "$exe" -max_total_time="$SECONDS_EACH" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
    -print_final_stats=1 -artifact_prefix="$artifacts" "${seed_option[@]}" "${dict[@]}" "$work" "${seeds[@]}" > "$log" 2>&1 || status=$?
  local execs corpus
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  corpus=$(find "$work" -type f | wc -l)
  if [ "$status" -eq 0 ]; then
    printf 'fuzz: %-20s %12s executions in %5s s, %5s corpus inputs: no fault\n' "$name" "${execs:-?}" "$SECONDS_EACH" "$corpus"
  else
    printf 'fuzz: %-20s FAULT (exit %s) after %s executions; see %s and %s\n' "$name" "$status" "${execs:-?}" "$log" "$artifacts"
    grep -E "ERROR|SUMMARY|fuzz: |runtime error|==[0-9]+==" "$log" | head -20
  fi
  return "$status"
}

failed=0
pids=()
names=()
for name in "${targets[@]}"; do
  [ -x "$BUILD_DIR/fuzz/fuzz_$name" ] || { echo "fuzz: no target fuzz_$name" >&2; failed=1; continue; }
  run_one "$name" &
  pids+=($!)
  names+=("$name")
  if [ "${#pids[@]}" -ge "$PARALLEL" ]; then
    wait "${pids[0]}" || failed=1
    pids=("${pids[@]:1}")
  fi
done
for pid in "${pids[@]}"; do wait "$pid" || failed=1; done
if [ "$failed" -ne 0 ]; then
  echo "fuzz: FAILED (a target found a fault; minimise it with -minimize_crash=1 and add it to fuzz/regressions/)" >&2
fi
exit "$failed"
