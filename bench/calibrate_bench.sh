#!/usr/bin/env bash
# Calibration and triangulation, df3d beside the plain scipy reference (bench/calibrate_reference.py)
# on the very same detections: DeepFly3D's real sample (15 frames, and tiled to 200 and 1000
# frames with +-0.5 px noise), then the synthetic fly against its true cameras.
#   bench/calibrate_bench.sh [build/release]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build/release}
bench=$build/bench/df3d_calibrate_bench
sample=../shared/data/deepfly3d-sample
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

value() { awk -v k="$1" '$1 == k { print $2 }' "$2"; }
json() { /usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))[sys.argv[2]])" "$2" "$1"; }

echo "## Real detections (DeepFly3D's sample; df3d: the whole calibrate stage, scipy: its adjustment only)"
printf '%-7s %8s %10s %10s %8s %11s %11s %10s %12s %9s\n' frames points df3d_s scipy_s speedup df3d_px scipy_px start_px worst_cam_px df3d_MB
for frames in 15 200 1000; do
  /usr/bin/python3 bench/calibrate_reference.py --points2d "$sample/points2d.csv" \
    --calibration "$sample/calibration_initial.toml" --frames "$frames" \
    --write-points2d "$tmp/p$frames.csv" --json > "$tmp/ref$frames.json"
  /usr/bin/time -f "peak_kb %M" -a -o "$tmp/ours$frames.txt" \
    "$bench" real "$tmp/p$frames.csv" "$sample/calibration_initial.toml" > "$tmp/ours$frames.txt" 2>/dev/null
  ours_s=$(value calibrate_seconds "$tmp/ours$frames.txt")
  ref_s=$(json ba_seconds "$tmp/ref$frames.json")
  worst=$(awk '$1 ~ /^after_camera_/ { if ($2 > m) m = $2 } END { print m }' "$tmp/ours$frames.txt")
  printf '%-7s %8s %10.3f %10.3f %7.1fx %11.3f %11.3f %10.3f %12.3f %9.0f\n' "$frames" \
    "$(value points "$tmp/ours$frames.txt")" "$ours_s" "$ref_s" "$(echo "$ref_s / $ours_s" | bc -l)" \
    "$(value after_mean_px "$tmp/ours$frames.txt")" "$(json after_mean_px "$tmp/ref$frames.json")" \
    "$(value before_mean_px "$tmp/ours$frames.txt")" "$worst" "$(echo "$(value peak_kb "$tmp/ours$frames.txt") / 1024" | bc -l)"
done
echo "(DeepFly3D's own calibration: 2.94 px mean on the 15-frame sample; px = mean L2 reprojection error of"
echo " linear triangulation of every detection; df3d_MB = peak resident memory of the benchmark process)"
echo
echo "## Linear triangulation (DLT), points per second, 1000 frames"
printf '%-28s %14s\n' method points_per_s
printf '%-28s %14s\n' "df3d, 1 thread" "$(value dlt_points_per_s_1_thread "$tmp/ours1000.txt")"
printf '%-28s %14s\n' "df3d, every core" "$(value dlt_points_per_s "$tmp/ours1000.txt")"
printf '%-28s %14.0f\n' "numpy SVD, batched" "$(json dlt_batched_points_per_s "$tmp/ref1000.json")"
printf '%-28s %14.0f\n' "numpy SVD, per point" "$(json dlt_loop_points_per_s "$tmp/ref1000.json")"
echo
echo "## Synthetic fly against the truth (from the rough rig: yaw +-5 deg, distance +-5 %)"
"$bench" synth 200 1 2>/dev/null
