#!/usr/bin/env bash
# Set up everything (scripts/setup.sh), then run the whole test suite through CTest.
# Always everything: whatever a developer left in build/'s cache or the environment
# (P2CWS_ONLY_TESTS, P2CWS_BUILD_TARGETS, P2CWS_WITH_TORCH=OFF, P2CWS_SANITIZE) is overridden here.
# P2CWS_REQUIRE_DATA=1 (set by .ci/run) turns a missing ../shared/data file, demo video, model
# or binary into a failure instead of a skip (docs/TESTING.md).
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
P2CWS_BUILD_TARGETS="" bash "$ROOT/scripts/setup.sh" -DP2CWS_BUILD_TESTS=ON -DP2CWS_BUILD_BENCH=OFF \
  -DP2CWS_ONLY_TESTS= -DP2CWS_WITH_TORCH=ON -DP2CWS_SANITIZE=OFF
cd "${P2CWS_BUILD_DIR:-$ROOT/build}"
ctest --output-on-failure -j"${P2CWS_TEST_JOBS:-2}" --timeout 1200
