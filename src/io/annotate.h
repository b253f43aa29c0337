// Annotator — draws a FrameResult onto the frame: the site overlay (regions, roads, crosswalks
// and their entrances), boxes coloured by class with score (the detections, or — with
// tracking — the confirmed tracks with ids and trails), BlazePose skeletons (landmarks with
// visibility >= min_visibility), per pedestrian the body (thick) and head (thin) orientation
// arrows and a P(crossing) bar beside the box (green below 0.5, red from 0.5), with a ground
// plane the OBU vehicles' footprints and every active warning (pedestrian and vehicle joined,
// yellow advisory / orange warning / red imminent, time to conflict), a status line.
// Keeps the last `trail_length` centres per track between calls (call once per frame, in order).
#pragma once

#include <deque>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <string>

#include "core/geometry2d.h"
#include "core/types.h"

namespace p2cws::io {

// Site geometry to draw under the results (image pixels); built from the site by the service.
struct SiteOverlay {
  struct Area {
    std::string label;
    core::Polygon2d polygon_px;
    cv::Scalar color;  // BGR
  };
  std::vector<Area> areas;  // regions, roads, crosswalks (drawn in order, translucent)
  struct Entrance {
    std::string label;
    cv::Point2d p1_px, p2_px;  // click order: p1 gets a dot
  };
  std::vector<Entrance> entrances;
};

struct AnnotatorConfig {
  int trail_length = 30;        // frames of trail per track
  float min_visibility = 0.5f;  // landmarks below this are not drawn
  bool draw_detections = true;  // detector boxes, when the result has no tracks
};

class Annotator {
 public:
  explicit Annotator(AnnotatorConfig config = {}) : config_(config) {}
  void SetOverlay(SiteOverlay overlay) { overlay_ = std::move(overlay); }
  // Ground metres -> image pixels (the site homography); enables drawing the OBU vehicles'
  // footprints and the active warnings (the pair joined, level colour, time to conflict).
  void SetGroundToImage(std::function<cv::Point2d(const cv::Point2d&)> to_px) {
    to_px_ = std::move(to_px);
  }
  // Draws in place on `image` (BGR). `status` is printed top-left.
  void Draw(const core::FrameResult& result, const std::string& status, cv::Mat* image);

 private:
  void DrawOverlay(cv::Mat* image) const;
  void DrawPedestrians(const core::FrameResult& r, cv::Mat* image) const;
  void DrawWarnings(const core::FrameResult& r, cv::Mat* image) const;
  AnnotatorConfig config_;
  SiteOverlay overlay_;
  std::function<cv::Point2d(const cv::Point2d&)> to_px_;
  std::map<int, std::deque<cv::Point>> trails_;
};

// BGR colour of a class (stable across runs).
cv::Scalar ClassColor(core::ObjectClass c);
// Skeleton edges between BlazePose landmarks (body only; face edges omitted).
const std::vector<std::pair<int, int>>& PoseEdges();

}  // namespace p2cws::io
