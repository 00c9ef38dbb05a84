#!/usr/bin/env bash
# Reproduces models/synthetic-fly.pt: renders synthetic flies, trains the Stacked Hourglass on
# them with `df3d train`, and scores it on held-out flies (other seeds) with `df3d eval2d`.
#   tools/train_synthetic_model.sh WORK_DIR [build/release] [extra df3d train flags...]
# WORK_DIR receives the rendered flies (~1.5 GB) and the training folders; the model is copied to
# models/ only by hand, after reading the scores. Three stages: a network trained from scratch on
# five flies (WORK_DIR/model), then fine-tuned with five more grooming flies (WORK_DIR/model-groom),
# whose front tarsi sweeping the head were the first network's weak point, then settled at a
# lower learning rate (WORK_DIR/model-low). The extra train flags
# go to the first stage; a stage whose model.pt exists is not trained again.
# INITIAL=NET.pt replaces the first stage by a network trained before (how the shipped model was
# made from its predecessor: models/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
work=${1:?usage: tools/train_synthetic_model.sh WORK_DIR [build] [train flags...]}
build=${2:-build/release}
shift $(( $# >= 2 ? 2 : 1 ))
df3d=$build/df3d
mkdir -p "$work"

# A fly already in WORK_DIR is not rendered again, so WORK_DIR must hold one renderer's flies:
# its fingerprint (the hash of a one-frame fly's images and truth) is kept there, and a run with
# a renderer that draws otherwise stops before training on a mix.
probe=$(mktemp -d)
trap 'rm -rf "$probe"' EXIT
"$df3d" -q synth --out "$probe/fly" --seed 1 --frames 1 --behaviour forward >/dev/null
fingerprint=$(cd "$probe/fly" && find images truth -type f | sort | xargs sha256sum | sha256sum | cut -d' ' -f1)
if [ -f "$work/renderer.sha256" ] && [ "$(cat "$work/renderer.sha256")" != "$fingerprint" ]; then
  echo "error: $work holds flies of another renderer ($work/renderer.sha256); use a new WORK_DIR" >&2
  exit 2
fi
echo "$fingerprint" > "$work/renderer.sha256"

synth() {  # name seed frames behaviour [genotype]
  [ -d "$work/$1/images" ] && return
  "$df3d" -q synth --out "$work/$1" --seed "$2" --frames "$3" --behaviour "$4" ${5:+--genotype "$5"} --force
}
# Training flies: one behaviour each; validation and test flies are other animals (seeds).
synth train-forward 11 160 forward
synth train-backward 12 160 backward
synth train-groom 13 160 groom
synth train-rest 14 160 rest
synth train-trial 15 160 trial MDN
synth val-forward 16 20 forward
synth test-groom 21 30 groom
synth test-forward 22 30 forward
# More held-out flies: one 30-frame fly's RMSE turns on two or three gross errors.
synth test-groom-26 26 30 groom
synth test-groom-27 27 30 groom
synth test-groom-28 28 30 groom
synth test-forward-29 29 30 forward
synth test-forward-30 30 30 forward
# Second stage: more grooming animals, and a grooming fly in validation.
synth groom-b 17 160 groom
synth groom-c 18 160 groom
synth val-groom 19 20 groom
synth groom-d 23 160 groom
synth groom-e 24 160 groom
synth groom-f 25 160 groom

initial=${INITIAL:-$work/model/model.pt}
[ -n "${INITIAL:-}" ] || [ -f "$work/model/model.pt" ] ||
  "$df3d" train --data "$work"/train-* --val "$work/val-forward" --out "$work/model" \
    --stacks 2 --features 32 --inplanes 16 --batch 2 --lr 2.5e-4 --epoch-examples 2000 --epochs 60 \
    --name "synthetic-fly" "$@"

[ -f "$work/model-groom/model.pt" ] ||
  "$df3d" train --data "$work"/train-* "$work"/groom-* --val "$work/val-forward" "$work/val-groom" \
    --out "$work/model-groom" --initial "$initial" --batch 2 --lr 1e-4 --patience 2 \
    --epoch-examples 2000 --epochs 8 --name "synthetic-fly"

# Third stage: three epochs at a tenth of the rate from the second stage's last epoch. The
# second stage's schedule lowers the rate only once its validation loss stops falling, which
# may not happen within its 8 epochs; the lower rate is what settles the network (step 8 of
# models/README.md: validation RMSE 3.5-13 px at 1e-4, then 2.7 px after one epoch at 1e-5).
[ -f "$work/model-low/model.pt" ] ||
  "$df3d" train --data "$work"/train-* "$work"/groom-* --val "$work/val-forward" "$work/val-groom" \
    --out "$work/model-low" --initial "$work/model-groom/last.pt" --batch 2 --lr 1e-5 --patience 2 \
    --epoch-examples 2000 --epochs 3 --name "synthetic-fly"

for t in "$work"/test-*/; do
  "$df3d" -q pose2d "$t" --model "$work/model-low/model.pt"
  "$df3d" eval2d "$t" | head -2
done
