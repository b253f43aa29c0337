// PoseEstimator — BlazePose GHUM 3D (lite / full / heavy) on a square crop around a person box.
//
// Inputs:  BGR frame and a person box (frame pixels).
// Outputs: core::Pose3D — 33 landmarks in frame pixels with visibility/presence, 33 world
//          landmarks in metres (hip-centred, y down), the pose flag; the paper's 14 joints are
//          core::kPaperJointToLandmark indices into these.
// ROI:     like MediaPipe's pose ROI — a square centred on the box centre with side
//          `roi_scale` x the longer box side (MediaPipe uses 1.25 around its alignment circle);
//          parts outside the frame are zero-padded, the crop is resized to 256x256, RGB in [0,1].
// Backend: nn::Model (src/nn): `backend: auto` (default: the models manifest's choice, xnnpack
//          for the shipped BlazePoses), `xnnpack` or `opencv`; `num_threads` is fixed at Create
//          (0 = the backend's default: 1 thread on xnnpack, OpenCV's own on opencv). After the
//          first call, Estimate() allocates no large buffer (crop, input and outputs are reused).
// Errors:  Create() throws core::Error naming the file for a missing/corrupt model or bad value.
//          Estimate() returns nullopt for an empty image, an invalid box or a pose flag below
//          `min_pose_score`.
//
// Example config (YAML): pose: {variant: full, roi_scale: 1.25, min_pose_score: 0.5, backend: auto}
#pragma once

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/types.h"

namespace YAML {
class Node;
}

namespace p2cws::nn {
class Model;
}

namespace p2cws::pose {

struct PoseConfig {
  std::string variant = "full";  // lite | full | heavy
  std::string model_path;        // empty: <model dir>/blazepose-<variant>.onnx
  int input_size = 256;          // BlazePose GHUM 3D input, pixels (square)
  float roi_scale = 1.25f;       // crop side / longer box side
  float min_pose_score = 0.5f;   // pose flag threshold, [0,1]
  int num_threads = 0;           // inference threads; 0 = backend default (xnnpack: 1)
  std::string backend = "auto";  // auto | xnnpack | opencv
};

void LoadPoseConfig(const YAML::Node& node, const std::string& where, PoseConfig* config);

// The square crop for a box: centre and side in frame pixels.
struct SquareRoi {
  float cx = 0, cy = 0, side = 0;
};
SquareRoi RoiFromBox(const core::BoxTlwhPx& box, float roi_scale);
// Crop + resize to size x size with zero padding outside the frame (BGR, 8-bit).
cv::Mat CropSquare(const cv::Mat& image_bgr, const SquareRoi& roi, int size);
// The same into `out` (reused when it already has that size and type).
void CropSquare(const cv::Mat& image_bgr, const SquareRoi& roi, int size, cv::Mat* out);

class PoseEstimator {
 public:
  static std::unique_ptr<PoseEstimator> Create(const PoseConfig& config);
  ~PoseEstimator();

  std::optional<core::Pose3D> Estimate(const cv::Mat& image_bgr, const core::BoxTlwhPx& box);
  // Several people of one frame in one call: result i is Estimate(image_bgr, boxes[i]). Runs the
  // crops one after another on the configured threads (a batched XNNPACK runtime measured no
  // faster per crop: docs/PERFORMANCE.md).
  std::vector<std::optional<core::Pose3D>> EstimateBatch(const cv::Mat& image_bgr,
                                                         const std::vector<core::BoxTlwhPx>& boxes);

  // Runs the network on an already-cropped size x size BGR image; landmarks stay in crop pixels
  // (used by tests against the TF.js reference and by Estimate()).
  struct RawOutput {
    cv::Mat ld_3d;        // 39 x 5: x, y, z (crop pixels), visibility logit, presence logit
    cv::Mat world_3d;     // 39 x 3 metres
    float pose_flag = 0;  // [0,1]
  };
  RawOutput Run(const cv::Mat& crop_bgr);

  const PoseConfig& Config() const { return config_; }
  // "xnnpack" or "opencv": the backend the model runs on.
  std::string BackendName() const;

 private:
  explicit PoseEstimator(PoseConfig config);
  // Crop (any size) -> the network; the outputs stay in the model's buffers.
  void RunNet(const cv::Mat& crop_bgr);
  PoseConfig config_;
  std::unique_ptr<nn::Model> model_;
  int idx_ld_ = -1, idx_world_ = -1, idx_flag_ = -1;
  cv::Mat crop_, resized_;  // reused buffers
};

}  // namespace p2cws::pose
