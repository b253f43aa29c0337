#!/usr/bin/env bash
# One command for the inference table of docs/PERFORMANCE.md: our backends (XNNPACK, OpenCV DNN)
# against ONNX Runtime (npm onnxruntime-node) and TF.js WASM (@tensorflow/tfjs-backend-wasm, SIMD)
# on BlazePose lite/full/heavy and CenterNet 512/384/320, at 1 and 2 threads, with our kernels of
# every set the CPU has (P2CWS_NN_ISA: avx512, avx2, baseline = XNNPACK alone) and the achieved
# GFLOP/s against the core's FMA peak (the roofline), interleaved in one
# run (tools/bench/bench_peers.py explains the method). Prints a Markdown table.
#
#   tools/bench_peers.sh [--rounds N] [--min-ms MS] [--threads 1,2] [--models a,b] [--json OUT]
#
# Prepares, each step cached: the bench_nn program (CMake target in build/, configured with
# P2CWS_BUILD_BENCH=ON), the pinned npm peers (npm ci --ignore-scripts --prefix tools, from
# tools/package-lock.json; onnxruntime-node's install script would fetch GPU providers), the ONNX
# Runtime variants of the converted models (Clip with min/max inputs, tools/bench/ort_variant.py;
# rebuilt when the source file changes) and the input tensors (real frames). Needs the models
# from scripts/setup.sh. Only this benchmark needs the npm peers; ./test.sh does not.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
CACHE=${P2CWS_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/p2cws}
BUILD_DIR=${P2CWS_BUILD_DIR:-$ROOT/build}
PKG=$CACHE/npm/human-models-3.0.4/package/models
MODELS=$ROOT/models/cache
WORK=$CACHE/bench
py=/usr/bin/python3
die() { echo "bench_peers: $*" >&2; exit 1; }

[[ -d $MODELS ]] || die "no converted models in $MODELS: run scripts/setup.sh first"
[[ -d $PKG ]] || die "no model package in $PKG: run scripts/setup.sh first"
command -v node >/dev/null || die "node is missing (scripts/setup.sh installs nodejs)"

# 1. bench_nn
if [[ ! -f $BUILD_DIR/CMakeCache.txt ]]; then die "no build in $BUILD_DIR: run scripts/setup.sh first"; fi
if ! grep -q '^P2CWS_BUILD_BENCH:BOOL=ON' "$BUILD_DIR/CMakeCache.txt"; then
  cmake -S "$ROOT" -B "$BUILD_DIR" -DP2CWS_BUILD_BENCH=ON > /dev/null
fi
cmake --build "$BUILD_DIR" -j"${P2CWS_JOBS:-$(nproc)}" --target bench_nn > /dev/null

# 2. npm peers, pinned by tools/package-lock.json
need_npm=0
for p in onnxruntime-node @tensorflow/tfjs-backend-wasm @tensorflow/tfjs; do
  want=$("$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["dependencies"][sys.argv[2]])' \
         "$ROOT/tools/package.json" "$p")
  have=$(node -p "try { require('$ROOT/tools/node_modules/$p/package.json').version } catch (e) { '' }")
  [[ $have == "$want" ]] || need_npm=1
done
if [[ $need_npm == 1 ]]; then
  echo "bench_peers: npm ci --ignore-scripts --prefix tools" >&2
  npm ci --ignore-scripts --no-audit --no-fund --prefix "$ROOT/tools" > /dev/null ||
    die "npm ci failed (is the npm registry reachable?)"
fi

# 3. ONNX Runtime variants, cached by the source file's and the script's sha256
mkdir -p "$WORK/ort" "$WORK/inputs"
script_sha=$(sha256sum "$ROOT/tools/bench/ort_variant.py" | cut -d' ' -f1)
for src in "$MODELS"/*.onnx; do
  dst=$WORK/ort/$(basename "$src")
  key="$(sha256sum "$src" | cut -d' ' -f1) $script_sha"
  if [[ -f $dst && -f $dst.key && $(<"$dst.key") == "$key" ]]; then continue; fi
  "$py" "$ROOT/tools/bench/ort_variant.py" "$src" "$dst"
  echo "$key" > "$dst.key"
done

# 4. Inputs (vtest.avi frame 200 and the fixture person crop) and the spec
"$BUILD_DIR/bench/bench_nn" --make-inputs "$WORK/inputs"
"$py" "$ROOT/tools/bench/make_spec.py" "$MODELS" "$WORK/ort" "$WORK/inputs" "$PKG" "$WORK/spec.json"

# 5. The run
NODE_PATH=$ROOT/tools/node_modules exec "$py" "$ROOT/tools/bench/bench_peers.py" \
  --spec "$WORK/spec.json" --bench-nn "$BUILD_DIR/bench/bench_nn" "$@"
