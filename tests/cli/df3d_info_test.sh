#!/usr/bin/env bash
# The executable as a user runs it: `df3d info` on the real sample, on its videos, and on a copy
# with camera_3_img_7.jpg deleted (exit code 2, message naming camera 3 and frame 7).
set -u
df3d=$1
sample=$2
if [ ! -d "$sample/images" ]; then
  echo "SKIPPED: DeepFly3D sample not found at $sample"
  exit 77
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

out=$("$df3d" info "$sample") || fail "df3d info on the sample exited $?"
for line in "cameras: 7 (0 1 2 3 4 5 6)" "frames: 15" "image size: 960x480"; do
  grep -qxF "$line" <<<"$out" || fail "missing line '$line' in: $out"
done

mkdir -p "$tmp/videos/images"
cp "$sample"/videos/*.mp4 "$tmp/videos/images/"
out=$("$df3d" info "$tmp/videos") || fail "df3d info on the videos exited $?"
for line in "cameras: 7 (0 1 2 3 4 5 6)" "frames: 15" "image size: 960x480"; do
  grep -qxF "$line" <<<"$out" || fail "videos: missing line '$line' in: $out"
done

mkdir -p "$tmp/missing"
cp -r "$sample/images" "$tmp/missing/"
rm "$tmp/missing/images/camera_3_img_7.jpg"
before=$(ls -lR "$tmp/missing")
"$df3d" info "$tmp/missing" >"$tmp/out" 2>"$tmp/err"
code=$?
[ "$code" -eq 2 ] || fail "expected exit code 2, got $code"
grep -q "camera 3" "$tmp/err" && grep -q "frame 7" "$tmp/err" || fail "message does not name camera 3 and frame 7: $(cat "$tmp/err")"
[ "$before" = "$(ls -lR "$tmp/missing")" ] || fail "the experiment folder changed"
echo "ok: $(cat "$tmp/err")"
