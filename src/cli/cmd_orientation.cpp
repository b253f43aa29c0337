// `p2cws orientation --image F [--box x,y,w,h] [--json]`: body and head orientation of each
// pedestrian in one image (or of the given box), in the paper's angle convention (0 = facing
// image-left, 90 = away from the camera, 180 = image-right, 270 = towards the camera; see
// docs/ORIENTATION.md), with the 3D vectors of eqs. (3)-(4) in BlazePose's world frame.
//
// F is an image file or `<video>#<frame>` (e.g. vtest.avi#120, the bundled demo video by name).
// Without --box the detector finds the people first. Exit status: 0 with at least one
// orientation, 1 when the image has no person (or no pose), 2 on bad input (box outside the
// image, unreadable file).
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "orientation/orientation.h"
#include "eval/orientation_dataset.h"
#include "eval/orientation_eval.h"
#include "cli/command.h"
#include "core/error.h"
#include "detect/detector.h"
#include "pose/pose_estimator.h"
#include "pipeline/pipeline.h"

namespace p2cws::cli {
namespace {

struct OrientationArgs {
  std::string image, box, config, variant, calibration, camera, out_image;
  float score = -1, min_pose_score = -1;
  bool json = false;
};

core::BoxTlwhPx ParseBox(const std::string& text) {
  float v[4];
  char tail = 0;
  if (std::sscanf(text.c_str(), "%f,%f,%f,%f%c", &v[0], &v[1], &v[2], &v[3], &tail) != 4) {
    throw core::Error("--box '" + text + "': expected x,y,w,h in pixels");
  }
  const core::BoxTlwhPx b{v[0], v[1], v[2], v[3]};
  if (!b.Valid()) throw core::Error("--box '" + text + "': w and h must be positive");
  return b;
}

nlohmann::json Vec(const cv::Point3d& p) { return {p.x, p.y, p.z}; }

struct PersonResult {
  core::BoxTlwhPx box;
  float detection_score = -1;  // -1: box given by the user
  std::optional<core::Pose3D> pose;
  std::optional<orientation::OrientationLine> body, head;
  std::optional<double> body_deg, head_deg, body_calibrated_deg;
};

nlohmann::json ToJson(const PersonResult& r) {
  nlohmann::json j;
  j["box"] = {r.box.x, r.box.y, r.box.w, r.box.h};
  if (r.detection_score >= 0) j["detection_score"] = r.detection_score;
  j["pose_score"] = r.pose ? nlohmann::json(r.pose->pose_score) : nlohmann::json(nullptr);
  auto line = [](const std::optional<orientation::OrientationLine>& l,
                 const std::optional<double>& deg) {
    if (!l || !deg) return nlohmann::json(nullptr);
    return nlohmann::json{{"angle_deg", *deg},
                          {"facing", orientation::FacingName(*deg)},
                          {"direction_world", Vec(l->direction_world)},
                          {"origin_world_m", Vec(l->origin_world_m)}};
  };
  j["body"] = line(r.body, r.body_deg);
  if (r.body_calibrated_deg && !j["body"].is_null()) {
    j["body"]["calibrated_angle_deg"] = *r.body_calibrated_deg;
  }
  j["head"] = line(r.head, r.head_deg);
  return j;
}

void DrawResult(cv::Mat& img, const PersonResult& r, int index) {
  const cv::Scalar color = r.body_deg ? cv::Scalar(40, 200, 40) : cv::Scalar(60, 60, 220);
  const cv::Rect rect(cv::Point(static_cast<int>(r.box.x), static_cast<int>(r.box.y)),
                      cv::Size(static_cast<int>(r.box.w), static_cast<int>(r.box.h)));
  cv::rectangle(img, rect, color, 1);
  std::string label = "#" + std::to_string(index);
  if (r.body_deg) {
    // A top-view compass above the head: left = 0, up = away (90), right = 180, down = 270.
    const double a = *r.body_deg * M_PI / 180;
    const int radius = std::max(8, static_cast<int>(r.box.w * 0.45));
    const cv::Point c(static_cast<int>(r.box.CenterX()), static_cast<int>(r.box.y) - radius - 4);
    cv::circle(img, c, radius, cv::Scalar(200, 200, 200), 1, cv::LINE_AA);
    cv::arrowedLine(img, c,
                    c + cv::Point(static_cast<int>(-std::cos(a) * radius),
                                  static_cast<int>(-std::sin(a) * radius)),
                    color, 2, cv::LINE_AA, 0, 0.35);
    char buf[32];
    std::snprintf(buf, sizeof buf, " %.0f", *r.body_deg);
    label += buf;
  }
  cv::putText(img, label, cv::Point(rect.x, rect.y + rect.height + 12), cv::FONT_HERSHEY_SIMPLEX,
              0.4, color, 1, cv::LINE_AA);
}

void RunOrientation(const OrientationArgs& a) {
  if (a.json) {  // stdout carries exactly one JSON object: send the log to stderr
    auto logger = spdlog::stderr_color_mt("p2cws-stderr");
    logger->set_level(spdlog::get_level());
    spdlog::set_default_logger(logger);
  }
  const eval::ImageRef ref = eval::ParseImageRef(a.image, "");
  const cv::Mat image = eval::LoadImageRef(ref);
  pipeline::PipelineConfig cfg = pipeline::LoadPipelineConfig(a.config);
  if (!a.variant.empty()) cfg.pose.variant = a.variant;
  if (a.min_pose_score >= 0) cfg.pose.min_pose_score = a.min_pose_score;
  if (a.score >= 0) cfg.detector.score_threshold = a.score;

  std::optional<eval::CalibrationSet> calibration;
  if (!a.calibration.empty()) calibration = eval::LoadCalibration(a.calibration);
  const std::string camera = !a.camera.empty()
                                 ? a.camera
                                 : (ref.frame >= 0 ? ref.path.substr(ref.path.find_last_of('/') + 1)
                                                   : std::string("default"));

  std::vector<PersonResult> people;
  if (!a.box.empty()) {
    PersonResult r;
    r.box = ParseBox(a.box);
    if (core::ClipBox(r.box, image.cols, image.rows).Area() <= 0) {
      throw core::Error("--box " + a.box + " lies outside the " + std::to_string(image.cols) + "x" +
                        std::to_string(image.rows) + " image '" + a.image + "'");
    }
    people.push_back(r);
  } else {
    auto detector = detect::Detector::Create(cfg.detector);
    for (const auto& d : detector->Detect(image)) {
      if (d.cls != core::ObjectClass::kPerson) continue;
      PersonResult r;
      r.box = d.box;
      r.detection_score = d.score;
      people.push_back(r);
    }
  }
  auto pose = pose::PoseEstimator::Create(cfg.pose);
  int with_orientation = 0;
  for (auto& r : people) {
    r.pose = pose->Estimate(image, r.box);
    if (!r.pose) continue;
    const orientation::PoseOrientation o = orientation::OrientationOf(*r.pose);
    r.body = o.body;
    r.head = o.head;
    r.body_deg = o.body_deg;
    r.head_deg = o.head_deg;
    if (r.body && calibration) {
      r.body_calibrated_deg =
          eval::CalibratedAngleDeg(r.body->direction_world, calibration->For(camera));
    }
    if (r.body_deg) ++with_orientation;
  }

  if (people.empty()) {
    spdlog::warn("orientation: no person detected in '{}'", a.image);
  } else if (with_orientation == 0) {
    spdlog::warn(
        "orientation: no pose for any of the {} person box(es) in '{}' (pose flag "
        "below {:.2f}?)",
        people.size(), a.image, cfg.pose.min_pose_score);
  }
  if (with_orientation == 0) ExitCode() = 1;

  if (!a.out_image.empty()) {
    cv::Mat canvas = image.clone();
    for (size_t i = 0; i < people.size(); ++i) DrawResult(canvas, people[i], static_cast<int>(i));
    if (!cv::imwrite(a.out_image, canvas)) {
      throw core::Error("orientation: cannot write '" + a.out_image + "'");
    }
  }

  if (a.json) {
    nlohmann::json arr = nlohmann::json::array();
    for (const auto& r : people) arr.push_back(ToJson(r));
    nlohmann::json out{{"image", a.image},
                       {"width", image.cols},
                       {"height", image.rows},
                       {"convention",
                        "paper Sec. VI-A: 0 image-left, 90 away, 180 image-right, 270 towards "
                        "the camera; vectors in BlazePose world (x right, y down, z away), m"},
                       {"pose_variant", cfg.pose.variant},
                       {"people", arr}};
    if (calibration) out["calibration"] = a.calibration;
    if (people.empty()) out["message"] = "no person detected";
    std::cout << out.dump() << "\n";
    return;
  }
  std::printf("%s: %dx%d, %zu person box(es), BlazePose %s\n", a.image.c_str(), image.cols,
              image.rows, people.size(), cfg.pose.variant.c_str());
  if (people.empty()) std::printf("no person detected\n");
  for (size_t i = 0; i < people.size(); ++i) {
    const auto& r = people[i];
    std::printf("#%zu box %.0f,%.0f,%.0f,%.0f", i, r.box.x, r.box.y, r.box.w, r.box.h);
    if (!r.pose) {
      std::printf("  no pose (pose flag below %.2f)\n", cfg.pose.min_pose_score);
      continue;
    }
    std::printf("  pose %.2f\n", r.pose->pose_score);
    auto print = [](const char* what, const std::optional<orientation::OrientationLine>& l,
                    const std::optional<double>& deg) {
      if (!l || !deg) {
        std::printf("   %s: degenerate landmarks\n", what);
        return;
      }
      std::printf("   %s %6.1f deg (%s)  direction %+.3f %+.3f %+.3f  at %+.3f %+.3f %+.3f m\n",
                  what, *deg, orientation::FacingName(*deg), l->direction_world.x,
                  l->direction_world.y, l->direction_world.z, l->origin_world_m.x,
                  l->origin_world_m.y, l->origin_world_m.z);
    };
    print("body", r.body, r.body_deg);
    if (r.body_calibrated_deg)
      std::printf("   body calibrated %6.1f deg\n", *r.body_calibrated_deg);
    print("head", r.head, r.head_deg);
  }
}

CommandRegistrar reg("orientation", [](CLI::App& app) {
  auto a = std::make_shared<OrientationArgs>();
  auto* cmd = app.add_subcommand(
      "orientation",
      "Body and head orientation (paper eqs. 3-4, degrees in the paper's convention) of each "
      "pedestrian in an image");
  cmd->add_option("--image", a->image, "Image file, or <video>#<frame> (e.g. vtest.avi#120)")
      ->required();
  cmd->add_option("--box", a->box, "Only this person box, x,y,w,h pixels (no detector)");
  cmd->add_flag("--json", a->json, "Print one JSON object");
  cmd->add_option("--config", a->config, "Run config YAML (detector:, pose: sections)");
  cmd->add_option("--pose-variant", a->variant, "lite | full | heavy");
  cmd->add_option("--min-pose-score", a->min_pose_score, "Pose flag threshold [0,1]");
  cmd->add_option("--score", a->score, "Detector score threshold [0,1]");
  cmd->add_option("--calibration", a->calibration,
                  "Calibration JSON from `eval orientation --save-calibration`; adds the "
                  "calibrated body angle");
  cmd->add_option("--camera", a->camera,
                  "Camera name for a per-camera calibration (default: the video's file name)");
  cmd->add_option("--out-image", a->out_image, "Write the image with boxes and facing arrows");
  cmd->callback([a] { RunOrientation(*a); });
});

}  // namespace
}  // namespace p2cws::cli
