#!/usr/bin/env bash
# ASan + UBSan pass over the unit tests: builds build-asan/ (-DP2CWS_SANITIZE=ON, no LibTorch,
# ccache shared with the Release build) and runs every test there through CTest.
#
# Which tests: all of them, automatically (a new tests/<stage>/ folder joins without an edit).
# The build points the model folder, the demo video and the model package at paths that do
# not exist and runs with P2CWS_REQUIRE_DATA unset, so every test that declares a model, the
# video or the package (P2CWS_REQUIRE_MODEL / _VIDEO, tests/common/test_paths.h) skips by the
# one policy: the model-heavy tests run once, in ./test.sh's Release build, not again under
# ASan. Everything else runs here: the maths, parsers, tracker, CLI error paths, and the
# ../shared/data golden tests (TUD-Campus, PCNC), which exercise the parsers on real files.
# The intent stage needs LibTorch and is not built here (its windowing/metrics run in ./test.sh).
#
# Environment: P2CWS_ASAN_BUILD_DIR (default build-asan), P2CWS_JOBS (default nproc),
#              P2CWS_TEST_JOBS (default 2).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=${P2CWS_ASAN_BUILD_DIR:-$ROOT/build-asan}
JOBS=${P2CWS_JOBS:-$(nproc)}
ABSENT=$BUILD/absent  # never created: what the model/video/package paths point at

printf '\n\033[1m== %s\033[0m\n' "ASan + UBSan build in $BUILD"
mkdir -p "$BUILD"
start=$(date +%s)
cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Debug -DP2CWS_SANITIZE=ON -DP2CWS_WITH_TORCH=OFF \
  -DP2CWS_BUILD_TESTS=ON -DP2CWS_BUILD_BENCH=OFF -DP2CWS_ONLY_TESTS= \
  -DP2CWS_MODEL_DIR="$ABSENT/models" -DP2CWS_DEMO_VIDEO="$ABSENT/vtest.avi" \
  -DP2CWS_MODEL_PKG_DIR="$ABSENT/package/models" > "$BUILD/configure.log" 2>&1 ||
  { cat "$BUILD/configure.log"; echo "sanitize: CMake configure failed" >&2; exit 1; }
cmake --build "$BUILD" -j"$JOBS"
built=$(date +%s)

printf '\n\033[1m== %s\033[0m\n' "ASan + UBSan tests"
cd "$BUILD"
# detect_leaks: LeakSanitizer too. halt_on_error / -fno-sanitize-recover: the first finding
# fails the test. The environment's own model/video/data overrides are dropped so the paths
# above hold; P2CWS_DATA_DIR (../shared/data) is kept.
# OpenCV's gPhoto2 and GStreamer video back-ends are switched off here: given a file it cannot
# decode, VideoCapture tries them, and libgphoto2/libusb (~20 KB) and GStreamer's glib (16 KB,
# not every run) leak (found by this run: BadInput.UnreadableVideoIsAClearError). Not project
# code; files are then read by the FFmpeg back-end.
env -u P2CWS_REQUIRE_DATA -u P2CWS_MODEL_DIR -u P2CWS_DEMO_VIDEO \
  OPENCV_VIDEOIO_PRIORITY_GPHOTO2=0 OPENCV_VIDEOIO_PRIORITY_GSTREAMER=0 \
  ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --output-on-failure -j"${P2CWS_TEST_JOBS:-2}" --timeout 600
echo "sanitize: build $((built - start)) s, tests $(($(date +%s) - built)) s"
