#!/usr/bin/env bash
# Sets up what the checks need (idempotent, fast when present) and runs every check CI runs:
# formatting, clippy -D warnings (the page's wasm bindings included), all tests and doctests,
# docs, the core's no_std builds for a bare-metal target and wasm32, the file formats crate for
# wasm32, the published crates (pnvs-core, pnvs-formats) built with the minimum supported Rust and
# packaged, PSNR/SSIM checked against scikit-image, the training package's tests (a few training
# steps, ONNX export run by tract, the splat against the core's golden files) in a Python venv it
# creates, the web page built and tested in headless Chromium (installed from Debian when
# missing) with its wasm bindings tested in Node, and the fuzz targets: every committed corpus
# replayed, then each target fuzzed for FUZZ_SECONDS (default 20), FUZZ_JOBS (default: the
# cores) targets at a time.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"

# Each step says when it began, so a slow run shows where its time went.
step() { printf '\n== %s (at %d s)\n' "$*" "$SECONDS"; }

step "toolchain"
installed_targets=$(rustup target list --installed)
for target in wasm32-unknown-unknown x86_64-unknown-none; do
  grep -qx "$target" <<<"$installed_targets" || rustup target add "$target"
done
installed_components=$(rustup component list --installed)
for component in rustfmt clippy; do
  grep -q "^$component" <<<"$installed_components" || rustup component add "$component"
done
rustup toolchain list | grep -q '^nightly' || { echo "the fuzz step needs a nightly toolchain (rustup toolchain install nightly)" >&2; exit 1; }
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz

step "python environment"
# Outside the clone so repeated runs reuse it; rebuilt when the requirements change.
venv=${PNVS_VENV:-$HOME/.cache/pnvs/venv}
requirements=$(cat tests/python/requirements.txt train/requirements.txt)
if [ "$requirements" != "$(cat "$venv/requirements.txt" 2>/dev/null)" ]; then
  rm -rf "$venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet --disable-pip-version-check \
    -r tests/python/requirements.txt -r train/requirements.txt
  printf '%s\n' "$requirements" >"$venv/requirements.txt"
fi

step "format"
cargo fmt --all -- --check
cargo fmt --manifest-path fuzz/Cargo.toml -- --check

step "clippy"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "docs"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked --quiet

step "core without std"
cargo build -p pnvs-core --no-default-features --target x86_64-unknown-none --locked
cargo build -p pnvs-core --no-default-features --features alloc --target x86_64-unknown-none --locked
cargo build -p pnvs-core --no-default-features --target wasm32-unknown-unknown --locked
cargo build -p pnvs-core --no-default-features --features alloc --target wasm32-unknown-unknown --locked

step "file formats for the browser"
cargo build -p pnvs-formats --target wasm32-unknown-unknown --locked

step "minimum supported Rust and packaging of the published crates"
# pnvs-core and pnvs-formats are what engines embed: they build with the rust-version the
# workspace states, and package cleanly (docs.rs metadata, README, no warnings).
msrv=$(awk -F'"' '/^rust-version/ { print $2; exit }' Cargo.toml)
rustup run "$msrv" rustc --version >/dev/null 2>&1 || rustup toolchain install "$msrv" --profile minimal
cargo +"$msrv" build -p pnvs-core -p pnvs-formats --locked --quiet
package_log=$(cargo package -p pnvs-core -p pnvs-formats --locked --allow-dirty 2>&1) || { echo "$package_log" >&2; exit 1; }
if grep -q '^warning' <<<"$package_log"; then echo "$package_log" >&2; echo "cargo package warned" >&2; exit 1; fi
echo "pnvs-core and pnvs-formats build with Rust $msrv and package without warnings"

step "tests and doctests"
cargo test --workspace --locked

step "metrics against scikit-image"
# The release CLI, which the training package and the page's tests run too: a debug build here
# would compile tract once more, about 11 minutes of a cold run on two cores.
cargo build --release --locked -p pnvs-cli
"$venv/bin/python" tests/python/check_metrics.py "${CARGO_TARGET_DIR:-$PWD/target}/release/pnvs"

step "training package"
PNVS_BIN="${CARGO_TARGET_DIR:-$PWD/target}/release/pnvs" \
  "$venv/bin/python" -m pytest -q -p no:warnings -p no:cacheprovider train

step "web page in Chromium"
# Chromium, ffmpeg and Node from Debian when missing; the page's node packages (three.js, playwright-core) pinned
# by web/package-lock.json; the page built as scripts/web.sh serves it.
source scripts/web-packages.sh
command -v chromium >/dev/null || apt_install chromium
command -v ffprobe >/dev/null || apt_install ffmpeg # reads the page's videos
CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}" bash scripts/web.sh --build-only
PNVS_BIN="${CARGO_TARGET_DIR:-$PWD/target}/release/pnvs" node --test web/tests/

step "fuzz"
fuzz_target_dir=${CARGO_TARGET_DIR:-$PWD/target}/fuzz
fuzz_seconds=${FUZZ_SECONDS:-20}
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT
# One target's fuzzing, its log in the scratch folder; a failure prints the log's end and
# returns non-zero, leaving the input under $scratch.
fuzz_run() {
  local target=$1 log="$scratch/$1.$2.log"
  shift 2
  if ! cargo +nightly fuzz run --target-dir "$fuzz_target_dir" "$target" "$@" >"$log" 2>&1; then
    # The panic's message comes before the long backtrace that a plain tail would show alone.
    grep -m1 -A1 'panicked at' "$log" >&2 || true
    tail -n 40 "$log" >&2
    echo "fuzz target $target failed (input under $scratch)" >&2
    return 1
  fi
  grep -E '^Done' "$log" | sed "s/^/$target: /"
}
# Replay every committed input, then explore; new inputs go to a scratch corpus, not the tree.
fuzz_target() {
  local target=$1
  mkdir -p "$scratch/$target"
  fuzz_run "$target" replay "corpus/$target" -- -runs=0 &&
    fuzz_run "$target" explore "$scratch/$target" "corpus/$target" -- \
      -max_total_time="$fuzz_seconds" -max_len=4096 -artifact_prefix="$scratch/"
}
cd fuzz
cargo +nightly fuzz build --target-dir "$fuzz_target_dir"
targets=$(cargo +nightly fuzz list)
# libFuzzer runs on one thread: one target per core at a time, each for its full time.
fuzz_jobs=${FUZZ_JOBS:-$(nproc)}
running=0
failed=0
for target in $targets; do
  [ "$failed" = 0 ] || break
  fuzz_target "$target" &
  running=$((running + 1))
  if [ "$running" -ge "$fuzz_jobs" ]; then
    wait -n || failed=1
    running=$((running - 1))
  fi
done
while [ "$running" -gt 0 ]; do
  wait -n || failed=1
  running=$((running - 1))
done
if [ "$failed" != 0 ]; then
  trap - EXIT
  exit 1
fi
echo "fuzz: $(wc -w <<<"$targets") targets, corpora replayed, ${fuzz_seconds} s of fuzzing each"
