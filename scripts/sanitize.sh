#!/usr/bin/env bash
# The whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (gcc), in its own
# build directory: any leak, overflow, use-after-free or undefined behaviour fails its test.
# Usage: scripts/sanitize.sh [ctest args...]   (BUILD_DIR, default /tmp/build-asan)
# Figures of the last full run are in docs/benchmarks.md ("Sanitizers and fuzzing").
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-/tmp/build-asan}
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [[ ! -f "$BUILD_DIR/CMakeCache.txt" ]]; then
  cmake -S . -B "$BUILD_DIR" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_C_FLAGS="$flags" -DCMAKE_CXX_FLAGS="$flags" \
    -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined"
fi
cmake --build "$BUILD_DIR" --parallel "$(nproc)"
# Leaks are errors; a sanitizer report aborts the process so the test fails with it.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:strict_string_checks=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/scripts/lsan-suppressions.txt}
cd "$BUILD_DIR"
# Left out: the tests that compare with PCL's own estimators (the benchmark baselines). Under
# ASan, Eigen stops trusting malloc's alignment and frees with its own scheme, but Debian's PCL
# libraries were built without ASan and allocate Eigen storage with plain malloc: freeing PCL's
# matrices in our code then reads 8 bytes before the block (the first sanitized run stopped at
# Fpfh.EqualsPclsEstimator… on exactly that). It is the mix of builds, not either side's code.
ctest --output-on-failure --parallel 2 --timeout 1500 -E "Pcl" "$@"
