// `p2cws run --site sites/vtest.yaml` on the real demo video with the real models: every
// reported pedestrian track gets F_t values and, once its history covers the intention model's
// context (0.2 s of 30 Hz rows = 3 frames of this 10 fps video), P(crossing); no NaN anywhere;
// features.csv has one row per pedestrian and frame. And the run's bad-input refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "pipeline/pipeline.h"

namespace p2cws::pipeline {
namespace {

const std::string kSrc = P2CWS_SOURCE_DIR;

TEST(SceneRun, VtestPedestriansGetFeaturesAndCrossingProbabilities) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_SHARED(testing::SharedData("pcnc/train"));  // the default model is trained on it
  P2CWS_REQUIRE_MODEL(DefaultIntentModel());
  const std::string out = ::testing::TempDir() + "/scene_run";
  const auto r = testing::RunP2cws("run --site " + kSrc +
                                       "/sites/vtest.yaml --max-frames 60 "
                                       "--no-video --pose-variant lite --out " +
                                       out,
                                   true);
  ASSERT_EQ(r.status, 0) << r.out;
  std::ifstream in(out + "/frames.jsonl");
  std::string line;
  int frames = 0;
  int64_t rows = 0, with_p = 0;
  std::map<int, int> run_length;  // consecutive frames each track has been a pedestrian
  std::set<int> tracks_with_p;
  while (std::getline(in, line)) {
    ++frames;
    // No NaN (nor null standing in for one) in the scene output.
    const auto j = nlohmann::json::parse(line);
    ASSERT_TRUE(j.contains("pedestrians")) << "frame " << frames;
    EXPECT_EQ(j["horizons_s"], nlohmann::json::array({1.5}));
    const std::string peds = j["pedestrians"].dump();
    EXPECT_EQ(peds.find("NaN"), std::string::npos);
    EXPECT_EQ(peds.find("nan"), std::string::npos);
    // The scene stage's pedestrians: every matched confirmed person track that is not static
    // (docs/TRACKING.md, "Static objects"), and the matched tentative ones near a road or
    // crosswalk (docs/WARNINGS.md, "Tentative pedestrians"), marked tentative.
    std::set<int> reported, got, tentative;
    for (const auto& t : j["tracks"]) {
      if (t["class"] != "person" || t["frames_since_update"] != 0 || t["static"].get<bool>())
        continue;
      if (t["state"] == "confirmed") reported.insert(t["id"].get<int>());
      if (t["state"] == "tentative") tentative.insert(t["id"].get<int>());
    }
    for (const auto& p : j["pedestrians"])
      if (p["tentative"].get<bool>()) {
        EXPECT_TRUE(tentative.count(p["track_id"].get<int>())) << "frame " << frames;
        reported.insert(p["track_id"].get<int>());
      }
    std::map<int, int> next_run;
    for (const auto& p : j["pedestrians"]) {
      const int id = p["track_id"].get<int>();
      got.insert(id);
      ++rows;
      for (const auto& [k, v] : p["features"].items()) {
        ASSERT_TRUE(v.is_number()) << k << " in frame " << frames;
        EXPECT_TRUE(std::isfinite(v.get<double>())) << k;
      }
      const int run = (run_length.count(id) ? run_length[id] : 0) + 1;
      next_run[id] = run;
      // Ready exactly when the track covers T - 1 = 6 rows of 1/30 s: from its 3rd frame.
      EXPECT_EQ(p["p_cross"].size(), run >= 3 ? 1u : 0u) << "track " << id << " frame " << frames;
      if (!p["p_cross"].empty()) {
        ++with_p;
        tracks_with_p.insert(id);
        const double pc = p["p_cross"][0].get<double>();
        EXPECT_GE(pc, 0.0);
        EXPECT_LE(pc, 1.0);
      }
      EXPECT_TRUE(p["in_road"].is_boolean());
      ASSERT_TRUE(p["ground_m"].is_array());  // sites/vtest.yaml has a homography
    }
    EXPECT_EQ(got, reported) << "frame " << frames;
    run_length = next_run;
  }
  EXPECT_EQ(frames, 60);
  // vtest's first 6 s: at least 5 people are tracked long enough for an intention.
  EXPECT_GE(tracks_with_p.size(), 5u);
  EXPECT_GT(with_p, 150);
  // features.csv: a row per pedestrian and frame, PCNC columns + crossing + t_us.
  std::ifstream csv(out + "/features.csv");
  std::getline(csv, line);
  EXPECT_EQ(line.rfind(",video,ped_id,frame,pose_0_x", 0), 0u) << line;
  EXPECT_NE(line.find("e_loc,crossing,t_us"), std::string::npos) << line;
  int64_t csv_rows = 0;
  while (std::getline(csv, line)) ++csv_rows;
  EXPECT_EQ(csv_rows, rows);
  const auto summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary["pedestrian_rows"].get<int64_t>(), rows);
  EXPECT_EQ(summary["p_cross_rows"].get<int64_t>(), with_p);
  EXPECT_EQ(summary["feature_mode"], "pcnc");
}

TEST(SceneRun, RefusesAVideoOfAnotherSizeAndBrokenSites) {
  if (!core::FileExists(core::DemoVideo())) GTEST_SKIP() << "demo video missing";
  const std::string dir = ::testing::TempDir();
  // TUD-Campus's site is 640x480, vtest is 768x576.
  auto r = testing::RunP2cws("run --site " + kSrc +
                                 "/tests/fixtures/sites/tud-campus.yaml "
                                 "--max-frames 1 --no-video --out " +
                                 dir + "/x",
                             true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("tud-campus.yaml: image_size_px: the site is drawn for 640x480"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("768x576"), std::string::npos) << r.out;
  std::ofstream(dir + "/bowtie.yaml")
      << "image_size_px: [768, 576]\nroads:\n"
         "  - {id: r, polygon_px: [[0, 0], [100, 100], [100, 0], [0, 90]]}\n";
  r = testing::RunP2cws(
      "run --site " + dir + "/bowtie.yaml --max-frames 1 --no-video --out " + dir + "/x", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("bowtie.yaml:3: roads[0].polygon_px: is self-intersecting"),
            std::string::npos)
      << r.out;
  std::ofstream(dir + "/typo.yaml") << "image_size_px: [768, 576]\nintent:\n  modle: x.p2int\n";
  r = testing::RunP2cws(
      "run --site " + dir + "/typo.yaml --max-frames 1 --no-video --out " + dir + "/x", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("typo.yaml: intent.modle: unknown key"), std::string::npos) << r.out;
  std::ofstream(dir + "/collinear.yaml")
      << "image_size_px: [768, 576]\nground_plane:\n  points:\n    - {px: [0, 0], m: [0, 0]}\n"
         "    - {px: [10, 10], m: [1, 0]}\n    - {px: [20, 20], m: [2, 1]}\n    - {px: [30, 30], "
         "m: [0, 3]}\n";
  r = testing::RunP2cws(
      "run --site " + dir + "/collinear.yaml --max-frames 1 --no-video --out " + dir + "/x", true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("collinear.yaml:4: ground_plane.points: the px points are collinear"),
            std::string::npos)
      << r.out;
}

}  // namespace
}  // namespace p2cws::pipeline
