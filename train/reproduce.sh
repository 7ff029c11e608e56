#!/usr/bin/env bash
# Reproduces the shipped models (models/) and their evaluation, stage by stage:
#   bash train/reproduce.sh data | structure | synthesis | export | eval
# Budgets are step time (minutes), so a faster machine takes more steps in the same budget; the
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
  # Stage 2 (G_D, G_L frozen): the full model and the three ablations, the same budget each.
  minutes=${MINUTES:-18}
  for variant in full no-upsample no-prior no-consistency; do
    flags=()
    [ "$variant" = full ] || flags=("--$variant")
    train synthesis --data "$work/train/easy" "$work/train/hard" --out "$work/runs/$variant" \
      --structure "$work/runs/structure/last.pt" --minutes "$minutes" --lr 4e-4 --drop 0.8 \
      --bf16 --threads "$threads" --save-every 100 "${flags[@]}"
  done
  ;;
export)
  for variant in full no-upsample no-prior no-consistency; do
    out=$work/models/$variant
    [ "$variant" = full ] && out=models
    (cd train && "$py" -m pnvs_train.export --structure "$work/runs/structure/last.pt" \
      --synthesis "$work/runs/$variant/last.pt" --out "$(realpath -m "../$out")")
  done
  ;;
eval)
  cargo build --release --locked -p pnvs-cli
  data=(--data "$work/test/easy" --data "$work/test/hard" --downsample 4 --limit "${LIMIT:-300}")
  "$pnvs" eval "${data[@]}" --methods geometry,geometry-fill,pnvs,pnvs-gt-depth,pnvs-gt-depth-layout \
    --models models --csv "$work/eval_full.csv"
  for variant in no-upsample no-prior no-consistency; do
    "$pnvs" eval "${data[@]}" --methods pnvs --models "$work/models/$variant" --tag "-$variant"
  done
  "$pnvs" eval-structure --data "$work/test/easy" --data "$work/test/hard" --downsample 4 \
    --models models --limit "${LIMIT_SOURCES:-100}"
  ;;
*)
  echo "usage: $0 data|structure|synthesis|export|eval" >&2
  exit 2
  ;;
esac
