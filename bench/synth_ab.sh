#!/usr/bin/env bash
# Two builds of `df3d synth` side by side, for a change to the renderer: (1) whether their
# outputs are byte-identical (every file but the manifest, over 60 frames of an MDN trial and
# 20 of grooming), (2) their CPU time, in alternating single-thread runs of FRAMES frames of the
# MDN trial (the order swapped each pair, so that a machine that speeds up or slows down
# favours neither), with the median of the pairs' ratios: on these shared machines a whole
# trial's time swings by ±20 % within an hour, more than most changes move it.
#   bench/synth_ab.sh OLD_DF3D NEW_DF3D [FRAMES=40] [PAIRS=8]
# (An old build: `git worktree add /tmp/old REV`, build it there, pass /tmp/old/build/release/df3d.)
set -euo pipefail
old=$1 new=$2 frames=${3:-40} pairs=${4:-8}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

checksums() {  # dir: md5 of every file but the manifest, by path
  (cd "$1" && find . -type f ! -name manifest.json | sort | xargs md5sum)
}
for run in "trial --genotype MDN --frames 60 --seed 5" "groom --frames 20 --seed 7"; do
  for side in old new; do
    bin=$old; [ "$side" = new ] && bin=$new
    # shellcheck disable=SC2086
    "$bin" -q synth --out "$tmp/$side" --behaviour $run --detections candidates >/dev/null
    checksums "$tmp/$side" >"$tmp/$side.md5"
    rm -rf "${tmp:?}/$side"
  done
  if cmp -s "$tmp/old.md5" "$tmp/new.md5"; then
    echo "--behaviour $run: identical ($(wc -l <"$tmp/new.md5") files)"
  else
    echo "--behaviour $run: $(diff "$tmp/old.md5" "$tmp/new.md5" | grep -c '^>') of $(wc -l <"$tmp/new.md5") files differ"
  fi
done

: >"$tmp/times"
for ((pair = 0; pair < pairs; ++pair)); do
  order="old new"; ((pair % 2)) && order="new old"
  for side in $order; do
    bin=$old; [ "$side" = new ] && bin=$new
    /usr/bin/time -f "$pair $side %U" -a -o "$tmp/times" "$bin" -q synth --out "$tmp/run" --behaviour trial \
      --genotype MDN --frames "$frames" --threads 1 --detections candidates >/dev/null
    rm -rf "$tmp/run"
  done
done
python3 - "$tmp/times" "$frames" <<'EOF'
import statistics, sys
times = {}
for line in open(sys.argv[1]):
    pair, side, user = line.split()
    times.setdefault(side, {})[int(pair)] = float(user)
old, new = times["old"], times["new"]
ratios = [new[p] / old[p] for p in sorted(old)]
print(f"{'build':<6} {'least s':>8} {'median s':>9}   (user CPU, {sys.argv[2]} frames, one thread, start-up included)")
for name, t in (("old", old), ("new", new)):
    print(f"{name:<6} {min(t.values()):8.2f} {statistics.median(t.values()):9.2f}")
print(f"new / old: median of {len(ratios)} pairs {statistics.median(ratios):.3f}, "
      f"range {min(ratios):.3f}-{max(ratios):.3f}")
EOF
