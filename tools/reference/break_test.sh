#!/usr/bin/env bash
# Shows that the numerical check can fail: converts every model with each test-only
# `tfjs2onnx.py --debug-break MODE` (pad, resize, transpose) and runs tools/check_models.sh on
# both backends (opencv, xnnpack), which must report FAIL for every model that uses the broken
# feature; then the same for the synthetic self-test model (selftest.sh), including the reshape
# mode.
#
#   tools/reference/break_test.sh PKG_MODELS_DIR
set -euo pipefail
[[ $# -eq 1 ]] || { echo "usage: $0 PKG_MODELS_DIR" >&2; exit 2; }
pkg=$1
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tools=$(cd "$here/.." && pwd)
manifest=(/usr/bin/python3 "$tools/manifest.py")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ -z ${P2CWS_CHECK_ONNX:-} ]]; then
  "$tools/build_check_onnx.sh" "$tmp/check_onnx"
  export P2CWS_CHECK_ONNX=$tmp/check_onnx
fi

for mode in pad resize transpose; do
  mkdir -p "$tmp/$mode"
  while read -r name; do
    mapfile -t args < <("${manifest[@]}" convert-args "$name")
    /usr/bin/python3 "$tools/tfjs2onnx.py" --model-json "$pkg/${args[0]}" --input-name "${args[1]}" \
      --outputs "${args[2]}" --out "$tmp/$mode/$name.onnx" --debug-break "$mode" > /dev/null
  done < <(/usr/bin/python3 -c 'import json, sys; print("\n".join(json.load(open(sys.argv[1]))["models"]))' \
             "$here/fixtures.json")
  for backend in opencv xnnpack; do
    echo "== --debug-break $mode, backend $backend"
    "$tools/check_models.sh" --backend "$backend" "$tmp/$mode" |
      grep -E "^(FAIL|[a-z0-9-]+: (PASS|FAIL))" || true
  done
done

# The synthetic model covers what the shipped models lack (4-D Reshape with H, W > 1, ...).
for backend in opencv xnnpack; do
  for mode in pad resize transpose reshape; do
    echo "== synthetic, --debug-break $mode, backend $backend"
    "$here/selftest.sh" --backend "$backend" --debug-break "$mode" | grep -E "^(FAIL|synthetic: )" || true
  done
done
