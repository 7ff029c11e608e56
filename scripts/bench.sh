#!/usr/bin/env bash
# Every benchmark of docs/benchmarks.md in one run, against the reference implementations on the
# same inputs: `pnvs bench` (copy bandwidth, splat, layout maps, each network in tract; writes
# the inputs and outputs as NumPy files), scripts/bench.py (PyTorch, NumPy, the Python layout
# maps, onnxruntime on those files: figures, ratios and output differences), the single ops
# where tract and onnxruntime differ (scripts/bench_tract_ops.py), batch synthesis
# throughput, and web/tests/bench.mjs (the page's steps in headless Chromium next to native).
# Needs what scripts/test.sh sets up (the venv, Chromium); installs onnxruntime into the venv and
# the page's node packages when missing. RUNS sets the timed runs per figure (default 10).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$HOME/.cargo/bin:$PATH"
target=${CARGO_TARGET_DIR:-$PWD/target}
venv=${PNVS_VENV:-$HOME/.cache/pnvs/venv}
runs=${RUNS:-10}
out=${BENCH_OUT:-$PWD/out/bench}
[ -x "$venv/bin/python" ] || { echo "no Python venv at $venv: run scripts/test.sh first" >&2; exit 1; }
"$venv/bin/python" -c 'import onnxruntime' 2>/dev/null \
  || "$venv/bin/pip" install --quiet --disable-pip-version-check -r scripts/bench-requirements.txt

cargo build --release --locked -p pnvs-cli
pnvs=$target/release/pnvs
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo
"$pnvs" bench --out "$out" --runs "$runs"
echo
"$venv/bin/python" scripts/bench.py "$out" "$runs"
echo
"$venv/bin/python" scripts/bench_tract_ops.py

echo
rm -rf "$out/batch"
"$pnvs" synthesize --image tests/fixtures --translation 0.5,0,0 --translation 0,0.5,0 \
  --translation -0.3,-0.3,0 --full-resolution -o "$out/batch" 2>/dev/null | sed 's/^/batch, full resolution: /'
rm -rf "$out/batch"
"$pnvs" synthesize --image tests/fixtures --translation 0.5,0,0 --translation 0,0.5,0 \
  --translation -0.3,-0.3,0 -o "$out/batch" 2>/dev/null | sed 's/^/batch, 256×128: /'

echo
if ! cmp -s web/package-lock.json web/node_modules/.pnvs-installed 2>/dev/null; then
  (cd web && npm ci --no-audit --no-fund --loglevel=error && cp package-lock.json node_modules/.pnvs-installed)
fi
CARGO_TARGET_DIR="$target" bash scripts/web.sh --build-only >/dev/null
RUNS=5 node web/tests/bench.mjs
