#!/usr/bin/env bash
# The whole test suite: installs missing packages, builds, runs every GoogleTest suite with
# ctest. Real test data is read from ../shared/data (override: EASYREG_SHARED_DATA_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
extra=()
if [[ -n "${EASYREG_SHARED_DATA_DIR:-}" ]]; then extra+=(-DEASYREG_SHARED_DATA_DIR="$EASYREG_SHARED_DATA_DIR"); fi
bash scripts/build.sh "${extra[@]}"
(cd "${BUILD_DIR:-build}" && ctest --output-on-failure --parallel "$(nproc)" --timeout 600)
# Every fuzz target (protocol, files, hl2ss, config, …) for a few seconds from its committed seed
# corpus, under ASan + UBSan: a crash, leak or sanitizer report fails the run. Longer runs and
# their figures: docs/benchmarks.md, "Sanitizers and fuzzing".
bash scripts/fuzz.sh "${EASYREG_FUZZ_SECONDS:-5}" "${EASYREG_FUZZ_BUILD_DIR:-build-fuzz}"
