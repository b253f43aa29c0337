// `p2cws detect --image F [--pose] [--json]`: detections (and poses) of one image.
#include <cstdio>
#include <iostream>
#include <opencv2/imgcodecs.hpp>

#include "cli/command.h"
#include "core/error.h"
#include "core/paths.h"
#include "io/json.h"
#include "pipeline/pipeline.h"

namespace p2cws::cli {
namespace {

struct DetectArgs {
  std::string image, config, out_image, variant;
  bool pose = false, json = false;
  float score = -1;
};

void RunDetect(const DetectArgs& a) {
  cv::Mat image;
  if (!core::FileExists(a.image)) throw core::Error("detect: image '" + a.image + "' not found");
  image = cv::imread(a.image, cv::IMREAD_COLOR);
  if (image.empty())
    throw core::Error("detect: '" + a.image + "' is not an image OpenCV can decode");
  pipeline::PipelineConfig cfg = pipeline::LoadPipelineConfig(a.config);
  cfg.schedule.pose = a.pose;
  cfg.tracking = false;
  if (a.score >= 0) cfg.detector.score_threshold = a.score;
  if (!a.variant.empty()) cfg.pose.variant = a.variant;
  auto pipeline = pipeline::Pipeline::Create(cfg);
  core::Frame frame{image, 0, 0};
  const core::FrameResult r = pipeline->Process(frame);

  // Attach each pose to its detection (the pose was estimated from that exact box).
  std::vector<const core::Pose3D*> pose_of(r.detections.size(), nullptr);
  for (const auto& p : r.poses) {
    for (size_t i = 0; i < r.detections.size(); ++i) {
      const auto& b = r.detections[i].box;
      if (b.x == p.person_box.x && b.y == p.person_box.y && b.w == p.person_box.w &&
          b.h == p.person_box.h) {
        pose_of[i] = &p;
      }
    }
  }
  if (a.json) {
    nlohmann::json dets = nlohmann::json::array();
    for (size_t i = 0; i < r.detections.size(); ++i) {
      nlohmann::json d = io::ToJson(r.detections[i]);
      if (a.pose) d["pose"] = pose_of[i] ? io::ToJson(*pose_of[i]) : nlohmann::json(nullptr);
      dets.push_back(d);
    }
    std::cout << nlohmann::json{{"image", a.image},
                                {"width", image.cols},
                                {"height", image.rows},
                                {"detections", dets}}
                     .dump()
              << "\n";
  } else {
    std::printf("%s: %dx%d, %zu detections\n", a.image.c_str(), image.cols, image.rows,
                r.detections.size());
    for (size_t i = 0; i < r.detections.size(); ++i) {
      const auto& d = r.detections[i];
      std::printf("%-8s %.3f  box %.1f,%.1f,%.1f,%.1f\n", core::ObjectClassName(d.cls), d.score,
                  d.box.x, d.box.y, d.box.w, d.box.h);
      if (!a.pose || d.cls != core::ObjectClass::kPerson) continue;
      if (!pose_of[i]) {
        std::printf("         pose: none (box too small or pose flag below threshold)\n");
        continue;
      }
      const auto& p = *pose_of[i];
      std::printf("         pose flag %.3f; landmark  u_px  v_px  visibility  world x,y,z (m)\n",
                  p.pose_score);
      for (int j = 0; j < core::kNumPaperJoints; ++j) {
        const int k = core::kPaperJointToLandmark[j];
        std::printf("         %-15s %6.1f %6.1f  %.2f  %+.3f %+.3f %+.3f\n",
                    core::PoseLandmarkName(k), p.image[k].u_px, p.image[k].v_px,
                    p.image[k].visibility, p.world[k].x_m, p.world[k].y_m, p.world[k].z_m);
      }
    }
  }
}

CommandRegistrar reg("detect", [](CLI::App& app) {
  auto a = std::make_shared<DetectArgs>();
  auto* cmd = app.add_subcommand("detect", "Detect road users (and 3D poses) in one image");
  cmd->add_option("--image", a->image, "Image file")->required();
  cmd->add_flag("--pose", a->pose, "Also estimate each pedestrian's 3D pose (BlazePose)");
  cmd->add_flag("--json", a->json, "Print one JSON object instead of a table");
  cmd->add_option("--config", a->config, "Run config YAML (detector:, pose: sections)");
  cmd->add_option("--score", a->score, "Detector score threshold, overrides the config [0,1]");
  cmd->add_option("--pose-variant", a->variant, "lite | full | heavy");
  cmd->callback([a] { RunDetect(*a); });
});

}  // namespace
}  // namespace p2cws::cli
