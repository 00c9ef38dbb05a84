#!/usr/bin/env bash
# Sets up the machine, builds df3d and runs it on the bundled default: DeepFly3D's real sample
# recording at ../shared/data/deepfly3d-sample (or the folder given).
#   tools/demo.sh [EXPERIMENT]
set -euo pipefail
cd "$(dirname "$0")/.."
experiment=${1:-../shared/data/deepfly3d-sample}
tools/install-deps.sh
tools/build.sh release
build/release/df3d --version
build/release/df3d info "$experiment"
