// The `p2cws` executable as a user runs it: detect --json, run on the demo video, and the
// errors a user sees for bad input (exit status 2 and a message naming the file).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/types.h"

namespace p2cws {
namespace {

// Merges stderr: the error-message tests read it.
testing::CliResult P2cws(const std::string& args) { return testing::RunP2cws(args, true); }

std::string TempDir(const std::string& name) {
  const auto d = std::filesystem::temp_directory_path() / ("p2cws_cli_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d.string();
}

// A flat grey 64x48 image (binary PPM, which OpenCV reads).
std::string GreyImage(const std::string& dir) {
  std::string image = dir + "/grey.ppm";
  std::ofstream ppm(image, std::ios::binary);
  ppm << "P6\n64 48\n255\n" << std::string(64 * 48 * 3, static_cast<char>(128));
  return image;
}

TEST(DetectCli, JsonFindsThePedestriansWithPoses) {
  P2CWS_REQUIRE_BINARY();
  const std::string image = testing::SharedData("cctv/pose_example.png");
  P2CWS_REQUIRE_SHARED(image);
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const testing::CliResult r = testing::RunP2cws("detect --image " + image + " --pose --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  int persons = 0, with_pose = 0;
  for (const auto& d : j.at("detections")) {
    ASSERT_EQ(d.at("box").size(), 4u);
    if (d.at("class") == "person") {
      ++persons;
      if (!d.at("pose").is_null()) {
        ++with_pose;
        EXPECT_EQ(d["pose"]["landmarks"].size(), 33u);
        EXPECT_EQ(d["pose"]["paper_joints_world_m"].size(), 14u);
      }
    }
  }
  EXPECT_GE(persons, 4);
  EXPECT_GE(with_pose, 2);  // the two pedestrians in full view; the other two lack their heads
}

TEST(RunCli, WritesVideoJsonlAndSummaryOnTheDemoVideo) {
  P2CWS_REQUIRE_BINARY();
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  const std::string out = TempDir("run");
  const testing::CliResult r = P2cws("run --max-frames 12 --pose-variant lite --out " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("FPS"), std::string::npos);
  std::ifstream jl(out + "/frames.jsonl");
  std::string line;
  int lines = 0, tracked = 0;
  while (std::getline(jl, line)) {
    const auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j.at("frame"), lines);
    tracked += !j.at("tracks").empty();
    ++lines;
  }
  EXPECT_EQ(lines, 12);
  EXPECT_GE(tracked, 11);
  const auto summary = nlohmann::json::parse(std::ifstream(out + "/summary.json"));
  EXPECT_EQ(summary.at("frames"), 12);
  EXPECT_GT(summary.at("stages").at("detect").at("ms_per_call").get<double>(), 0);
  // Per-frame percentiles: every frame's Process() time contains its detect time, so each order
  // statistic of the first bounds the second's (fails if a stage's cumulative total were used);
  // with 12 frames the nearest-rank p99 is the maximum, and a maximum is not below the mean.
  const auto& det = summary.at("stages").at("detect");
  const auto& proc = summary.at("process_ms");
  EXPECT_LE(det.at("ms_per_frame_p50").get<double>(), det.at("ms_per_frame_p99").get<double>());
  EXPECT_GE(det.at("ms_per_frame_p99").get<double>(), det.at("ms_per_frame").get<double>());
  EXPECT_GE(proc.at("p50").get<double>(), det.at("ms_per_frame_p50").get<double>());
  EXPECT_GE(proc.at("p99").get<double>(), det.at("ms_per_frame_p99").get<double>());
  EXPECT_EQ(proc.at("p99").get<double>(), proc.at("max").get<double>());
  EXPECT_LE(proc.at("p50").get<double>() * 12, summary.at("wall_s").get<double>() * 1000 * 2);
  EXPECT_NEAR(summary.at("pedestrians_per_s").get<double>(),
              summary.at("pedestrian_rows").get<double>() / summary.at("wall_s").get<double>(),
              1e-9);
  EXPECT_GT(summary.at("peak_rss_mb").get<double>(), 50);  // the models are loaded
  EXPECT_LT(summary.at("peak_rss_mb").get<double>(), 8192);
  const std::string video = summary.at("outputs").at("video");
  EXPECT_GT(std::filesystem::file_size(video), 10000u);
  // Every frame reached the annotated video (drawn and encoded on the writer thread).
  EXPECT_EQ(summary.at("video_frames_written"), 12);
  EXPECT_EQ(summary.at("video_frames_failed"), 0);
  cv::VideoCapture cap(video);
  int decoded = 0;
  for (cv::Mat f; cap.read(f);) ++decoded;
  EXPECT_EQ(decoded, 12);
}

TEST(BadInput, MissingVideoIsAClearError) {
  P2CWS_REQUIRE_BINARY();
  const testing::CliResult r =
      P2cws("run --input /nonexistent/clip.mp4 --out " + TempDir("missing"));
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("/nonexistent/clip.mp4"), std::string::npos) << r.out;
}

TEST(BadInput, UnreadableVideoIsAClearError) {
  P2CWS_REQUIRE_BINARY();
  const std::string dir = TempDir("garbage");
  const std::string path = dir + "/garbage.avi";
  std::ofstream(path) << std::string(4096, 'x');
  const testing::CliResult r = P2cws("run --input " + path + " --out " + dir + "/out");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("garbage.avi"), std::string::npos) << r.out;
}

TEST(BadInput, CorruptModelFileIsAClearError) {
  P2CWS_REQUIRE_BINARY();
  const std::string dir = TempDir("model");
  std::ofstream(dir + "/centernet.onnx") << "not a model";
  const std::string cfg = dir + "/cfg.yaml";
  std::ofstream(cfg) << "detector: {model: " << dir << "/centernet.onnx}\n";
  const std::string image = GreyImage(dir);
  const testing::CliResult r = P2cws("detect --image " + image + " --config " + cfg);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find(dir + "/centernet.onnx"), std::string::npos) << r.out;
}

// The exit-code contract (docs/TESTING.md): 0 ok, 2 for every user error — a bad option value
// included — with a message naming the option, file, key or line.
TEST(BadInput, ExitCodeContract) {
  P2CWS_REQUIRE_BINARY();
  const std::string dir = TempDir("exit");
  testing::CliResult r = P2cws("run --max-frames abc --out " + dir);
  EXPECT_EQ(r.status, 2) << r.out;  // CLI11 alone: 105+
  EXPECT_NE(r.out.find("--max-frames"), std::string::npos) << r.out;
  r = P2cws("run --max-frames -5 --out " + dir);  // once "no limit"
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--max-frames"), std::string::npos) << r.out;
  r = P2cws("serve --config " + dir + "/none.yaml --run-for -1");
  EXPECT_EQ(r.status, 2) << r.out;
  r = P2cws("--help");
  EXPECT_EQ(r.status, 0) << r.out;
  // A map key that is a list: named with its line, not "bad conversion" and exit 3.
  std::ofstream(dir + "/key.yaml") << "image_size_px: [768, 576]\n? [a, b]\n: 1\n";
  r = P2cws("site check --site " + dir + "/key.yaml");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("key.yaml: line 2: a key must be a plain name"), std::string::npos) << r.out;
  std::ofstream(dir + "/key-serve.yaml") << "rsu_id: x\nsource: {uri: demo, {a: 1}: 2}\n";
  r = P2cws("serve --config " + dir + "/key-serve.yaml");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("key-serve.yaml: source: line 2: a key must be a plain name"),
            std::string::npos)
      << r.out;
  // Deep nesting: yaml-cpp's guard, said as such.
  std::ofstream(dir + "/deep.yaml")
      << "a: " << std::string(3000, '[') << std::string(3000, ']') << "\n";
  r = P2cws("site check --site " + dir + "/deep.yaml");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("deep.yaml': nested deeper than"), std::string::npos) << r.out;
}

TEST(BadInput, ImageWithoutPeopleGivesAnEmptyResult) {
  P2CWS_REQUIRE_BINARY();
  P2CWS_REQUIRE_MODEL(testing::Model("centernet.onnx"));
  P2CWS_REQUIRE_MODEL(testing::Model("blazepose-full.onnx"));
  const std::string dir = TempDir("empty");
  const std::string image = GreyImage(dir);
  const testing::CliResult r = testing::RunP2cws("detect --image " + image + " --json --pose");
  ASSERT_EQ(r.status, 0) << r.out;
  EXPECT_TRUE(nlohmann::json::parse(r.out).at("detections").empty()) << r.out;
  const testing::CliResult bad = P2cws("detect --image " + dir + "/nothing.png");
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.out.find("nothing.png"), std::string::npos);
}

}  // namespace
}  // namespace p2cws
