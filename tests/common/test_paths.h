// Helpers for tests: where models, shared data, the demo video and the built `p2cws` are, and
// the one policy for a test whose input is absent.
//
// Policy (docs/TESTING.md): a test that needs something outside the repository — a file from
// ../shared/data, the demo video (Debian opencv-doc), a converted model (scripts/setup.sh) or the
// built `p2cws` binary (env P2CWS_BIN, set by CTest) — asks for it with one of the
// P2CWS_REQUIRE_* macros below. When it is absent:
//   * with the environment variable P2CWS_REQUIRE_DATA=1 (set by .ci/run) the test FAILS, so CI
//     can never be green with the tests that matter skipped;
//   * otherwise it is SKIPPED with a message naming what is missing and how to get it.
// The macros return from the test body (or SetUp()), like ASSERT_*.
//
// Example:
//   TEST(Detect, OnTheDemoVideo) {
//     P2CWS_REQUIRE_VIDEO(core::DemoVideo());
//     P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
//     P2CWS_REQUIRE_BINARY();  // before testing::RunP2cws(...)
//     ...
//   }
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <string>

#include "core/paths.h"

namespace p2cws::testing {

inline std::string SharedData(const std::string& rel) { return core::DataDir() + "/" + rel; }
inline std::string Model(const std::string& file) { return core::ModelDir() + "/" + file; }

// True when P2CWS_REQUIRE_DATA=1: a missing input is a failure, not a skip.
inline bool DataRequired() {
  const char* v = std::getenv("P2CWS_REQUIRE_DATA");
  return v != nullptr && std::strcmp(v, "1") == 0;
}

// The p2cws binary CTest passes in P2CWS_BIN, or "" when unset.
inline std::string BinaryPath() {
  const char* v = std::getenv("P2CWS_BIN");
  return v != nullptr ? std::string(v) : std::string();
}

// A file name in the temporary directory that no other test process uses: CTest runs each
// TEST as its own process, two at a time (-j2), so two tests of one file writing
// TempDir()/"bad.yaml" race (a CI run read one test's file while another rewrote it).
inline std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/p2cws-" + std::to_string(getpid()) + "-" + name;
}

}  // namespace p2cws::testing

// Implementation of the policy: `missing` is a bool expression, `what` and `hint` strings.
#define P2CWS_REQUIRE_OR_SKIP_(missing, what, hint)                                      \
  do {                                                                                   \
    if (missing) {                                                                       \
      if (p2cws::testing::DataRequired()) {                                              \
        GTEST_FAIL() << (what) << " (required: P2CWS_REQUIRE_DATA=1; " << (hint) << ")"; \
      } else {                                                                           \
        GTEST_SKIP() << (what) << " (skipped; " << (hint)                                \
                     << "; P2CWS_REQUIRE_DATA=1 makes this a failure)";                  \
      }                                                                                  \
    }                                                                                    \
  } while (0)

// A file or folder from ../shared/data (third-party data, never committed; P2CWS_DATA_DIR).
#define P2CWS_REQUIRE_SHARED(path)                                                   \
  P2CWS_REQUIRE_OR_SKIP_(!p2cws::core::FileExists(path),                             \
                         "shared evaluation data not present: " + std::string(path), \
                         "put ../shared/data beside the repository or set P2CWS_DATA_DIR")

// The demo video (Debian opencv-doc, installed by scripts/setup.sh; P2CWS_DEMO_VIDEO).
#define P2CWS_REQUIRE_VIDEO(path)                                        \
  P2CWS_REQUIRE_OR_SKIP_(!p2cws::core::FileExists(path),                 \
                         "demo video not present: " + std::string(path), \
                         "scripts/setup.sh installs opencv-doc, or set P2CWS_DEMO_VIDEO")

// A converted model (scripts/setup.sh, which ./test.sh runs, converts them; P2CWS_MODEL_DIR).
#define P2CWS_REQUIRE_MODEL(path)                                   \
  P2CWS_REQUIRE_OR_SKIP_(!p2cws::core::FileExists(path),            \
                         "model not present: " + std::string(path), \
                         "run scripts/setup.sh (./test.sh does)")

// The built `p2cws` binary, whose path CTest passes in P2CWS_BIN.
#define P2CWS_REQUIRE_BINARY()                                                     \
  P2CWS_REQUIRE_OR_SKIP_(                                                          \
      p2cws::testing::BinaryPath().empty() ||                                      \
          !p2cws::core::FileExists(p2cws::testing::BinaryPath()),                  \
      "p2cws binary not found (P2CWS_BIN='" + p2cws::testing::BinaryPath() + "')", \
      "run the test through ctest after building the p2cws target")
