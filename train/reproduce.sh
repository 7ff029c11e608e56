#!/usr/bin/env bash
# Reproduces the shipped models (models/) and their evaluation, stage by stage:
#   bash train/reproduce.sh data | structure | synthesis | export | eval
# Stage 1 is budgeted in step time (minutes: a faster machine takes more steps), stage 2 in steps; the
# figures in models/MODEL_CARD.md come from the 2-core CPU machine named there.
# WORK (default ~/pnvs-work) holds the data and runs; PNVS_VENV the Python environment that
# scripts/test.sh creates.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-$HOME/pnvs-work}
py=${PNVS_VENV:-$HOME/.cache/pnvs/venv}/bin/python
pnvs=${CARGO_TARGET_DIR:-$PWD/target}/release/pnvs
threads=${THREADS:-1}
train() { (cd train && "$py" -m pnvs_train.train "$@"); }

case ${1:-} in
data)
  cargo build --release --locked -p pnvs-cli
  for set in easy hard; do
    # Training data at the networks' size; held-out test data at 512x1024 (evaluated at 128x256).
    "$pnvs" dataset --out "$work/train/$set" --set "$set" --scenes 700 --seed 100 \
      --resolution 128x256 --val-fraction 0.02
    "$pnvs" layout-maps "$work/train/$set" --resolution 128x256
    "$pnvs" dataset --out "$work/test/$set" --set "$set" --scenes 200 --seed 9000 --val-fraction 1
  done
  ;;
structure)
  # Stage 1, G_D and G_L: 17 min at lr 2e-4, then resumed with lr 6e-4 to 45 min, 10x drop at 85 %.
  train structure --data "$work/train/easy" "$work/train/hard" --out "$work/runs/structure" \
    --minutes 16.8 --lr 2e-4 --drop 0.8 --bf16 --threads "$threads" --save-every 200
  train structure --data "$work/train/easy" "$work/train/hard" --out "$work/runs/structure" \
    --minutes 45 --lr 6e-4 --drop 0.85 --bf16 --threads "$threads" --save-every 200 --resume
  ;;
synthesis)
  # Stage 2 (G_D, G_L frozen): the full model and the three ablations, the same budget each
  # (steps, so runs that share the machine get equal budgets).
  steps=${STEPS:-560}
  for variant in full no-upsample no-prior no-consistency; do
    flags=()
    [ "$variant" = full ] || flags=("--$variant")
    train synthesis --data "$work/train/easy" "$work/train/hard" --out "$work/runs/$variant" \
      --structure "$work/runs/structure/last.pt" --steps "$steps" --lr 4e-4 --drop 0.8 \
      --bf16 --threads "$threads" --save-every 100 "${flags[@]}"
  done
  # The shipped model: the full run continued to 1200 steps.
  cp -r "$work/runs/full" "$work/runs/full-long"
  train synthesis --data "$work/train/easy" "$work/train/hard" --out "$work/runs/full-long" \
    --structure "$work/runs/structure/last.pt" --steps 1200 --lr 4e-4 --drop 0.8 \
    --bf16 --threads "$threads" --save-every 100 --resume
  ;;
export)
  for variant in full-long full no-upsample no-prior no-consistency; do
    out=$work/models/$variant
    [ "$variant" = full-long ] && out=$PWD/models
    (cd train && "$py" -m pnvs_train.export --structure "$work/runs/structure/last.pt" \
      --synthesis "$work/runs/$variant/last.pt" --out "$out")
  done
  ;;
eval)
  cargo build --release --locked -p pnvs-cli
  data=(--data "$work/test/easy" --data "$work/test/hard" --downsample 4)
  # Table 1: the shipped model on all 600 targets per set.
  "$pnvs" eval "${data[@]}" --methods geometry,geometry-fill,pnvs,pnvs-gt-depth,pnvs-gt-depth-layout \
    --models models --csv "$work/eval_shipped.csv"
  # Table 3: the equal-budget runs on the first 300 targets per set.
  for variant in full no-upsample no-prior no-consistency; do
    "$pnvs" eval "${data[@]}" --limit 300 --methods pnvs,pnvs-gt-depth --models "$work/models/$variant" \
      --tag="-$variant" --csv "$work/eval_$variant.csv"
  done
  "$pnvs" eval-structure --data "$work/test/easy" --data "$work/test/hard" --downsample 4 \
    --models models --limit "${LIMIT_SOURCES:-100}"
  ;;
*)
  echo "usage: $0 data|structure|synthesis|export|eval" >&2
  exit 2
  ;;
esac
