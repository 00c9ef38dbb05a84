#!/usr/bin/env bash
# 2D network inference, df3d beside Debian's python3-torch on the very same weights: a random
# 2-stack and 8-stack Stacked Hourglass (128 features, 1 block: DeepFly3D's network), 2 threads.
#   bench/pose2d_bench.sh [build/release] [images=6]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
images=${2:-6}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

for stacks in 2 8; do
  configs=cl1,nchw8
  [ "$stacks" = 8 ] && configs=cl1
  echo "## $stacks stacks, 128 features, input 512x256, 2 threads ($(nproc) cores)"
  /usr/bin/python3 bench/pose2d_reference.py "$stacks" 128 --images "$images" --threads 2 \
    --save "$tmp/hg$stacks.pth" --configs "$configs" > "$tmp/py$stacks.txt"
  /usr/bin/python3 tools/convert_checkpoint.py "$tmp/hg$stacks.pth" "$tmp/hg$stacks.pt" > /dev/null
  "$build/bench/df3d_pose2d_bench" "$tmp/hg$stacks.pt" "$images" 2 > "$tmp/df3d$stacks.txt"
  best_py=$(awk '{ if ($4 > m) m = $4 } END { print m }' "$tmp/py$stacks.txt")
  printf '%-34s %12s %10s\n' configuration images_per_s vs_python
  while read -r name batch layout rate; do
    printf '%-34s %12.2f %9.2fx\n' "python3-torch, $layout, batch $batch" "$rate" "$(echo "$rate / $best_py" | bc -l)"
  done < "$tmp/py$stacks.txt"
  tail -n +2 "$tmp/df3d$stacks.txt" | while read -r batch fold layout rate gflops; do
    printf '%-34s %12.2f %9.2fx   %s GFLOP/s\n' "df3d, $layout, batch $batch, fold $fold" "$rate" \
      "$(echo "$rate / $best_py" | bc -l)" "$gflops"
  done
  echo
done
echo "(vs_python: ratio to python3-torch's best configuration above; GFLOP/s = 2 x multiply-adds"
echo " of the convolutions per second)"
