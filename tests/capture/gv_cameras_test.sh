#!/usr/bin/env bash
# df3d capture against seven of Aravis' fake GigE Vision cameras (arv-fake-gv-camera-0.8), each
# a separate process on its own address of a private network namespace, software-triggered:
#   1. a whole trial: every camera has every frame;
#   2. a camera process killed mid-trial: exit code 2, the camera named, the frames kept;
#   3. a disk that fills (a small tmpfs): exit code 2, a clear message, the frames kept.
# Needs root (unshare -n -m); exits 77 (skipped) where namespaces are not allowed.
#   gv_cameras_test.sh DF3D
set -euo pipefail
df3d=$(realpath "$1")

if [ -z "${DF3D_IN_NAMESPACE:-}" ]; then
  command -v arv-fake-gv-camera-0.8 >/dev/null || { echo "arv-fake-gv-camera-0.8 missing: skipped"; exit 77; }
  unshare -n -m true 2>/dev/null || { echo "no private network namespace here: skipped"; exit 77; }
  DF3D_IN_NAMESPACE=1 exec unshare -n -m "$0" "$@"
fi

work=$(mktemp -d)
pids=()
cleanup() {
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  umount "$work/small" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
[ -n "${DF3D_KEEP:-}" ] && trap - EXIT
fail() { echo "FAIL: $*"; exit 1; }

ip link set lo up
for c in 0 1 2 3 4 5 6; do
  [ "$c" -eq 0 ] || ip addr add "127.0.0.$((c + 1))/8" dev lo
  arv-fake-gv-camera-0.8 -i "127.0.0.$((c + 1))" -s "DF3D-GV$c" >/dev/null 2>&1 &
  pids+=($!)
done
sleep 1

# The DeepFly3D rig with these serials, at 10 fps (the fakes follow software triggers up to ~25 Hz, with up to a period of latency).
rig="$work/rig.toml"
awk 'BEGIN { c = 0 } /^serial = ""/ { print "serial = \"DF3D-GV" c++ "\""; next } { print }' \
  "$(dirname "$0")/../../configs/rig_deepfly3d.toml" | sed 's/^fps = 100.0/fps = 10.0/' > "$rig"

frames_of() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(' '.join(str(c['frames']) for c in d['cameras']), d['complete'])" "$1"; }

echo "1. a whole trial"
# The fakes themselves now and then miss a software trigger (their stream statistics show it), so
# a trial may come out incomplete; what must hold is that every lost frame is counted, at its
# index, and that the trial is marked complete exactly when no camera lost one.
set +e
"$df3d" -q --set capture.min_free_mb=0 capture --rig "$rig" --trigger software --duration 2 --out "$work/whole" \
  2> "$work/whole.err"
code=$?
set -e
python3 - "$work/whole" "$code" <<'PY' || fail "the whole trial: $(cat "$work/whole.err")"
import csv, json, sys
folder, code = sys.argv[1], int(sys.argv[2])
d = json.load(open(folder + "/capture.json"))
rows = list(csv.DictReader(open(folder + "/capture_frames.csv")))
lost = 0
assert len(d["cameras"]) == 7
for c in d["cameras"]:
    assert c["frames"] + c["dropped"] == 20, c
    assert c["dropped"] <= 2, c  # the fakes' misses are rare
    # What the driver got was written (a fake may answer a retried trigger twice: one extra).
    assert c["frames"] <= c["stream"]["completed"] <= c["frames"] + 2, c
    mine = [r for r in rows if int(r["camera"]) == c["id"]]
    indices = [int(r["index"]) for r in mine]
    ids = [int(r["frame_id"]) for r in mine]
    assert len(mine) == c["frames"] and indices == sorted(indices), c
    assert sorted(set(range(20)) - set(indices)) == c["dropped_frames"], c
    lost += c["dropped"]
assert d["complete"] == (lost == 0), d["complete"]
assert code == (0 if lost == 0 else 2), code
PY
[ "$(ls "$work/whole/images" | wc -l)" -eq 7 ] || fail "not 7 videos: $(ls "$work/whole/images")"

echo "2. a camera killed mid-trial"
"$df3d" -q --set capture.min_free_mb=0 capture --rig "$rig" --trigger software --duration 6 --out "$work/killed" \
  2> "$work/killed.err" &
capture_pid=$!
# Kill camera 3 once its video holds a few frames.
for _ in $(seq 150); do
  [ "$(stat -c %s "$work/killed/images/camera_3.avi" 2>/dev/null || echo 0)" -gt 200000 ] && break
  sleep 0.1
done
kill -9 "${pids[3]}"
set +e
wait "$capture_pid"
code=$?
set -e
[ "$code" -eq 2 ] || fail "exit code $code, expected 2"
grep -q "camera 3 (serial DF3D-GV3): no frame for" "$work/killed.err" || fail "message: $(cat "$work/killed.err")"
read -r -a got <<< "$(frames_of "$work/killed/capture.json")"
[ "${got[7]}" = "False" ] || fail "trial not marked incomplete"
[ "${got[3]}" -gt 2 ] && [ "${got[3]}" -lt 60 ] || fail "camera 3 kept ${got[3]} frames"
[ -s "$work/killed/images/camera_3.avi" ] || fail "camera 3's video is gone"
arv-fake-gv-camera-0.8 -i 127.0.0.4 -s DF3D-GV3 >/dev/null 2>&1 &
pids[3]=$!
sleep 1

echo "3. a disk that fills"
mkdir "$work/small"
mount -t tmpfs -o size=3m tmpfs "$work/small"
set +e
"$df3d" -q --set capture.min_free_mb=0 --set capture.jpeg_quality=100 capture --rig "$rig" --trigger software \
  --duration 10 --out "$work/small/trial" 2> "$work/full.err"
code=$?
set -e
[ "$code" -eq 2 ] || fail "exit code $code on a full disk, expected 2"
grep -q "the disk is full" "$work/full.err" || fail "message: $(cat "$work/full.err")"
[ -s "$work/small/trial/images/camera_0.avi" ] || fail "the videos are gone"
echo "all passed"
