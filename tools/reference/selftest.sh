#!/usr/bin/env bash
# Converter self-test on a synthetic TF.js model (tools/reference/make_synthetic.py) covering the
# paths the shipped models do not: runs it in TF.js, converts it, checks it through OpenCV DNN
# (or the XNNPACK backend). Everything goes to a temporary folder; nothing in the repository
# changes. $P2CWS_CHECK_ONNX: a check_onnx already built by tools/build_check_onnx.sh.
#
#   tools/reference/selftest.sh [--backend opencv|xnnpack] [--debug-break pad|resize|transpose|reshape]
#   (the --debug-break modes must FAIL)
set -euo pipefail
backend=opencv
if [[ ${1:-} == --backend ]]; then backend=${2:?--backend needs a value}; shift 2; fi
extra=("$@")
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
tools=$(cd "$here/.." && pwd)
py=/usr/bin/python3
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
seed=2463534242

outputs=$("$py" "$here/make_synthetic.py" "$tmp")
plan='{"inputs": [{"name": "random", "kind": "xorshift32", "seed": '$seed'}], "models": [
  {"name": "synthetic", "json": "synthetic.json", "height": 12, "width": 10,
   "scale": 0.00392156862745098, "outputs": ['
sep=
for o in ${outputs//,/ }; do
  plan+="$sep{\"tf_node\": \"$o\", \"store\": [{\"kind\": \"full\", \"file_suffix\": \"$o\"}]}"
  sep=,
done
plan+=']}]}'
echo "$plan" > "$tmp/plan.json"
mkdir "$tmp/fixtures"
node "$here/run_tfjs.js" --models-dir "$tmp" --plan "$tmp/plan.json" --fixtures "$tmp/fixtures" \
  2>&1 | grep -v -e '^=*$' -e 'tfjs-node' -e 'Hi, looks like' || true
"$py" "$tools/tfjs2onnx.py" --model-json "$tmp/synthetic.json" --outputs "$outputs" \
  --out "$tmp/synthetic.onnx" "${extra[@]}"
check=${P2CWS_CHECK_ONNX:-}
if [[ -z $check ]]; then
  check=$tmp/check_onnx
  "$tools/build_check_onnx.sh" "$check"
fi
"$check" --backend "$backend" --model synthetic --onnx "$tmp/synthetic.onnx" --fixtures "$tmp/fixtures" \
  --size 10 12 --scale 0.00392156862745098 --seed $seed --outputs "$outputs"
