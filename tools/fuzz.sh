#!/usr/bin/env bash
# Builds the V2X libFuzzer targets with clang-14 (AddressSanitizer + UndefinedBehaviorSanitizer)
# and runs each for a bounded time on the committed seed corpus (tests/v2x/fuzz/corpus/<target>).
# A crash, leak, sanitizer report, timeout or violated property fails the run; the input that
# caused it is copied to tests/v2x/fuzz/regressions/<target>/ so it becomes a regression test
# (test_v2x_fuzz_corpus replays that folder): fix the bug, commit the file.
#
#   tools/fuzz.sh                      # every target, 10 s each
#   tools/fuzz.sh --seconds 300 cam_receiver
#   tools/fuzz.sh --seconds 3          # what CTest runs (test v2x_fuzz_smoke) when clang-14 is there
#
# Options: --seconds N (per target), --build-dir DIR (default build/fuzz), --jobs N (compile).
# Needs Debian clang-14 and libclang-rt-14-dev (the libFuzzer and sanitizer runtimes), and
# libopencv-dev (cv::Point2d in the V2X types) and libssl-dev (libcrypto: v2x/security). Objects
# are rebuilt only when a source changed.
set -euo pipefail

ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
SECS=10
BUILD="$ROOT/build/fuzz"
JOBS=$(nproc)
TARGETS=()
while [ $# -gt 0 ]; do
  case "$1" in
    --seconds) SECS="$2"; shift 2 ;;
    --build-dir) BUILD="$2"; shift 2 ;;
    --jobs) JOBS="$2"; shift 2 ;;
    -h|--help) sed -n '2,17p' "$0"; exit 0 ;;
    -*) echo "fuzz.sh: unknown option $1" >&2; exit 2 ;;
    *) TARGETS+=("$1"); shift ;;
  esac
done
[ ${#TARGETS[@]} -gt 0 ] || TARGETS=(cam_decoder gn_btp cam_receiver denm_cpm certificate secured_data mapem_spatem)

CXX=${P2CWS_FUZZ_CXX:-clang++-14}
command -v "$CXX" >/dev/null || {
  echo "fuzz.sh: $CXX not found (apt-get install clang-14 libclang-rt-14-dev)" >&2; exit 2; }
OPENCV_CFLAGS=$(pkg-config --cflags opencv4)
SAN="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
CXXFLAGS="-std=c++17 -O1 -g $SAN -I$ROOT/src -I$ROOT/tests/v2x $OPENCV_CFLAGS"

mkdir -p "$BUILD/obj"
SOURCES=("$ROOT"/src/v2x/*.cpp "$ROOT"/src/v2x/security/*.cpp "$ROOT/src/core/geo.cpp"
         "$ROOT/src/core/geometry2d.cpp" "$ROOT/tests/v2x/fuzz/fuzz_entries.cpp"
         "$ROOT/tests/v2x/fuzz/fuzz_security_entries.cpp")
# Any header change rebuilds everything (few files; simpler than dependency tracking).
newest_header=$(ls -t "$ROOT"/src/v2x/*.h "$ROOT"/src/v2x/security/*.h "$ROOT"/src/core/*.h \
  "$ROOT"/tests/v2x/fuzz/*.h | head -1)
stale=()
for s in "${SOURCES[@]}"; do
  o="$BUILD/obj/$(basename "${s%.cpp}").o"
  if [ ! -f "$o" ] || [ "$s" -nt "$o" ] || [ "$newest_header" -nt "$o" ]; then stale+=("$s"); fi
done
if [ ${#stale[@]} -gt 0 ]; then
  echo "fuzz.sh: compiling ${#stale[@]} file(s) with $CXX (-fsanitize=fuzzer,address,undefined)"
  printf '%s\n' "${stale[@]}" | xargs -P "$JOBS" -I{} sh -c \
    "$CXX $CXXFLAGS -fsanitize=fuzzer-no-link -c '{}' -o '$BUILD/obj/'\$(basename '{}' .cpp).o"
fi
objs=()
for s in "${SOURCES[@]}"; do objs+=("$BUILD/obj/$(basename "${s%.cpp}").o"); done

status=0
for t in "${TARGETS[@]}"; do
  src="$ROOT/tests/v2x/fuzz/fuzz_$t.cpp"
  [ -f "$src" ] || { echo "fuzz.sh: no target $t" >&2; exit 2; }
  bin="$BUILD/fuzz_$t"
  if [ ! -x "$bin" ] || [ "$src" -nt "$bin" ] || [ -n "$(find "${objs[@]}" -newer "$bin")" ]; then
    $CXX $CXXFLAGS -fsanitize=fuzzer "$src" "${objs[@]}" -lopencv_core -lcrypto -o "$bin"
  fi
  work="$BUILD/work/$t"
  crashes="$BUILD/crashes/$t"
  mkdir -p "$work" "$crashes"
  rm -f "$crashes"/*
  echo "fuzz.sh: $t for ${SECS} s"
  # First corpus folder is written to (new inputs), the committed seeds are only read.
  if ! ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1} \
       UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
       "$bin" -max_total_time="$SECS" -max_len=1500 -timeout=5 -rss_limit_mb=2048 \
         -print_final_stats=1 -artifact_prefix="$crashes/" \
         "$work" "$ROOT/tests/v2x/fuzz/corpus/$t" > "$BUILD/$t.log" 2>&1; then
    status=1
    tail -40 "$BUILD/$t.log" >&2
    mkdir -p "$ROOT/tests/v2x/fuzz/regressions/$t"
    for c in "$crashes"/*; do
      [ -f "$c" ] || continue
      cp "$c" "$ROOT/tests/v2x/fuzz/regressions/$t/"
      echo "fuzz.sh: $t failed; input saved as tests/v2x/fuzz/regressions/$t/$(basename "$c")" >&2
    done
  else
    grep -E "stat::number_of_executed_units|stat::new_units_added" "$BUILD/$t.log" | tr '\n' ' '
    echo
  fi
done
exit $status
