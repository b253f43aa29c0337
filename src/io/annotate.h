// Annotator — draws a FrameResult onto the frame: boxes coloured by class with score (the
// detections, or — with tracking — the confirmed tracks with ids and trails), BlazePose skeletons
// (landmarks with visibility >= min_visibility), a status line. Keeps the last `trail_length`
// centres per track between calls (call once per frame, in order).
#pragma once

#include <deque>
#include <map>
#include <opencv2/core.hpp>
#include <string>

#include "core/types.h"

namespace p2cws::io {

struct AnnotatorConfig {
  int trail_length = 30;        // frames of trail per track
  float min_visibility = 0.5f;  // landmarks below this are not drawn
  bool draw_detections = true;  // detector boxes, when the result has no tracks
};

class Annotator {
 public:
  explicit Annotator(AnnotatorConfig config = {}) : config_(config) {}
  // Draws in place on `image` (BGR). `status` is printed top-left.
  void Draw(const core::FrameResult& result, const std::string& status, cv::Mat* image);

 private:
  AnnotatorConfig config_;
  std::map<int, std::deque<cv::Point>> trails_;
};

// BGR colour of a class (stable across runs).
cv::Scalar ClassColor(core::ObjectClass c);
// Skeleton edges between BlazePose landmarks (body only; face edges omitted).
const std::vector<std::pair<int, int>>& PoseEdges();

}  // namespace p2cws::io
