#!/usr/bin/env bash
# Builds the web demo (the pipeline in WebAssembly, the page, the networks and the examples) into
# out/web/ and serves it on http://127.0.0.1:8000/ (PNVS_PORT to change). Installs what it needs:
# the wasm32 rustup target, wasm-bindgen-cli at the version Cargo.lock pins (cached in
# ~/.cache/pnvs/tools), the pinned nightly toolchain with its std sources (the threaded build),
# Node from Debian and the page's node packages (scripts/web-packages.sh).
# `--build-only` stops after building.
set -euo pipefail
cd "$(dirname "$0")/.."

CACHE="${PNVS_CACHE:-$HOME/.cache/pnvs}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$CACHE/target}"
OUT="${PNVS_WEB_OUT:-out/web}"

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi
# The threaded build rebuilds std with atomics, which only a nightly compiler does; pinned, so a
# new nightly cannot break the page.
nightly=nightly-2026-05-19
if ! rustup component list --toolchain "$nightly" --installed 2>/dev/null | grep -q '^rust-src'; then
  rustup toolchain install "$nightly" --profile minimal --component rust-src
fi

version="$(awk '/^name = "wasm-bindgen"$/ { getline; gsub(/[^0-9.]/, ""); print; exit }' Cargo.lock)"
bindgen="$CACHE/tools/bin/wasm-bindgen"
if ! { [ -x "$bindgen" ] && "$bindgen" --version | grep -qF "$version"; }; then
  echo "installing wasm-bindgen-cli $version (once, a few minutes)"
  CARGO_TARGET_DIR="$CACHE/tools-target" cargo install --quiet --root "$CACHE/tools" \
    wasm-bindgen-cli --version "$version" --force
fi

source scripts/web-packages.sh

# Two builds of the bindings: pkg/ on one thread for any page, pkg-threads/ for a
# cross-origin-isolated one (workers sharing the module's memory, up to 4 GiB of it, as the one
# thread build may use). simd128 for the wasm target only, so native builds keep their cache; the
# threaded build in a target folder of its own, as its std differs.
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="-C target-feature=+simd128" \
  cargo build --quiet --release --target wasm32-unknown-unknown -p pnvs-wasm
threads_flags="-C target-feature=+simd128,+atomics,+bulk-memory,+mutable-globals"
for arg in --shared-memory --import-memory --max-memory=4294967296 --export=__wasm_init_tls \
  --export=__tls_size --export=__tls_align --export=__tls_base; do
  threads_flags+=" -C link-arg=$arg"
done
CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="$threads_flags" \
  cargo "+$nightly" build --quiet --release --target wasm32-unknown-unknown -p pnvs-wasm \
  --features threads -Z build-std=panic_abort,std --target-dir "$CARGO_TARGET_DIR/threads"

rm -rf "$OUT.new"
mkdir -p "$OUT.new/models"
"$bindgen" --target web --no-typescript --remove-name-section --out-dir "$OUT.new/pkg" \
  "$CARGO_TARGET_DIR/wasm32-unknown-unknown/release/pnvs_wasm.wasm"
"$bindgen" --target web --no-typescript --remove-name-section --out-dir "$OUT.new/pkg-threads" \
  "$CARGO_TARGET_DIR/threads/wasm32-unknown-unknown/release/pnvs_wasm.wasm"
# With PNVS_WASM_OPT=1, wasm-opt -O3 from npm's binaryen (web/node_modules; Debian's is too old for
# wasm-bindgen's output): about 30 % smaller, but minutes of work on two cores.
opt=web/node_modules/.bin/wasm-opt
if [ -x "$opt" ] && [ "${PNVS_WASM_OPT:-0}" = 1 ]; then
  for pkg in pkg pkg-threads; do
    "$opt" -O3 --enable-simd --enable-bulk-memory --enable-nontrapping-float-to-int \
      --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
      --enable-threads "$OUT.new/$pkg/pnvs_wasm_bg.wasm" -o "$OUT.new/$pkg/pnvs_wasm_bg.wasm"
  done
fi
cp web/index.html web/*.js web/style.css "$OUT.new/"
# three.js and mediabunny from npm (pinned by web/package-lock.json), served from the page's
# own origin.
mkdir -p "$OUT.new/vendor/three" "$OUT.new/vendor/mediabunny"
cp web/node_modules/three/build/three.module.js web/node_modules/three/build/three.core.js \
  web/node_modules/three/LICENSE "$OUT.new/vendor/three/"
cp web/node_modules/mediabunny/dist/bundles/mediabunny.min.mjs \
  "$OUT.new/vendor/mediabunny/mediabunny.min.js"
cp web/node_modules/mediabunny/LICENSE "$OUT.new/vendor/mediabunny/"
cp -r tests/fixtures "$OUT.new/examples"
cp models/model.json models/encoder.onnx models/depth.onnx models/upsample.onnx models/synth.onnx "$OUT.new/models/"
rm -rf "$OUT"
mv "$OUT.new" "$OUT"
echo "built $OUT ($(du -sh "$OUT" | cut -f1))"

if [ "${1:-}" = "--build-only" ]; then
  exit 0
fi
exec python3 scripts/serve.py "$OUT" --port "${PNVS_PORT:-8000}"
