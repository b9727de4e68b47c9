#!/usr/bin/env bash
# Static analysis of the project's own code: clang-tidy with .clang-tidy and cppcheck, each
# failing on any finding (docs/reliability.md, "Static analysis"). Configures (does not build)
# a clang tree for its compile_commands.json, so it needs no other build.
# Usage: scripts/static-analysis.sh [tidy|cppcheck]   (default both)
#   PNEUFORCE_TIDY_BUILD_DIR  build directory (default build-tidy/ in the repository)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD_DIR="${PNEUFORCE_TIDY_BUILD_DIR:-$ROOT/build-tidy}"
WHAT="${1:-both}"
JOBS="${PNEUFORCE_JOBS:-$(nproc)}"
# The stages, the CLI, the fuzz targets; tests are left to the compilers' warnings (gtest's
# macros expand into code the checks were not written for).
SOURCE_DIRS=(core plant controller sim db identify tune rig reports app fuzz)

# Debian packages of the two tools, when missing (CI machines start from scripts/setup.sh's list).
missing=()
command -v clang-tidy > /dev/null || missing+=(clang-tidy)
command -v cppcheck > /dev/null || missing+=(cppcheck)
if [ ${#missing[@]} -gt 0 ]; then
  echo "static-analysis: installing ${missing[*]}" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2 ||
    { apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2; }
fi
mkdir -p "$BUILD_DIR"
cmake -S "$ROOT" -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=clang++ \
  -DPNEUFORCE_BUILD_TESTS=OFF -DPNEUFORCE_BUILD_BENCH=OFF -DPNEUFORCE_BUILD_FUZZ=ON \
  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON > "$BUILD_DIR/configure.log" 2>&1 ||
  { cat "$BUILD_DIR/configure.log" >&2; exit 1; }

sources=()
for dir in "${SOURCE_DIRS[@]}"; do
  while IFS= read -r f; do sources+=("$f"); done < <(find "$ROOT/$dir" -name '*.cpp' | sort)
done
status=0

if [ "$WHAT" = both ] || [ "$WHAT" = tidy ]; then
  echo "static-analysis: clang-tidy on ${#sources[@]} files" >&2
  # -Wno-unknown-warning-option: the GCC-only flags of cmake/PneuforceWarnings.cmake.
  printf '%s\n' "${sources[@]}" |
    xargs -P "$JOBS" -n 4 clang-tidy -p "$BUILD_DIR" --quiet --extra-arg=-Wno-unknown-warning-option \
      > "$BUILD_DIR/clang-tidy.log" 2>&1 || status=1
  grep -E "(warning|error):" "$BUILD_DIR/clang-tidy.log" | sort -u || true
  [ "$status" -eq 0 ] && echo "static-analysis: clang-tidy clean" >&2 || echo "static-analysis: clang-tidy FAILED (log: $BUILD_DIR/clang-tidy.log)" >&2
fi

if [ "$WHAT" = both ] || [ "$WHAT" = cppcheck ]; then
  includes=()
  for dir in "${SOURCE_DIRS[@]}"; do [ -d "$ROOT/$dir/include" ] && includes+=(-I "$ROOT/$dir/include"); done
  echo "static-analysis: cppcheck on ${#sources[@]} files" >&2
  # System and third-party headers are not given to cppcheck (missingIncludeSystem): it checks
  # our code, with the standard library's knowledge from --library=std.
  # Each suppression below is a finding examined and found false (docs/reliability.md):
  #   useInitializationList: members computed from locals of the constructor body (integrator.hpp).
  #   uninitMemberVar NormalSource::s_: filled word by word by the constructor's loop.
  #   iterators3 comparison_section.cpp: table.at() returns a reference into the table, not a
  #     temporary; cppcheck takes the braced key for a temporary container.
  #   passedByValue loop.cpp: LoopIo is a handful of references and pointers, copied on purpose.
  #   missingReturn rig_config.cpp: the last statement calls TableReader::fail, [[noreturn]].
  suppressions=(--suppress=useInitializationList
    --suppress="uninitMemberVar:$ROOT/plant/src/simulated_rig.cpp"
    --suppress="iterators3:$ROOT/reports/src/comparison_section.cpp"
    --suppress="passedByValue:$ROOT/rig/src/loop.cpp"
    --suppress="missingReturn:$ROOT/rig/src/rig_config.cpp")
  cppstatus=0
  cppcheck --std=c++20 --language=c++ --library=std --enable=warning,performance,portability \
    --inline-suppr --suppress=missingIncludeSystem --suppress=unmatchedSuppression "${suppressions[@]}" \
    --error-exitcode=1 --quiet -j "$JOBS" "${includes[@]}" -I "$ROOT/app" \
    --cppcheck-build-dir="$BUILD_DIR" "${sources[@]}" 2> "$BUILD_DIR/cppcheck.log" || cppstatus=1
  cat "$BUILD_DIR/cppcheck.log"
  [ "$cppstatus" -eq 0 ] && echo "static-analysis: cppcheck clean" >&2 || echo "static-analysis: cppcheck FAILED" >&2
  [ "$cppstatus" -eq 0 ] || status=1
fi
exit "$status"
