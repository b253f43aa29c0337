#include "eval/orientation_image.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "detect/detector.h"
#include "eval/orientation_dataset.h"
#include "eval/orientation_eval.h"
#include "pipeline/pipeline_config.h"
#include "pose/pose_estimator.h"

namespace p2cws::eval {
namespace {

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

nlohmann::json PersonJson(const ImagePerson& r) {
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

void DrawPerson(cv::Mat& img, const ImagePerson& r, int index) {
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

// The person boxes: the given --box (checked against the image), else the detector's people.
std::vector<ImagePerson> FindPeople(const ImageOrientationOptions& a, const cv::Mat& image,
                                    const detect::DetectorConfig& detector_config) {
  std::vector<ImagePerson> people;
  if (!a.box.empty()) {
    ImagePerson r;
    r.box = ParseBox(a.box);
    if (core::ClipBox(r.box, image.cols, image.rows).Area() <= 0) {
      throw core::Error("--box " + a.box + " lies outside the " + std::to_string(image.cols) + "x" +
                        std::to_string(image.rows) + " image '" + a.image + "'");
    }
    people.push_back(r);
    return people;
  }
  auto detector = detect::Detector::Create(detector_config);
  for (const auto& d : detector->Detect(image)) {
    if (d.cls != core::ObjectClass::kPerson) continue;
    ImagePerson r;
    r.box = d.box;
    r.detection_score = d.score;
    people.push_back(r);
  }
  return people;
}

}  // namespace

nlohmann::json ImageOrientation::ToJson() const {
  nlohmann::json arr = nlohmann::json::array();
  for (const auto& r : people) arr.push_back(PersonJson(r));
  nlohmann::json out{{"image", image},
                     {"width", width},
                     {"height", height},
                     {"convention",
                      "paper Sec. VI-A: 0 image-left, 90 away, 180 image-right, 270 towards "
                      "the camera; vectors in BlazePose world (x right, y down, z away), m"},
                     {"pose_variant", pose_variant},
                     {"people", arr}};
  if (!calibration.empty()) out["calibration"] = calibration;
  if (people.empty()) out["message"] = "no person detected";
  return out;
}

ImageOrientation EstimateImageOrientation(const ImageOrientationOptions& a) {
  const ImageRef ref = ParseImageRef(a.image, "");
  const cv::Mat image = LoadImageRef(ref);
  pipeline::PipelineConfig cfg = pipeline::LoadPipelineConfig(a.config);
  if (!a.variant.empty()) cfg.pose.variant = a.variant;
  if (a.min_pose_score >= 0) cfg.pose.min_pose_score = a.min_pose_score;
  if (a.score >= 0) cfg.detector.score_threshold = a.score;

  std::optional<CalibrationSet> calibration;
  if (!a.calibration.empty()) calibration = LoadCalibration(a.calibration);
  const std::string camera = !a.camera.empty()
                                 ? a.camera
                                 : (ref.frame >= 0 ? ref.path.substr(ref.path.find_last_of('/') + 1)
                                                   : std::string("default"));

  ImageOrientation out;
  out.image = a.image;
  out.width = image.cols;
  out.height = image.rows;
  out.pose_variant = cfg.pose.variant;
  out.min_pose_score = cfg.pose.min_pose_score;
  out.calibration = a.calibration;
  out.people = FindPeople(a, image, cfg.detector);
  auto pose = pose::PoseEstimator::Create(cfg.pose);
  for (auto& r : out.people) {
    r.pose = pose->Estimate(image, r.box);
    if (!r.pose) continue;
    const orientation::PoseOrientation o = orientation::OrientationOf(*r.pose);
    r.body = o.body;
    r.head = o.head;
    r.body_deg = o.body_deg;
    r.head_deg = o.head_deg;
    if (r.body && calibration) {
      r.body_calibrated_deg = CalibratedAngleDeg(r.body->direction_world, calibration->For(camera));
    }
    if (r.body_deg) ++out.with_orientation;
  }

  if (out.people.empty()) {
    spdlog::warn("orientation: no person detected in '{}'", a.image);
  } else if (out.with_orientation == 0) {
    spdlog::warn(
        "orientation: no pose for any of the {} person box(es) in '{}' (pose flag "
        "below {:.2f}?)",
        out.people.size(), a.image, cfg.pose.min_pose_score);
  }

  if (!a.out_image.empty()) {
    cv::Mat canvas = image.clone();
    for (size_t i = 0; i < out.people.size(); ++i) {
      DrawPerson(canvas, out.people[i], static_cast<int>(i));
    }
    if (!cv::imwrite(a.out_image, canvas)) {
      throw core::Error("orientation: cannot write '" + a.out_image + "'");
    }
  }
  return out;
}

}  // namespace p2cws::eval
