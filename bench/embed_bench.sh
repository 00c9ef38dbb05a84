#!/usr/bin/env bash
# Behaviour maps (df3d embed's stage) on synthetic optogenetic trials: df3d's t-SNE phase by phase
# on 10,000 frames beside sklearn's Barnes-Hut t-SNE on the very same kNN distances
# (bench/embed_reference.py), the whole pipeline against the true behaviours, 2D against 3D
# camera enrichment, and the wavelet transform's speed. Builds nothing.
#   bench/embed_bench.sh [BUILD=build/release] [OUT=build/bench-embed] [df3d_embed_bench options]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
out=${2:-build/bench-embed}
mkdir -p "$out"

echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
echo
"$build/bench/df3d_embed_bench" "$out" "${@:3}"
echo
/usr/bin/python3 bench/embed_reference.py "$out"
echo
echo "## Morlet wavelets, 34 features x 100,000 samples (target <= 3 s)"
"$build/bench/df3d_wavelet_bench"
