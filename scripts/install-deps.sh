#!/usr/bin/env bash
# Installs every Debian 12 package EasyREG's build and tests need. Idempotent: packages
# already present are skipped, and apt-get is only called when something is missing.
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config ccache git
  libeigen3-dev libpcl-dev libopencv-dev libceres-dev libflann-dev
  libcli11-dev nlohmann-json3-dev libspdlog-dev libnanoflann-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libopenigtlink-dev   # the OpenIGTLink output for 3D Slicer (serve --igtl-port)
  openigtlink-examples # OpenIGTLink's own example clients, built by the tests as a peer
  opencv-doc   # OpenCV's chessboard photographs, used by the calibration tests
  mono-mcs mono-runtime  # compile and run the C# client library (clients/csharp) in its tests
  libcpp-httplib-dev     # the live web view's HTTP server (serve --ui-port)
  chromium chromium-driver python3-selenium  # the web view's test in a real browser
  clang libclang-rt-14-dev  # libFuzzer and the sanitizers for the fuzz targets (scripts/fuzz.sh)
)
# Optional benchmark baseline only (never in the product path); set EASYREG_WITH_OPEN3D=1.
if [[ "${EASYREG_WITH_OPEN3D:-0}" == "1" ]]; then packages+=(libopen3d-dev); fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
