#!/usr/bin/env bash
# The trigger sketch itself, not a stand-in: tools/arduino/df3d_trigger is compiled for an
# ATmega328P (gcc-avr, arduino-core-avr), run in simavr in real time with its serial port on a
# pty (tools/arduino/simulate_sketch.c), and driven by `df3d capture --trigger arduino` with two
# fake cameras through a 1 s protocol (0.2 s baseline, 0.5 s LED, 0.3 s after). Checks what the
# host saw (HELLO, START, DONE with 100 pulses) and what the pins did: 100 rising edges on the
# trigger pin at exactly 100 Hz (toggled by the timer's hardware), the LED on for pulses 20-69.
# Exits 77 (skipped) without the AVR toolchain or simavr.
#   arduino_sketch_test.sh DF3D
set -euo pipefail
df3d=$(realpath "$1")
here=$(cd "$(dirname "$0")" && pwd)
tools="$here/../../tools/arduino"
command -v avr-g++ >/dev/null && pkg-config --exists simavr simavrparts || { echo "no gcc-avr/simavr: skipped"; exit 77; }

work=$(mktemp -d)
sim_pid=""
cleanup() {
  [ -n "$sim_pid" ] && kill "$sim_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$tools/build_sketch.sh" "$work/sketch" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "the sketch does not build"; }
# shellcheck disable=SC2046
cc -O2 -o "$work/simulate" "$tools/simulate_sketch.c" $(pkg-config --cflags --libs simavr simavrparts) -lpthread -lutil \
  || fail "the simulator does not build"

"$work/simulate" "$work/sketch/df3d_trigger.elf" "$work/edges.csv" 60 > "$work/sim.out" 2> "$work/sim.err" &
sim_pid=$!
for _ in $(seq 50); do grep -q '^pty: ' "$work/sim.out" && break; sleep 0.1; done
pty=$(sed -n 's/^pty: //p' "$work/sim.out")
[ -e "$pty" ] || fail "no pty from the simulator: $(cat "$work/sim.out" "$work/sim.err")"

printf '[protocol]\nbaseline_s = 0.2\nstimulation_s = 0.5\nafter_s = 0.3\ntrials = 1\n' > "$work/protocol.toml"
"$df3d" -q --set capture.min_free_mb=0 capture --fake 2 --trigger arduino --port "$pty" \
  --protocol "$work/protocol.toml" --out "$work/session" || fail "capture failed"
kill -TERM "$sim_pid"
wait "$sim_pid" || true
sim_pid=""

python3 - "$work/session/trial_001/capture.json" "$work/edges.csv" <<'PY'
import csv, json, sys
d = json.load(open(sys.argv[1]))
assert d["arduino"]["version"] == "1", d["arduino"]
assert d["arduino"]["pulses"] == 100, d["arduino"]
assert d["trial"]["stimulation_frames"] == [20, 70], d["trial"]
edges = [(int(p), int(l), float(t)) for p, l, t in csv.reader(open(sys.argv[2]))]

def transitions(pin):
    """(level, microseconds) where the pin's level changes (simavr may report a level twice)."""
    level, out = 0, []
    for p, l, t in edges:
        if p == pin and l != level:
            out.append((l, t))
            level = l
    return out

rises = [t for l, t in transitions(9) if l == 1]
assert len(rises) == 100, len(rises)
periods = [b - a for a, b in zip(rises, rises[1:])]
# Microseconds: the timer toggles the pin in hardware, so every period is exact.
assert all(abs(p - 10000.0) < 0.5 for p in periods), (min(periods), max(periods))
assert abs((rises[-1] - rises[0]) / 99 - 10000.0) < 0.5, (rises[-1] - rises[0]) / 99
# The LED switches half a period before a pulse (after the previous one's falling edge), so it
# is steady through every exposure: on for pulses 20..69.
led = transitions(10)
on = [t for l, t in led if l == 1]
off = [t for l, t in led if l == 0 and t > rises[0]]
assert len(on) == 1 and rises[19] + 2000 < on[0] < rises[20], (on, rises[19], rises[20])
assert off and rises[69] + 2000 < off[0] < rises[70], (off, rises[69], rises[70])
print("sketch: 100 pulses, period %.3f-%.3f ms, LED on pulses 20-69" % (min(periods) / 1e3, max(periods) / 1e3))
PY
