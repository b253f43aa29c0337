#!/usr/bin/env bash
# Checks converted ONNX models against the TF.js reference fixtures through OpenCV DNN or the
# XNNPACK backend.
#
#   tools/check_models.sh [--backend opencv|xnnpack] ONNX_DIR [MODEL...]
#
# Builds tools/check_onnx.cpp (tools/build_check_onnx.sh; or uses $P2CWS_CHECK_ONNX when set to a
# built one) into a temporary folder, then runs it for each named model (default: every
# model with reference fixtures, tools/reference/fixtures.json: the reduced-input CenterNets have
# none) on ONNX_DIR/<name>.onnx and the fixtures in tests/fixtures/models/.
# Exit 1 if any output of any model is outside the tolerance.
set -euo pipefail

backend=opencv
if [[ ${1:-} == --backend ]]; then backend=${2:?--backend needs a value}; shift 2; fi
[[ $# -ge 1 ]] || { echo "usage: $0 [--backend opencv|xnnpack] ONNX_DIR [MODEL...]" >&2; exit 2; }
dir=$1
shift
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)
manifest=(/usr/bin/python3 "$here/manifest.py" --manifest "$root/models/manifest")
spec=$here/reference/fixtures.json

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
check=${P2CWS_CHECK_ONNX:-}
if [[ -z $check ]]; then
  check=$tmp/check_onnx
  "$here/build_check_onnx.sh" "$check"
fi

if [[ $# -gt 0 ]]; then
  models=("$@")
else
  mapfile -t models < <(/usr/bin/python3 -c \
    'import json, sys; print("\n".join(json.load(open(sys.argv[1]))["models"]))' "$spec")
fi
status=0
for name in "${models[@]}"; do
  mapfile -t args < <("${manifest[@]}" check-args "$name" "$spec")
  "$check" "${args[@]}" --onnx "$dir/$name.onnx" --fixtures "$root/tests/fixtures/models" \
    --backend "$backend" || status=1
done
exit $status
