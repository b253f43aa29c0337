#!/usr/bin/env bash
# The converter and the manifest check refuse bad input with a message naming the model and the
# op / file: an op outside the supported set (blazepose-detector's DepthToSpace), a weight file
# whose sha256 differs from models/manifest, a missing file, a truncated weight shard.
#   converter_errors.sh REPO_ROOT PKG_MODELS_DIR
set -uo pipefail
root=$1
pkg=$2
py=/usr/bin/python3
fail=0
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
if [[ ! -f $pkg/centernet.json ]]; then
  # The policy of tests/common/test_paths.h: fail under P2CWS_REQUIRE_DATA=1, else skip (77).
  echo "model package not found at '$pkg' (scripts/setup.sh installs it)"
  if [[ ${P2CWS_REQUIRE_DATA:-0} == 1 ]]; then exit 1; fi
  echo "skipped; P2CWS_REQUIRE_DATA=1 makes this a failure"; exit 77
fi

expect() {  # expect NAME PATTERN CMD... : CMD must fail and print PATTERN on stderr/stdout
  local name=$1 pattern=$2; shift 2
  local out rc
  out=$("$@" 2>&1); rc=$?
  if [[ $rc -eq 0 ]]; then echo "FAIL $name: exited 0"; fail=1; return; fi
  if ! grep -q -- "$pattern" <<<"$out"; then
    echo "FAIL $name: message lacks '$pattern':"; echo "$out" | head -5; fail=1; return
  fi
  echo "ok   $name: $(grep -m1 -- "$pattern" <<<"$out" | cut -c1-160)"
}

expect "unknown op" "DepthToSpace" \
  "$py" "$root/tools/tfjs2onnx.py" --model-json "$pkg/blazepose-detector.json" --outputs person \
  --out "$tmp/det.onnx"
expect "unknown op names the model" "blazepose-detector" \
  "$py" "$root/tools/tfjs2onnx.py" --model-json "$pkg/blazepose-detector.json" --outputs person \
  --out "$tmp/det.onnx"

# A copy of the package with one byte of centernet.bin changed.
mkdir "$tmp/pkg"
cp "$pkg"/*.json "$tmp/pkg/"
for f in "$pkg"/*.bin; do ln -s "$f" "$tmp/pkg/$(basename "$f")"; done
rm "$tmp/pkg/centernet.bin"
cp "$pkg/centernet.bin" "$tmp/pkg/centernet.bin"
printf '\x00' | dd of="$tmp/pkg/centernet.bin" bs=1 seek=1000 conv=notrunc status=none
expect "wrong checksum" "centernet.bin" bash "$root/tools/convert_models.sh" "$tmp/pkg" "$tmp/out"

rm "$tmp/pkg/centernet.bin"
expect "missing file" "centernet.bin" bash "$root/tools/convert_models.sh" "$tmp/pkg" "$tmp/out"

# The converter on its own (no manifest): a truncated weight shard is named.
head -c 1000 "$pkg/centernet.bin" > "$tmp/pkg/centernet.bin"
expect "truncated weights" "centernet" \
  "$py" "$root/tools/tfjs2onnx.py" --model-json "$tmp/pkg/centernet.json" \
  --outputs tower_0/wh --out "$tmp/c.onnx"

if [[ $fail -ne 0 ]]; then echo "converter_errors: FAILED"; exit 1; fi
echo "converter_errors: all refused with a clear message"
