#include "pose/pose_estimator.h"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "core/paths.h"
#include "core/yaml_file.h"
#include "nn/model.h"

namespace p2cws::pose {

namespace {
constexpr int kModelLandmarks = 39;  // 33 body landmarks + 6 auxiliary (ROI) points
float Sigmoid(float x) { return 1.f / (1.f + std::exp(-x)); }
}  // namespace

void LoadPoseConfig(const YAML::Node& node, const std::string& where, PoseConfig* c) {
  if (!node || node.IsNull()) return;
  if (!node.IsMap()) throw core::Error(where + ": expected a map of pose settings");
  for (const auto& kv : node) {
    const std::string key = core::KeyText(kv.first, where);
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
      else if (key == "backend")
        c->backend = kv.second.as<std::string>();
      else
        throw core::Error(at + ": unknown key");
    } catch (const YAML::Exception& e) {
      throw core::Error(at + ": bad value (" + e.msg + ")");
    }
  }
}

SquareRoi RoiFromBox(const core::BoxTlwhPx& box, float roi_scale) {
  // The ROI is float (the crop's affine map); the box is double (core::BoxTlwhPx).
  return {static_cast<float>(box.CenterX()), static_cast<float>(box.CenterY()),
          static_cast<float>(std::max(box.w, box.h) * roi_scale)};
}

void CropSquare(const cv::Mat& image, const SquareRoi& roi, int size, cv::Mat* out) {
  // Affine map crop -> frame: frame = x0 + u * side / size. warpAffine with the inverse map
  // samples bilinearly and zero-pads outside the frame in one pass.
  const double s = roi.side / size;
  const double x0 = roi.cx - roi.side / 2, y0 = roi.cy - roi.side / 2;
  const double m[6] = {s, 0, x0, 0, s, y0};
  const cv::Mat crop_to_frame(2, 3, CV_64F, const_cast<double*>(m));
  cv::warpAffine(image, *out, crop_to_frame, {size, size}, cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_CONSTANT, cv::Scalar());
}

cv::Mat CropSquare(const cv::Mat& image, const SquareRoi& roi, int size) {
  cv::Mat crop;
  CropSquare(image, roi, size, &crop);
  return crop;
}

PoseEstimator::PoseEstimator(PoseConfig config) : config_(std::move(config)) {}
PoseEstimator::~PoseEstimator() = default;

std::string PoseEstimator::BackendName() const { return nn::BackendName(model_->GetBackend()); }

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
  if (config.backend != "auto" && config.backend != "xnnpack" && config.backend != "opencv") {
    fail("backend '" + config.backend + "' is not one of auto, xnnpack, opencv");
  }
  if (config.num_threads < 0) fail("num_threads must be >= 0");
  std::unique_ptr<PoseEstimator> p(new PoseEstimator(config));
  if (p->config_.model_path.empty()) {
    p->config_.model_path = core::ModelDir() + "/blazepose-" + config.variant + ".onnx";
  }
  const std::string& path = p->config_.model_path;
  if (!core::FileExists(path)) {
    throw core::Error("pose: model file '" + path +
                      "' not found (run ./run.sh or scripts/setup.sh to install the models)");
  }
  nn::ModelOptions o;
  o.num_threads = config.num_threads;
  p->model_ = nn::LoadConfigured(path, config.backend, o, "pose.backend");
  const nn::Model& m = *p->model_;
  if (m.InputHeight() != config.input_size || m.InputWidth() != config.input_size ||
      m.InputChannels() != 3) {
    throw core::Error("pose: '" + path + "' does not take a 256x256 RGB input");
  }
  // Identify the outputs by their size, then check all three are there.
  for (int i = 0; i < m.NumOutputs(); ++i) {
    const size_t n = m.OutputCount(i);
    if (n == kModelLandmarks * 5)
      p->idx_ld_ = i;
    else if (n == kModelLandmarks * 3)
      p->idx_world_ = i;
    else if (n == 1)
      p->idx_flag_ = i;
  }
  if (p->idx_ld_ < 0 || p->idx_world_ < 0 || p->idx_flag_ < 0) {
    throw core::Error("pose: '" + path +
                      "' lacks one of the outputs ld_3d (195), world_3d (117), poseflag (1)");
  }
  return p;
}

void PoseEstimator::RunNet(const cv::Mat& crop_bgr) {
  const int n = config_.input_size;
  const cv::Mat* in = &crop_bgr;
  if (crop_bgr.rows != n || crop_bgr.cols != n) {
    cv::resize(crop_bgr, resized_, {n, n}, 0, 0, cv::INTER_LINEAR);  // as blobFromImage does
    in = &resized_;
  }
  nn::SetInputFromImage(*in, 1 / 255.f, /*swap_rb=*/true, model_->Input(), n, n);
  model_->Run();
}

PoseEstimator::RawOutput PoseEstimator::Run(const cv::Mat& crop_bgr) {
  RunNet(crop_bgr);
  RawOutput r;
  r.ld_3d =
      cv::Mat(kModelLandmarks, 5, CV_32F, const_cast<float*>(model_->Output(idx_ld_))).clone();
  r.world_3d =
      cv::Mat(kModelLandmarks, 3, CV_32F, const_cast<float*>(model_->Output(idx_world_))).clone();
  r.pose_flag = model_->Output(idx_flag_)[0];
  return r;
}

std::optional<core::Pose3D> PoseEstimator::Estimate(const cv::Mat& image,
                                                    const core::BoxTlwhPx& box) {
  if (image.empty() || !box.Valid()) return std::nullopt;
  const SquareRoi roi = RoiFromBox(box, config_.roi_scale);
  CropSquare(image, roi, config_.input_size, &crop_);
  RunNet(crop_);
  const float pose_flag = model_->Output(idx_flag_)[0];
  if (!(pose_flag >= config_.min_pose_score)) return std::nullopt;
  const float* ld = model_->Output(idx_ld_);
  const float* world = model_->Output(idx_world_);
  core::Pose3D pose;
  pose.person_box = box;
  pose.pose_score = pose_flag;
  const float s = roi.side / config_.input_size;
  const float x0 = roi.cx - roi.side / 2, y0 = roi.cy - roi.side / 2;
  for (int i = 0; i < core::kNumPoseLandmarks; ++i) {
    const float* l = ld + 5 * i;
    auto& out = pose.image[i];
    out.u_px = x0 + l[0] * s;
    out.v_px = y0 + l[1] * s;
    out.z_rel = l[2] * s;
    out.visibility = Sigmoid(l[3]);
    out.presence = Sigmoid(l[4]);
    const float* w = world + 3 * i;
    pose.world[i] = {w[0], w[1], w[2]};
  }
  return pose;
}

std::vector<std::optional<core::Pose3D>> PoseEstimator::EstimateBatch(
    const cv::Mat& image, const std::vector<core::BoxTlwhPx>& boxes) {
  std::vector<std::optional<core::Pose3D>> out;
  out.reserve(boxes.size());
  for (const auto& b : boxes) out.push_back(Estimate(image, b));
  return out;
}

}  // namespace p2cws::pose
