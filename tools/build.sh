#!/usr/bin/env bash
# Configures and builds one preset of CMakePresets.json (release by default, or asan).
#   tools/build.sh [release|asan]
set -euo pipefail
cd "$(dirname "$0")/.."
preset=${1:-release}
export CCACHE_DIR=${CCACHE_DIR:-$HOME/.cache/ccache}
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset"
