#!/usr/bin/env bash
# Installs every build and test dependency of df3d from Debian's packages, in one apt-get call.
# Safe to run again: apt-get skips what is already installed.
set -euo pipefail

packages=(
  build-essential cmake ninja-build ccache pkg-config git clang-format
  libeigen3-dev libopencv-dev libceres-dev
  libtorch-dev python3-torch python3-numpy
  libaravis-dev libusb-1.0-0-dev aravis-tools socat iproute2
  libcli11-dev nlohmann-json3-dev libspdlog-dev libfmt-dev libtomlplusplus-dev
  libfftw3-dev libgtest-dev libgmock-dev
  python3-scipy python3-sklearn python3-skimage python3-pandas python3-toml python3-h5py libhdf5-dev
  gcc-avr avr-libc arduino-core-avr simavr libsimavr-dev libelf-dev
  ffmpeg bc time
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${packages[@]}"
