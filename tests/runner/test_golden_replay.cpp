// The golden replay (docs/TESTING.md): `p2cws run` on the first 300 frames of vtest.avi with
// sites/vtest.yaml and the scripted OBU car, --no-video, must write frames.jsonl, events.jsonl
// and features.csv byte-identical to the recorded hashes — and `p2cws serve` in offline mode
// over the same file (its `record:` files, written by the same sinks) must write the same bytes.
//
// The hashes change only with a deliberate change of behaviour; regenerate them then (the
// commands are below) and say so in the commit. History:
//   * recorded before the layout / one-runner redesign (same bytes after it);
//   * boxes kept in double end to end (core::BoxTlwhPx; the tracker's filtered boxes were
//     rounded to float32 before the features): every file changed, by precision only — the
//     same 162 events (kinds, levels, conflict ids, times), the same tracks and pedestrians in
//     every frame, P(crossing) within 2e-6.
//   * core::Hypot (IEEE-exact sqrt(a² + b²)) instead of std::hypot, whose glibc version uses FMA
//     where the CPU has it and so differs between x86-64 and aarch64: every file changed in the
//     last digits only — the same 162 events and 300 frames, key for key; the largest change
//     5.7e-14 (a body_deg), 3.6e-15 in events.jsonl, 4.4e-16 in features.csv. The previous
//     hashes were reproduced first with std::hypot put back (the conflict store changes nothing).
//
//   build/p2cws run --input /usr/share/doc/opencv-doc/examples/data/vtest.avi \
//     --site sites/vtest.yaml --vehicle-reports sites/vtest-obu.jsonl --max-frames 300 \
//     --no-video --out /tmp/golden && sha256sum
//     /tmp/golden/{frames.jsonl,events.jsonl,features.csv}
//
// The numbers come from the models' float arithmetic on this project's kernels (docs/MODELS.md:
// ours and XNNPACK's, bit-identical, chosen per CPU): a CPU whose XNNPACK kernels differ (no
// AVX-512 on the CPU these were recorded on, AMD EPYC with AVX2 + FMA) may give other last
// digits: the hashes are of that machine class, the CI's.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"

namespace {

constexpr const char* kFramesSha =
    "90e8d734d554aac3f065cc308258a14e929efcc1d0f7121476e4aca951c1aaec";
constexpr const char* kEventsSha =
    "75d0c6b0faaf5e36ba323fc67b95f95e02f51ba19ad8d3488dc49f8838008993";
constexpr const char* kFeaturesSha =
    "1e6b2ba3fc19bedaddea274a0543eb7014d35732b2983f1385978d37f95c8f40";

std::string Sha256(const std::string& path) {
  const std::string cmd = "sha256sum '" + path + "' 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return "";
  char buf[65] = {};
  const size_t n = fread(buf, 1, 64, p);
  pclose(p);
  return std::string(buf, n);
}

void ExpectGolden(const std::string& dir) {
  EXPECT_EQ(Sha256(dir + "/frames.jsonl"), kFramesSha) << dir << "/frames.jsonl";
  EXPECT_EQ(Sha256(dir + "/events.jsonl"), kEventsSha) << dir << "/events.jsonl";
  EXPECT_EQ(Sha256(dir + "/features.csv"), kFeaturesSha) << dir << "/features.csv";
}

std::string Src(const std::string& rel) { return std::string(P2CWS_SOURCE_DIR) + "/" + rel; }

TEST(GoldenReplay, RunIsByteIdentical) {
  P2CWS_REQUIRE_VIDEO(p2cws::core::DemoVideo());
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string out = ::testing::TempDir() + "/golden-run";
  const auto r = p2cws::testing::RunP2cws("run --input " + p2cws::core::DemoVideo() + " --site " +
                                              Src("sites/vtest.yaml") + " --vehicle-reports " +
                                              Src("sites/vtest-obu.jsonl") +
                                              " --max-frames 300 --no-video --out " + out,
                                          /*with_stderr=*/true);
  ASSERT_EQ(r.status, 0) << r.out;
  ExpectGolden(out);
}

// `serve` on the same file, offline (every frame, in order), with its `record:` files: the
// same runner and sinks as `run`, so the same bytes.
TEST(GoldenReplay, ServeOfflineEqualsRun) {
  P2CWS_REQUIRE_VIDEO(p2cws::core::DemoVideo());
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_BINARY();
  const std::string dir = ::testing::TempDir() + "/golden-serve";
  std::system(("rm -rf '" + dir + "' && mkdir -p '" + dir + "'").c_str());
  const std::string cfg = dir + "/serve.yaml";
  std::ofstream(cfg) << "rsu_id: golden\n"
                     << "source: {uri: " << p2cws::core::DemoVideo() << "}\n"
                     << "site: " << Src("sites/vtest.yaml") << "\n"
                     << "pipeline: {config: " << Src("sites/vtest.yaml") << "}\n"
                     << "vehicle_reports_file: " << Src("sites/vtest-obu.jsonl") << "\n"
                     << "http: {enabled: false}\n"
                     << "runtime: {live: false, max_frames: 300}\n"
                     << "record: {dir: " << dir << "/out}\n";
  const auto r = p2cws::testing::RunP2cws("serve --config " + cfg, /*with_stderr=*/true);
  ASSERT_EQ(r.status, 0) << r.out;
  ExpectGolden(dir + "/out");
}

}  // namespace
