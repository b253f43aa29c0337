#include "pose/pose_estimator.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/paths.h"

namespace p2cws::pose {

namespace {
constexpr int kModelLandmarks = 39;  // 33 body landmarks + 6 auxiliary (ROI) points
float Sigmoid(float x) { return 1.f / (1.f + std::exp(-x)); }
}  // namespace

void LoadPoseConfig(const YAML::Node& node, const std::string& where, PoseConfig* c) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(where + ": expected a map of pose settings");
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string at = where + "." + key;
    try {
      if (key == "variant")
        c->variant = kv.second.as<std::string>();
      else if (key == "model")
        c->model_path = kv.second.as<std::string>();
      else if (key == "roi_scale")
        c->roi_scale = kv.second.as<float>();
      else if (key == "min_pose_score")
        c->min_pose_score = kv.second.as<float>();
      else if (key == "num_threads")
        c->num_threads = kv.second.as<int>();
      else
        throw core::Error(at + ": unknown key");
    } catch (const YAML::Exception& e) {
      throw core::Error(at + ": bad value (" + e.msg + ")");
    }
  }
}

SquareRoi RoiFromBox(const core::BoxTlwhPx& box, float roi_scale) {
  return {box.CenterX(), box.CenterY(), std::max(box.w, box.h) * roi_scale};
}

cv::Mat CropSquare(const cv::Mat& image, const SquareRoi& roi, int size) {
  // Affine map crop -> frame: frame = x0 + u * side / size. warpAffine with the inverse map
  // samples bilinearly and zero-pads outside the frame in one pass.
  const double s = roi.side / size;
  const double x0 = roi.cx - roi.side / 2, y0 = roi.cy - roi.side / 2;
  cv::Mat crop_to_frame = (cv::Mat_<double>(2, 3) << s, 0, x0, 0, s, y0);
  cv::Mat crop;
  cv::warpAffine(image, crop, crop_to_frame, {size, size}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_CONSTANT, cv::Scalar());
  return crop;
}

std::unique_ptr<PoseEstimator> PoseEstimator::Create(const PoseConfig& config) {
  auto fail = [](const std::string& m) { throw core::Error("pose config: " + m); };
  if (config.variant != "lite" && config.variant != "full" && config.variant != "heavy") {
    fail("variant '" + config.variant + "' is not one of lite, full, heavy");
  }
  if (!(config.roi_scale >= 1.0f && config.roi_scale <= 3.0f)) fail("roi_scale must be in [1,3]");
  if (!(config.min_pose_score >= 0 && config.min_pose_score <= 1)) {
    fail("min_pose_score must be in [0,1]");
  }
  if (config.input_size != 256) fail("input_size must be 256 (BlazePose GHUM 3D)");
  std::unique_ptr<PoseEstimator> p(new PoseEstimator(config));
  if (p->config_.model_path.empty()) {
    p->config_.model_path = core::ModelDir() + "/blazepose-" + config.variant + ".onnx";
  }
  const std::string& path = p->config_.model_path;
  if (!core::FileExists(path)) {
    throw core::Error("pose: model file '" + path +
                      "' not found (run ./run.sh or scripts/setup.sh to install the models)");
  }
  cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
  try {
    p->net_ = cv::dnn::readNetFromONNX(path);
  } catch (const cv::Exception& e) {
    throw core::Error("pose: cannot load '" + path + "' (corrupt or unsupported model): " + e.msg);
  }
  if (p->net_.empty()) throw core::Error("pose: '" + path + "' loaded as an empty network");
  p->net_.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
  p->net_.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  if (config.num_threads > 0) cv::setNumThreads(config.num_threads);
  p->out_names_ = p->net_.getUnconnectedOutLayersNames();
  // Identify the outputs by what they hold, then check all three are there.
  cv::Mat probe(config.input_size, config.input_size, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat blob = cv::dnn::blobFromImage(probe, 1 / 255.0, {}, cv::Scalar(), true, false, CV_32F);
  p->net_.setInput(blob);
  std::vector<cv::Mat> outs;
  try {
    p->net_.forward(outs, p->out_names_);
  } catch (const cv::Exception& e) {
    throw core::Error("pose: '" + path + "' fails to run: " + e.msg);
  }
  for (size_t i = 0; i < outs.size(); ++i) {
    const size_t n = outs[i].total();
    if (n == kModelLandmarks * 5)
      p->idx_ld_ = static_cast<int>(i);
    else if (n == kModelLandmarks * 3)
      p->idx_world_ = static_cast<int>(i);
    else if (n == 1)
      p->idx_flag_ = static_cast<int>(i);
  }
  if (p->idx_ld_ < 0 || p->idx_world_ < 0 || p->idx_flag_ < 0) {
    throw core::Error("pose: '" + path +
                      "' lacks one of the outputs ld_3d (195), world_3d (117), poseflag (1)");
  }
  return p;
}

PoseEstimator::RawOutput PoseEstimator::Run(const cv::Mat& crop_bgr) {
  cv::Mat blob =
      cv::dnn::blobFromImage(crop_bgr, 1 / 255.0, {config_.input_size, config_.input_size},
                             cv::Scalar(), /*swapRB=*/true, /*crop=*/false, CV_32F);
  net_.setInput(blob);
  std::vector<cv::Mat> outs;
  net_.forward(outs, out_names_);
  RawOutput r;
  r.ld_3d = outs[idx_ld_].reshape(1, kModelLandmarks).clone();
  r.world_3d = outs[idx_world_].reshape(1, kModelLandmarks).clone();
  r.pose_flag = outs[idx_flag_].ptr<float>()[0];
  return r;
}

std::optional<core::Pose3D> PoseEstimator::Estimate(const cv::Mat& image,
                                                    const core::BoxTlwhPx& box) {
  if (image.empty() || !box.Valid()) return std::nullopt;
  const SquareRoi roi = RoiFromBox(box, config_.roi_scale);
  const cv::Mat crop = CropSquare(image, roi, config_.input_size);
  const RawOutput r = Run(crop);
  if (!(r.pose_flag >= config_.min_pose_score)) return std::nullopt;
  core::Pose3D pose;
  pose.person_box = box;
  pose.pose_score = r.pose_flag;
  const float s = roi.side / config_.input_size;
  const float x0 = roi.cx - roi.side / 2, y0 = roi.cy - roi.side / 2;
  for (int i = 0; i < core::kNumPoseLandmarks; ++i) {
    const float* l = r.ld_3d.ptr<float>(i);
    auto& out = pose.image[i];
    out.u_px = x0 + l[0] * s;
    out.v_px = y0 + l[1] * s;
    out.z_rel = l[2] * s;
    out.visibility = Sigmoid(l[3]);
    out.presence = Sigmoid(l[4]);
    const float* w = r.world_3d.ptr<float>(i);
    pose.world[i] = {w[0], w[1], w[2]};
  }
  return pose;
}

}  // namespace p2cws::pose
