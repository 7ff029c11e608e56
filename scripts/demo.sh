#!/usr/bin/env bash
# Builds `pnvs`, then moves the camera in the real bedroom panorama (tests/fixtures) three
# ways: with the learned networks in models/ (the paper's method: estimated depth and layout,
# there and back again with the cycle PSNR, and the full-resolution composite), and with the layout's geometry alone (`warp`:
# view, hole mask, moved layout drawn over). Everything goes to out/demo/.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
fixtures=tests/fixtures

cargo build --release --locked -p pnvs-cli
pnvs=${CARGO_TARGET_DIR:-target}/release/pnvs
mkdir -p out/demo
for move in 0,1,0 -1,0,0 0.6,-0.8,0.3; do
  "$pnvs" warp --image "$fixtures/bedroom.png" --layout "$fixtures/bedroom.layout.json" \
    --move "$move" -o "out/demo/bedroom_move_${move//,/_}.png"
done
for move in 0,1,0 -1,0,0 0.6,-0.8,0.3; do
  "$pnvs" synthesize --image "$fixtures/bedroom.png" --translation "$move" --cycle \
    -o "out/demo/bedroom_pnvs_${move//,/_}.png"
  "$pnvs" synthesize --image "$fixtures/bedroom.png" --translation "$move" --full-resolution \
    -o "out/demo/bedroom_pnvs_full_${move//,/_}.png"
done
echo "open out/demo/*.png to see the views"

