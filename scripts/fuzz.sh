#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan + UBSan) and runs each one for a while from a
# copy of its seed corpus (fuzz/corpus/<target>/; the repository is never written to).
# Fails when any target finds a crash, a sanitizer report, a leak or a timeout.
#
#   scripts/fuzz.sh [SECONDS] [BUILD_DIR]      (defaults: 10, /tmp/build-fuzz)
#   FUZZ_SECONDS=60 FUZZ_BUILD_DIR=/tmp/f FUZZ_TARGETS="fuzz_mesh fuzz_recording" scripts/fuzz.sh
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-${FUZZ_SECONDS:-10}}
build=${2:-${FUZZ_BUILD_DIR:-/tmp/build-fuzz}}
targets=${FUZZ_TARGETS:-"fuzz_protocol fuzz_files fuzz_scenario fuzz_recording fuzz_mesh fuzz_camera_files fuzz_events fuzz_config fuzz_hl2ss"}

if [[ ! -f "$build/CMakeCache.txt" ]]; then
  CC=clang CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DEASYREG_FUZZ=ON -DEASYREG_BUILD_TESTS=OFF
fi
# shellcheck disable=SC2086
cmake --build "$build" --parallel "$(nproc)" --target $targets

work=$(mktemp -d "${TMPDIR:-/tmp}/easyreg-fuzz.XXXXXX")
failed=()
for t in $targets; do
  corpus="$work/$t/corpus"
  artifacts="$work/$t/artifacts"
  mkdir -p "$corpus" "$artifacts"
  if [[ -d "fuzz/corpus/$t" ]]; then cp -r "fuzz/corpus/$t/." "$corpus/"; fi
  echo "== $t: ${seconds} s from $(find "$corpus" -type f | wc -l) seed file(s)"
  log="$work/$t/log"
  # halt_on_error: a UBSan report is a finding too, not a line in the log.
  # TMPDIR: the targets' in-memory files are linked from a temporary folder, kept in $work too.
  if TMPDIR="$work/$t" UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1 ASAN_OPTIONS=detect_leaks=1 \
     "$build/src/$t" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
     -artifact_prefix="$artifacts/" "$corpus" >"$log" 2>&1; then
    grep -E "^stat::number_of_executed_units|^stat::peak_rss_mb|^#[0-9]+ *DONE" "$log" || true
  else
    echo "!! $t found a problem:"
    tail -n 40 "$log"
    failed+=("$t")
  fi
done
if ((${#failed[@]})); then
  # The work folder is kept: the crashing inputs are in $work/<target>/artifacts/.
  echo "fuzz: findings in ${failed[*]}; inputs and logs in $work"
  exit 1
fi
rm -rf "$work"
echo "fuzz: no findings in ${seconds} s per target"
