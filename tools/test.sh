#!/usr/bin/env bash
# Sets up the machine, builds df3d and runs the whole test suite: first the optimised build,
# then the same tests under AddressSanitizer + UndefinedBehaviorSanitizer.
#   tools/test.sh            both builds
#   tools/test.sh release    only the optimised build (faster while developing)
set -euo pipefail
cd "$(dirname "$0")/.."
tools/install-deps.sh
presets=${1:-release asan}
for preset in $presets; do
  echo "== build and test: $preset"
  tools/build.sh "$preset"
  ctest --preset "$preset"
done
