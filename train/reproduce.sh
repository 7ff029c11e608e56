#!/usr/bin/env bash
# Reproduces the shipped models (models/) and their evaluation, stage by stage:
#   bash train/reproduce.sh data | init | structure | synthesis | export
# then `continue` (stage 2 further from its committed checkpoint), `ablation`, `fitted` and
# `continue-structure` (stage 1 further, over the fitted rooms too), `data-kitchens` (with
# SCENES=200), `free-floor` (stage 1 with the free floor), `two-blocks` (a cheaper G_S) and
# `objects` (G_D alone, its loss weighted up on furniture), `photometric-depth` (a wider G_D
# trained with photometric augmentation, from `objects`' result), `trusted-depth` (that G_D told
# whether its room is given or estimated), `data-more`, `data-mirrors` and `more-depth` (that G_D
# trained on over three times the rooms, mirrors among them) and `eval`: the shipped model is the
# result of all of them in this order. `berhu` (G_D with a reverse Huber depth loss) is measured
# in the model card and not shipped; so are `wide-depth` (a deeper, wider G_D from the shipped
# one), `continue-depth` (the photometric G_D's run trained further) and `data-more2` with
# `more-depth2` (the shipped G_D over another draw of rooms), `synthesis-over-depth` (G_S
# trained over the shipped G_D) and `layout-mirrors` (G_L alone over rooms with mirrors).
# Budgets are step time (minutes: a faster machine takes more steps) or steps; the figures in
# models/MODEL_CARD.md come from the 2-core CPU machine named there, where structure and the first
# part of synthesis ran side by side (one thread each), then the second part of synthesis beside
# the ablation.
# WORK (default ~/pnvs-work) holds the data and runs; PNVS_VENV the Python environment that
# scripts/test.sh creates.
set -euo pipefail
cd "$(dirname "$0")/.."
work=${WORK:-$HOME/pnvs-work}
py=${PNVS_VENV:-$HOME/.cache/pnvs/venv}/bin/python
pnvs=${CARGO_TARGET_DIR:-$PWD/target}/release/pnvs
threads=${THREADS:-1}
train() { (cd train && "$py" -m pnvs_train.train "$@"); }
# G_D alone (G_L frozen) fine-tuned from the shipped stage 1 into runs/NAME over the free-floor
# run's data, lr 1.5e-4 dropped at 80 %, two threads: depth_run NAME MINUTES EXTRA-FLAGS...
depth_run() {
  local run="$work/runs/$1" minutes=$2
  shift 2
  mkdir -p "$run"
  [ -f "$run/start.pt" ] || cp models/checkpoints/structure.pt "$run/start.pt"
  train structure --data "$work/train/easy" "$work/train-kitchens/easy" "$work/train-kitchens/hard" \
    --out "$run" --init-structure "$run/start.pt" --free-floor --depth-only "$@" \
    --minutes "$minutes" --lr 1.5e-4 --drop 0.8 --threads "${THREADS:-2}" --save-every 100 \
    --resume ${BF16:+--bf16}
}

# Fresh rooms for G_D at the networks' size with their layout maps and the rooms the shipped G_L
# fits to them: SCENES living rooms per set into $work/NAME/{easy,hard} and half as many with
# kitchens into $work/NAME-kitchens/{easy,hard}: extra_rooms NAME SEED KITCHEN-SEED SCENES FLAGS...
extra_rooms() {
  local name=$1 seed=$2 kitchen_seed=$3 n=$4
  shift 4
  cargo build --release --locked -p pnvs-cli
  for set in easy hard; do
    "$pnvs" dataset --out "$work/$name/$set" --set "$set" --scenes "$n" --seed "$seed" \
      --resolution 128x256 --val-fraction 0.02 --furnishing living "$@"
    "$pnvs" dataset --out "$work/$name-kitchens/$set" --set "$set" --scenes $((n / 2)) \
      --seed "$kitchen_seed" --resolution 128x256 --val-fraction 0.02 --furnishing with-kitchens "$@"
    for d in "$work/$name/$set" "$work/$name-kitchens/$set"; do
      "$pnvs" layout-maps "$d" --resolution 128x256
      "$pnvs" layout-maps "$d" --resolution 128x256 --fitted models
    done
  done
}

# RUN's last.pt exported with the committed synthesis checkpoint into $work/models/NAME; with
# SHIP=1 its G_D is also copied into models/ and the checkpoint back: export_depth RUN NAME
export_depth() {
  (cd train && "$py" -m pnvs_train.export --structure "$1/last.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$work/models/$2")
  if [ -n "${SHIP:-}" ]; then
    cp "$work/models/$2/depth.onnx" "$work/models/$2/model.json" models/
    cp "$1/last.pt" models/checkpoints/structure.pt
  fi
}

# The committed G_D trained on over the sets SET... into runs/NAME with the trusted G_D's flags, a
# fresh optimizer at lr 1e-4 dropped at 80 %, to MINUTES (default DEFAULT) of step time, then
# export_depth: more_depth NAME DEFAULT SET... [-- EXTRA-FLAGS...]
more_depth() {
  local name=$1 minutes=$2 sets=() run="$work/runs/$1"
  shift 2
  while [ $# -gt 0 ] && [ "$1" != "--" ]; do sets+=("$1"); shift; done
  [ $# -gt 0 ] && shift
  mkdir -p "$run"
  [ -f "$run/start.pt" ] || cp models/checkpoints/structure.pt "$run/start.pt"
  train structure --data "${sets[@]}" --free-floor --depth-only --depth-widths 8,16,32,96,128 \
    --depth-blocks 2 --out "$run" --init-structure "$run/start.pt" --w-objects 2 --photometric \
    --room-trust --scaled-rooms --threads "${THREADS:-2}" --save-every 100 --resume --bf16 \
    --lr 1e-4 --minutes "${MINUTES:-$minutes}" --drop 0.8 "$@"
  export_depth "$run" "$name"
}

# G_D of RUN's last.pt interpolated ALPHA (default half) of the way from its start.pt
# (pnvs_train.interpolate, into RUN/mixed.pt), exported with the committed synthesis checkpoint
# into OUT: depth_mixed RUN OUT
depth_mixed() {
  (cd train && "$py" -m pnvs_train.interpolate "$1/start.pt" "$1/last.pt" \
    --alpha "${ALPHA:-0.5}" --only depth --out "$1/mixed.pt")
  (cd train && "$py" -m pnvs_train.export --structure "$1/mixed.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$2")
}
# The wider G_D's data (the living and kitchen rooms, easy and hard) and shape.
wide_depth=(--data "$work/train/easy" "$work/train/hard" "$work/train-kitchens/easy"
  "$work/train-kitchens/hard" --free-floor --depth-only --depth-widths 8,16,32,96,128
  --depth-blocks 2)

case ${1:-} in
data)
  cargo build --release --locked -p pnvs-cli
  for set in easy hard; do
    # Training data at the networks' size; held-out test data at 512x1024 (evaluated at 256x512).
    "$pnvs" dataset --out "$work/train/$set" --set "$set" --scenes 600 --seed 100 \
      --resolution 128x256 --val-fraction 0.02 --furnishing living
    "$pnvs" layout-maps "$work/train/$set" --resolution 128x256
    "$pnvs" dataset --out "$work/test/$set" --set "$set" --scenes 30 --seed 9000 --val-fraction 1 \
      --furnishing living
  done
  ;;
init)
  # The warm start: the previous release's networks (git tag-free: the commit before the
  # layout-guided depth), with G_D widened to take the layout depth and its head at zero.
  mkdir -p "$work/init"
  for f in encoder.onnx upsample.onnx synth.onnx model.json; do
    git show "${INIT_COMMIT:-ba83e07}:models/$f" > "$work/init/$f"
  done
  train structure --data "$work/train/easy" "$work/train/hard" --out "$work/runs/s0" \
    --init-onnx "$work/init" --steps 1 --lr 1e-12 --threads "$threads"
  ;;
structure)
  # Stage 1, G_D (over the layout depth) and G_L, from the warm start: 26 min of step time.
  train structure --data "$work/train/easy" "$work/train/hard" --out "$work/runs/structure" \
    --init-onnx "$work/init" --minutes 26 --lr 3e-4 --drop 0.8 --threads "$threads" \
    --save-every 100 --resume
  ;;
synthesis)
  # Stage 2 of the shipped model, in two parts that ran beside stage 1: first with the warm
  # start's G_D (the bare layout depth) for the estimated half of the depths, then resumed over
  # the trained stage 1.
  data=(--data "$work/train/easy" "$work/train/hard")
  train synthesis "${data[@]}" --out "$work/runs/full" --structure "$work/runs/s0/last.pt" \
    --init-onnx "$work/init" --minutes 26 --lr 3e-4 --drop 0.9 --threads "$threads" \
    --save-every 50 --resume
  train synthesis "${data[@]}" --out "$work/runs/full" --structure "$work/runs/structure/last.pt" \
    --minutes "${MINUTES_2:-38}" --lr 3e-4 --drop 0.85 --threads "$threads" \
    --save-every 50 --resume
  ;;
ablation)
  # The layout-prior ablation: the shipped networks fine-tuned with and without B_t, C_t
  # (without them G_S's first convolution keeps its other input channels) over the shipped
  # stage 1, two seeds each, the same steps, in bfloat16 autocast with BF16=1.
  for seed in 1 2; do
    for variant in prior no-prior; do
      flags=(--seed "$seed")
      [ "$variant" = prior ] || flags+=(--no-prior)
      train synthesis --data "$work/train/easy" "$work/train/hard" \
        --out "$work/runs/$variant-$seed" --structure "$PWD/models/checkpoints/structure.pt" \
        --init-onnx "$PWD/models" --steps "${STEPS:-150}" --lr 3e-4 --drop 0.8 \
        --threads "$threads" --save-every 50 --resume ${BF16:+--bf16} "${flags[@]}"
      (cd train && "$py" -m pnvs_train.export --structure "$PWD/../models/checkpoints/structure.pt" \
        --synthesis "$work/runs/$variant-$seed/last.pt" --out "$work/models/$variant-$seed")
    done
  done
  ;;
export)
  (cd train && "$py" -m pnvs_train.export --structure "$work/runs/structure/last.pt" \
    --synthesis "$work/runs/full/last.pt" --out "$PWD/../models")
  ;;
berhu)
  # Measured, not shipped: G_D from the shipped stage 1 with the reverse Huber depth loss
  # (quadratic beyond a log error of 0.1) beside the furniture weight, 40 min of step time.
  depth_run berhu "${MINUTES:-40}" --w-objects 2 --depth-berhu 0.1
  (cd train && "$py" -m pnvs_train.export --structure "$work/runs/berhu/last.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$work/models/berhu")
  ;;
objects)
  # G_D alone fine-tuned from the shipped stage 1 (G_L frozen: the room it fits does not move),
  # its depth loss weighted 1 + W_OBJECTS on the object pixels (true depth 5 % or more in front
  # of the true room), on the free-floor run's data, 50 min of step time with two threads, lr
  # 1.5e-4 dropped at 80 %; then G_D interpolated half-way back to the checkpoint it started from
  # (the run alone breaks the real bedroom's balcony doors; the midpoint keeps most of its gain
  # on furniture), exported with the committed synthesis checkpoint into models/, and the
  # interpolated checkpoint copied back.
  depth_run objects "${MINUTES:-50}" --w-objects "${W_OBJECTS:-2}"
  depth_mixed "$work/runs/objects" "$PWD/models"
  cp "$work/runs/objects/mixed.pt" models/checkpoints/structure.pt
  ;;
wide-depth)
  # A deeper, wider G_D (levels 8-16-32-96-128, two residual blocks at the coarsest) widened from
  # the shipped one so that it starts as the same function (`nets.widen_depth`), G_L frozen,
  # trained alone like `objects` but over the hard living rooms too, MINUTES of step time with two
  # threads; exported with the committed synthesis checkpoint into $work/models/wide-depth, with
  # G_D interpolated half-way back to its widened start beside it ($work/models/wide-depth-mixed).
  # PHOTOMETRIC=1: the same with random exposure, white balance, gamma, contrast and noise on the
  # images (`data.photometric`), into wide-depth-photometric and wide-depth-photometric-mixed.
  name="wide-depth${PHOTOMETRIC:+-photometric}"
  # Both start from the stage 1 that shipped before this G_D (commit WIDE_FROM).
  run="$work/runs/$name"
  mkdir -p "$run" "$work/init"
  git show "${WIDE_FROM:-154a96d}:models/checkpoints/structure.pt" > "$work/init/structure-before-wide.pt"
  wide=(structure "${wide_depth[@]}" --out "$run" --init-structure "$work/init/structure-before-wide.pt"
    --w-objects "${W_OBJECTS:-2}" --threads "${THREADS:-2}" --save-every 100 --resume ${BF16:+--bf16}
    ${PHOTOMETRIC:+--photometric})
  if [ ! -f "$run/start.pt" ]; then
    # The widened start, kept for the interpolation (one step at a vanishing learning rate).
    train "${wide[@]}" --steps 1 --lr 1e-12
    cp "$run/last.pt" "$run/start.pt"
  fi
  train "${wide[@]}" --minutes "${MINUTES:-50}" --lr 1.5e-4 --drop 0.8
  (cd train && "$py" -m pnvs_train.export --structure "$run/last.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$work/models/$name")
  depth_mixed "$run" "$work/models/$name-mixed"
  ;;
photometric-depth)
  # The release before's G_D: `wide-depth` with PHOTOMETRIC=1, 45 min of step time with two threads
  # (7 730 steps), the run itself (not interpolated back) exported with the committed synthesis
  # checkpoint into models/, and its checkpoint copied back.
  PHOTOMETRIC=1 MINUTES="${MINUTES:-45}" bash "$0" wide-depth
  cp "$work/models/wide-depth-photometric/depth.onnx" "$work/models/wide-depth-photometric/model.json" models/
  cp "$work/runs/wide-depth-photometric/last.pt" models/checkpoints/structure.pt
  ;;
continue-depth)
  # Measured in the model card and not shipped: the `photometric-depth` run resumed from its
  # state (commit DEPTH_FROM) to MINUTES of step time in all (the state holds 45), lr back at
  # 1.5e-4 and dropped at 85 %, in bfloat16 autocast (0.13 s a step on an AMD EPYC with AVX-512
  # bf16; the float32 run took 0.35 s on one with AVX2 only); then G_D interpolated ALPHA of the
  # way from that state to the run's end, exported with the committed synthesis checkpoint into
  # $work/models/continue-depth.
  run="$work/runs/continue-depth"
  mkdir -p "$run"
  [ -f "$run/start.pt" ] || git show "${DEPTH_FROM:-aa79ffe}:models/checkpoints/structure.pt" > "$run/start.pt"
  [ -f "$run/last.pt" ] || cp "$run/start.pt" "$run/last.pt"
  train structure "${wide_depth[@]}" --out "$run" --init-structure "$run/start.pt" --w-objects 2 \
    --photometric --threads "${THREADS:-2}" --save-every 100 --resume --bf16 \
    --minutes "${MINUTES:-80}" --lr 1.5e-4 --drop 0.85
  depth_mixed "$run" "$work/models/continue-depth"
  ;;
trusted-depth)
  # G_D that reads whether its room is given or estimated (`--room-trust`, `train.trust_room`):
  # the G_D before it with the new input at zero (the same function), a fresh optimizer, in
  # bfloat16 autocast (0.11 s a step on an AMD EPYC with AVX-512 bf16), lr 1.5e-4. The given
  # rooms were first the true and the perturbed ones (12 500 steps, 32 min), then half of them
  # the true room with its walls moved by up to e^±0.3 (`--scaled-rooms`: `source_scaled_depth`,
  # which `data`'s layout-maps draws; the measured run drew the factor per step in Python, so a
  # rerun differs there), to MINUTES of step time
  # in all with the lr dropped at 85 %; exported with the committed synthesis checkpoint into
  # $work/models/trusted-depth (this release's G_D, in the model card); SHIP=1 also copies it
  # into models/ and its checkpoint back.
  run="$work/runs/trusted-depth"
  mkdir -p "$run"
  [ -f "$run/start.pt" ] || git show "${DEPTH_FROM:-aa79ffe}:models/checkpoints/structure.pt" > "$run/start.pt"
  trusted=(structure "${wide_depth[@]}" --out "$run" --init-structure "$run/start.pt" --w-objects 2
    --photometric --room-trust --threads "${THREADS:-2}" --save-every 100 --resume --bf16
    --lr 1.5e-4)
  train "${trusted[@]}" --steps 12500 --drop 1.0
  train "${trusted[@]}" --scaled-rooms --minutes "${MINUTES:-70}" --drop 0.85
  export_depth "$run" trusted-depth
  ;;
data-more)
  # More rooms for G_D, which reads its training rooms' furniture twice as well as new rooms'
  # (object AbsRel 0.09 on its training sources against 0.17 held out): fresh seeds, SCENES
  # (default 800) living rooms and half as many with kitchens per set.
  extra_rooms train-more 20000 40000 "${SCENES:-800}"
  ;;
data-more2)
  # A second draw of data-more's rooms, fresh seeds: SCENES (default 1200) living rooms and half
  # as many with kitchens per set.
  extra_rooms train-more2 80000 90000 "${SCENES:-1200}"
  ;;
data-mirrors)
  # Rooms with one to three framed wall mirrors (`dataset --mirrors`: the glass shows the room
  # reflected, the depth keeps the wall's distance), fresh seeds: SCENES (default 300) living
  # rooms and half as many with kitchens per set.
  extra_rooms train-mirrors 60000 70000 "${SCENES:-300}" --mirrors
  ;;
more-depth)
  # The G_D that reads the room's trust (`trusted-depth`'s, committed) trained on over the rooms
  # of `data-more` and `data-mirrors` and the ones before, with the same flags, a fresh
  # optimizer at lr 1e-4 dropped at 80 %, to MINUTES of step time; exported with the committed
  # synthesis checkpoint into $work/models/more-depth, and with SHIP=1 into models/.
  more_depth more-depth 65 "$work"/train{,-kitchens,-more,-more-kitchens,-mirrors,-mirrors-kitchens}/{easy,hard}
  ;;
more-depth2)
  # This release's G_D (`more-depth`'s, committed) trained on over the rooms of `data-more2` too
  # (8 600 sources; `--sources-only` keeps them in memory), the same flags, a fresh optimizer at
  # lr 1e-4 dropped at 80 %, to MINUTES of step time; exported with the committed synthesis
  # checkpoint into $work/models/more-depth2, and with SHIP=1 into models/.
  more_depth more-depth2 60 "$work"/train{,-kitchens,-more,-more-kitchens,-more2,-more2-kitchens,-mirrors,-mirrors-kitchens}/{easy,hard} \
    -- --sources-only
  ;;
eval)
  cargo build --release --locked -p pnvs-cli
  # At the paper's size: the 512x1024 test renders area-averaged to 256x512.
  data=(--data "$work/test/easy" --data "$work/test/hard" --downsample 2)
  "$pnvs" eval "${data[@]}" --models models --csv "$work/eval_shipped.csv" \
    --methods geometry,geometry-fill,geometry-fill-full,layout-fill,depth-fill,depth-fill-full,pnvs,pnvs-gt-depth,pnvs-gt-depth-layout,pnvs-full,pnvs-gt-depth-full
  # Where the gap to the true depth lies: G_D's worst readings replaced by the true depth.
  for fraction in 0.05 0.2 1; do
    "$pnvs" eval "${data[@]}" --models models --methods depth-fill,pnvs,pnvs-full \
      --depth-oracle "$fraction" --csv "$work/eval_oracle_$fraction.csv"
  done
  # The classical rows again with the composite's z-buffer (softmax, 0.1 m).
  "$pnvs" eval "${data[@]}" --methods geometry-fill,geometry-fill-full,layout-fill --models models \
    --zbuffer softmax --temperature 0.1 --csv "$work/eval_softmax.csv"
  for seed in 1 2; do
    for variant in prior no-prior; do
      "$pnvs" eval "${data[@]}" --methods pnvs-gt-depth,pnvs-full \
        --models "$work/models/$variant-$seed" --tag="-$variant-$seed" \
        --csv "$work/eval_$variant-$seed.csv"
    done
  done
  "$pnvs" eval-structure --data "$work/test/easy" --data "$work/test/hard" --downsample 4 \
    --models models
  "$pnvs" eval-reference --image tests/fixtures/bedroom.png \
    --layout tests/fixtures/bedroom.layout.json --camera-height 1.6 --turns 16
  ;;
fitted)
  # The layout depth of the room fitted to the shipped G_L's maps of every training source
  # (source_fitted_depth/): stage 1 then refines it for 30 % of its samples, the prior G_D meets
  # in the pipeline.
  cargo build --release --locked -p pnvs-cli
  for set in easy hard; do
    "$pnvs" layout-maps "$work/train/$set" --resolution 128x256 --fitted models
  done
  ;;
continue-structure)
  # Stage 1 trained on from its committed checkpoint (after `fitted`) to MINUTES of step time in
  # all, lr back at 3e-4 and dropped at 85 %, in bfloat16 autocast with BF16=1; then its weights
  # interpolated half-way back to the checkpoint it started from (pnvs_train.interpolate: the run
  # alone fits the synthetic rooms better and the real bedroom worse, the midpoint keeps most of
  # the first), exported with the committed synthesis checkpoint, and the interpolated
  # checkpoint (weights, with the run's optimizer state and step) copied back.
  mkdir -p "$work/runs/structure"
  cp models/checkpoints/structure.pt "$work/runs/structure/start.pt"
  cp models/checkpoints/structure.pt "$work/runs/structure/last.pt"
  train structure --data "$work/train/easy" "$work/train/hard" --out "$work/runs/structure" \
    --minutes "${MINUTES:-86}" --lr 3e-4 --drop 0.85 --threads "$threads" --save-every 100 \
    --resume ${BF16:+--bf16}
  (cd train && "$py" -m pnvs_train.interpolate "$work/runs/structure/start.pt" \
    "$work/runs/structure/last.pt" --alpha "${ALPHA:-0.5}" --out "$work/runs/structure/mixed.pt")
  (cd train && "$py" -m pnvs_train.export --structure "$work/runs/structure/mixed.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$PWD/../models")
  cp "$work/runs/structure/mixed.pt" models/checkpoints/structure.pt
  ;;
data-kitchens)
  # Rooms with kitchen runs, wall units, wardrobes and bar stools against the walls (the same
  # seeds and rooms as `data`, furnished anew), their layout maps and the rooms the shipped G_L
  # fits to them.
  cargo build --release --locked -p pnvs-cli
  for set in easy hard; do
    "$pnvs" dataset --out "$work/train-kitchens/$set" --set "$set" --scenes "${SCENES:-400}" \
      --seed 100 --resolution 128x256 --val-fraction 0.02 --furnishing with-kitchens
    "$pnvs" layout-maps "$work/train-kitchens/$set" --resolution 128x256
    "$pnvs" layout-maps "$work/train-kitchens/$set" --resolution 128x256 --fitted models
  done
  ;;
kitchens)
  # Stage 1 continued on those rooms from its committed checkpoint, to MINUTES of step time in
  # all (the checkpoint holds 76), lr back at 3e-4 and dropped at 85 %; exported with the
  # committed synthesis checkpoint into $work/models/kitchens for `pnvs eval-structure`.
  mkdir -p "$work/runs/kitchens"
  [ -f "$work/runs/kitchens/last.pt" ] || cp models/checkpoints/structure.pt "$work/runs/kitchens/last.pt"
  train structure --data "$work/train-kitchens/easy" "$work/train-kitchens/hard" \
    --out "$work/runs/kitchens" --minutes "${MINUTES:-111}" --lr 3e-4 --drop 0.85 \
    --threads "$threads" --save-every 100 --resume ${BF16:+--bf16}
  (cd train && "$py" -m pnvs_train.export --structure "$work/runs/kitchens/last.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$work/models/kitchens")
  ;;
free-floor)
  # Stage 1 with the free floor (G_L's mask head, G_D's third input), started from the stage 1
  # checkpoint before it (commit 6b758cb) with a fresh optimizer, on the living rooms' easy set
  # and the rooms with kitchens (`reproduce.sh data-kitchens`, SCENES 200 easy / 300 hard), 55 min
  # of step time with two threads; exported with the committed synthesis checkpoint into
  # models/, and the run's checkpoint copied back.
  mkdir -p "$work/init" "$work/runs/free-floor"
  git show "${FREE_FLOOR_FROM:-6b758cb}:models/checkpoints/structure.pt" > "$work/init/structure-before-free-floor.pt"
  train structure --data "$work/train/easy" "$work/train-kitchens/easy" "$work/train-kitchens/hard" \
    --out "$work/runs/free-floor" --init-structure "$work/init/structure-before-free-floor.pt" \
    --free-floor --minutes "${MINUTES:-55}" --lr 3e-4 --drop 0.8 --threads "${THREADS:-2}" \
    --save-every 100 --resume ${BF16:+--bf16}
  (cd train && "$py" -m pnvs_train.export --structure "$work/runs/free-floor/last.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$PWD/../models")
  cp "$work/runs/free-floor/last.pt" models/checkpoints/structure.pt
  ;;
continue)
  # Continues the shipped runs from the checkpoints committed in models/checkpoints (they resume
  # exactly: weights, optimizer state, step, step time, loss history): stage 2 to MINUTES of step
  # time in all, in bfloat16 autocast with BF16=1 (where the CPU has bf16 hardware), then export
  # into models/ and copy the checkpoint back for the next continuation.
  mkdir -p "$work/runs/structure" "$work/runs/full"
  cp models/checkpoints/structure.pt "$work/runs/structure/last.pt"
  cp models/checkpoints/synthesis.pt "$work/runs/full/last.pt"
  train synthesis --data "$work/train/easy" "$work/train/hard" --out "$work/runs/full" \
    --structure "$work/runs/structure/last.pt" --minutes "${MINUTES:-120}" --lr 3e-4 \
    --drop 0.85 --threads "$threads" --save-every 50 --resume ${BF16:+--bf16}
  (cd train && "$py" -m pnvs_train.export --structure "$work/runs/structure/last.pt" \
    --synthesis "$work/runs/full/last.pt" --out "$PWD/../models")
  cp "$work/runs/full/last.pt" models/checkpoints/synthesis.pt
  ;;
two-blocks)
  # G_S with 2 dilated residual blocks instead of 4 (14 % fewer multiply-adds per view): the
  # shipped networks' weights copied in by name (the first two blocks kept), G_F, Conv(Upsample)
  # and G_S fine-tuned over the shipped stage 1 with a fresh optimizer and discriminator, 42 min
  # of step time with two threads in float32, lr 1e-4 dropped at 80 %; exported into models/,
  # and the run's checkpoint copied back.
  train synthesis --data "$work/train/easy" "$work/train/hard" --out "$work/runs/two-blocks" \
    --structure "$PWD/models/checkpoints/structure.pt" --init-onnx "$PWD/models" \
    --synth-blocks 2 --minutes "${MINUTES:-42}" --lr 1e-4 --drop 0.8 --threads "${THREADS:-2}" \
    --save-every 50 --resume ${BF16:+--bf16}
  (cd train && "$py" -m pnvs_train.export --structure "$PWD/../models/checkpoints/structure.pt" \
    --synthesis "$work/runs/two-blocks/last.pt" --out "$PWD/../models")
  cp "$work/runs/two-blocks/last.pt" models/checkpoints/synthesis.pt
  ;;
synthesis-over-depth)
  # G_F, Conv(Upsample) and G_S fine-tuned over the shipped G_D and G_L (G_S last trained over
  # the stage 1 of `two-blocks`, three G_Ds before this one): the shipped networks' weights with a
  # fresh optimizer and discriminator, after `data` and `fitted`, the share FRACTION (default
  # half) of the samples splatted with the rendered depth, MINUTES (default 50) of step time on
  # THREADS (default 1) in bfloat16, lr 1e-4 dropped at 80 %; exported into
  # $work/models/synthesis-over-depth-FRACTION, and with SHIP=1 into models/ with its checkpoint.
  fraction=${FRACTION:-0.5}
  run="$work/runs/synthesis-over-depth-$fraction"
  train synthesis --data "$work/train/easy" "$work/train/hard" --out "$run" \
    --structure "$PWD/models/checkpoints/structure.pt" --init-onnx "$PWD/models" \
    --synth-blocks 2 --gt-depth-fraction "$fraction" --minutes "${MINUTES:-50}" --lr 1e-4 \
    --drop 0.8 --threads "${THREADS:-1}" --save-every 50 --resume --bf16
  (cd train && "$py" -m pnvs_train.export --structure "$PWD/../models/checkpoints/structure.pt" \
    --synthesis "$run/last.pt" --out "$work/models/synthesis-over-depth-$fraction")
  if [ -n "${SHIP:-}" ]; then
    cp "$work/models/synthesis-over-depth-$fraction"/{encoder.onnx,upsample.onnx,synth.onnx,model.json} models/
    cp "$run/last.pt" models/checkpoints/synthesis.pt
  fi
  ;;
layout-mirrors)
  # G_L alone (G_D kept bit for bit; measured in the model card, not shipped) trained on from
  # the committed stage 1 over `data`'s rooms and, with MIRRORS (default 1; 0 for the control
  # arm), `data-mirrors`' rooms with wall mirrors: a fresh optimizer, MINUTES (default 45) of
  # step time on THREADS (default 1) in bfloat16 with photometric augmentation, lr 1e-4 dropped
  # at 80 %; then interpolated ALPHA (default half; 1: the run's end) of the way from the
  # committed G_L (RUN/mixed.pt) and exported with the committed synthesis checkpoint into
  # $work/models/layout-mirrors-MIRRORS; with SHIP=1 its encoder and model.json into models/ and
  # mixed.pt as the stage 1 checkpoint.
  mirrors=${MIRRORS:-1}
  run="$work/runs/layout-mirrors-$mirrors"
  sets=("$work/train/easy" "$work/train/hard")
  [ "$mirrors" = 1 ] && sets+=("$work"/train-mirrors{,-kitchens}/{easy,hard})
  mkdir -p "$run"
  [ -f "$run/start.pt" ] || cp models/checkpoints/structure.pt "$run/start.pt"
  train structure --data "${sets[@]}" --out "$run" --init-structure "$run/start.pt" \
    --layout-only --free-floor --depth-widths 8,16,32,96,128 --depth-blocks 2 --room-trust \
    --photometric --minutes "${MINUTES:-45}" --lr 1e-4 --drop 0.8 --threads "${THREADS:-1}" \
    --save-every 200 --resume --bf16
  (cd train && "$py" -m pnvs_train.interpolate "$run/start.pt" "$run/last.pt" \
    --alpha "${ALPHA:-0.5}" --only layout --out "$run/mixed.pt")
  (cd train && "$py" -m pnvs_train.export --structure "$run/mixed.pt" \
    --synthesis "$PWD/../models/checkpoints/synthesis.pt" --out "$work/models/layout-mirrors-$mirrors")
  if [ -n "${SHIP:-}" ]; then
    cp "$work/models/layout-mirrors-$mirrors"/{encoder.onnx,model.json} models/
    cp "$run/mixed.pt" models/checkpoints/structure.pt
  fi
  ;;
*)
  echo "usage: $0 data|init|structure|synthesis|ablation|export|berhu|objects|wide-depth|photometric-depth|continue-depth|trusted-depth|data-more|data-more2|data-mirrors|more-depth|more-depth2|eval|fitted|continue-structure|data-kitchens|kitchens|free-floor|continue|two-blocks|synthesis-over-depth|layout-mirrors" >&2
  exit 2
  ;;
esac
