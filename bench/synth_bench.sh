#!/usr/bin/env bash
# Times `df3d synth` on a whole optogenetic trial (900 frames x 7 cameras, images and candidate
# detections) and on the truth alone (depth-tested at the joints' pixels only), and redraws
# bench/synth_vs_real.png: the real sample and the synthetic fly, same cameras, side by side
# (left real, right synthetic; cameras 1, 5, 3).
#   bench/synth_bench.sh [build/release/df3d]
set -euo pipefail
cd "$(dirname "$0")/.."
df3d=${1:-build/release/df3d}
sample=../shared/data/deepfly3d-sample
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

run() {  # name, then df3d synth arguments; prints "name seconds"
  local name=$1; shift
  local start end
  start=$(date +%s.%N)
  "$df3d" -q synth --out "$tmp/$name" "$@" >/dev/null
  end=$(date +%s.%N)
  echo "$name $(echo "$end - $start" | bc)"
}

printf '%-22s %10s %12s %10s\n' "run" "seconds" "images" "images/s"
while read -r name seconds; do
  images=0
  [ -d "$tmp/$name/images" ] && images=$(find "$tmp/$name/images" -type f | wc -l)
  rate=$(echo "scale=1; $images / $seconds" | bc)
  printf '%-22s %10.2f %12d %10s\n' "$name" "$seconds" "$images" "$rate"
done < <(
  run trial_images --behaviour trial --genotype MDN --detections candidates
  run trial_truth_only --behaviour trial --genotype MDN --no-images --detections candidates
)
echo "(target: 900 frames x 7 cameras rendered in under 60 s on 2 cores; $(nproc) cores here)"

if [ -d "$sample/images" ] && command -v ffmpeg >/dev/null; then
  s=$sample/images t=$tmp/trial_images/images
  ffmpeg -loglevel error -y -i "$s/camera_1_img_0.jpg" -i "$t/camera_1_img_450.jpg" \
    -i "$s/camera_5_img_0.jpg" -i "$t/camera_5_img_450.jpg" -i "$s/camera_3_img_0.jpg" -i "$t/camera_3_img_450.jpg" \
    -filter_complex "[0][1]hstack[a];[2][3]hstack[b];[4][5]hstack[c];[a][b][c]vstack=inputs=3,scale=960:-1" \
    bench/synth_vs_real.png
  echo "wrote bench/synth_vs_real.png"
fi
