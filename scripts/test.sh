#!/usr/bin/env bash
# Sets up what the checks need (idempotent, fast when present) and runs every check CI runs:
# formatting, clippy -D warnings, all tests and doctests, docs, and the core's no_std builds for
# a bare-metal target and wasm32.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"

step() { printf '\n== %s\n' "$*"; }

step "toolchain"
installed_targets=$(rustup target list --installed)
for target in wasm32-unknown-unknown x86_64-unknown-none; do
  grep -qx "$target" <<<"$installed_targets" || rustup target add "$target"
done
installed_components=$(rustup component list --installed)
for component in rustfmt clippy; do
  grep -q "^$component" <<<"$installed_components" || rustup component add "$component"
done
[ -d ../shared/fixtures/real ] || { echo "../shared/fixtures/real is missing: clone next to shared/" >&2; exit 1; }

step "format"
cargo fmt --all -- --check

step "clippy"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "docs"
RUSTDOCFLAGS="-D warnings" cargo doc --workspace --no-deps --locked --quiet

step "core without std"
cargo build -p pnvs-core --no-default-features --target x86_64-unknown-none --locked
cargo build -p pnvs-core --no-default-features --target wasm32-unknown-unknown --locked
cargo build -p pnvs-core --no-default-features --features alloc --target wasm32-unknown-unknown --locked

step "tests and doctests"
cargo test --workspace --locked
