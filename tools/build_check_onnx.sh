#!/usr/bin/env bash
# Builds tools/check_onnx.cpp with the project's inference backends (src/nn: ONNX reader, NHWC
# lowering, XNNPACK and OpenCV DNN) into OUT. Needs g++, libopencv-dev, libxnnpack-dev and
# libpthreadpool-dev (scripts/setup.sh installs them); no CMake build.
#
#   tools/build_check_onnx.sh OUT
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 OUT" >&2; exit 2; }
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../src" && pwd)
read -ra opencv <<< "$(pkg-config --cflags --libs opencv4)"
g++ -O2 -std=c++17 -I"$src" "$here/check_onnx.cpp" "$src/nn/onnx_graph.cpp" \
  "$src/nn/nhwc_graph.cpp" "$src/nn/model.cpp" -o "$1" "${opencv[@]}" -lXNNPACK -lpthreadpool \
  -lpthread
