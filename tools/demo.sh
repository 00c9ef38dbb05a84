#!/usr/bin/env bash
# Sets up the machine, builds df3d and runs it on the bundled defaults: a synthetic optogenetic
# trial it makes (build/demo), and DeepFly3D's real sample at ../shared/data/deepfly3d-sample
# (or the folder given).
#   tools/demo.sh [EXPERIMENT]
set -euo pipefail
cd "$(dirname "$0")/.."
experiment=${1:-../shared/data/deepfly3d-sample}
tools/install-deps.sh
tools/build.sh release
build/release/df3d --version
build/release/df3d synth --out build/demo --behaviour trial --genotype MDN --detections candidates --force
build/release/df3d info build/demo
build/release/df3d info "$experiment"
