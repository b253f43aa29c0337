#include "io/annotate.h"

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <set>

namespace p2cws::io {

cv::Scalar ClassColor(core::ObjectClass c) {
  switch (c) {
    case core::ObjectClass::kPerson:
      return {60, 200, 60};
    case core::ObjectClass::kCyclist:
      return {0, 200, 255};
    case core::ObjectClass::kCar:
      return {255, 140, 0};
    case core::ObjectClass::kBus:
      return {200, 0, 200};
    case core::ObjectClass::kTruck:
      return {0, 0, 230};
  }
  return {200, 200, 200};
}

const std::vector<std::pair<int, int>>& PoseEdges() {
  using namespace core;
  static const std::vector<std::pair<int, int>> edges = {{kLeftShoulder, kRightShoulder},
                                                         {kLeftShoulder, kLeftElbow},
                                                         {kLeftElbow, kLeftWrist},
                                                         {kRightShoulder, kRightElbow},
                                                         {kRightElbow, kRightWrist},
                                                         {kLeftShoulder, kLeftHip},
                                                         {kRightShoulder, kRightHip},
                                                         {kLeftHip, kRightHip},
                                                         {kLeftHip, kLeftKnee},
                                                         {kLeftKnee, kLeftAnkle},
                                                         {kRightHip, kRightKnee},
                                                         {kRightKnee, kRightAnkle},
                                                         {kLeftAnkle, kLeftHeel},
                                                         {kLeftHeel, kLeftFootIndex},
                                                         {kRightAnkle, kRightHeel},
                                                         {kRightHeel, kRightFootIndex},
                                                         {kNose, kLeftEye},
                                                         {kNose, kRightEye},
                                                         {kLeftEye, kLeftEar},
                                                         {kRightEye, kRightEar}};
  return edges;
}

namespace {
cv::Rect ToRect(const core::BoxTlwhPx& b) {
  return {cvRound(b.x), cvRound(b.y), cvRound(b.w), cvRound(b.h)};
}
void Label(cv::Mat* img, const std::string& text, cv::Point org, const cv::Scalar& color) {
  int base = 0;
  const cv::Size sz = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, 0.45, 1, &base);
  cv::rectangle(*img, {org.x, org.y - sz.height - 4}, {org.x + sz.width + 4, org.y}, color,
                cv::FILLED);
  cv::putText(*img, text, {org.x + 2, org.y - 3}, cv::FONT_HERSHEY_SIMPLEX, 0.45, {0, 0, 0}, 1,
              cv::LINE_AA);
}
}  // namespace

void Annotator::DrawOverlay(cv::Mat* image) const {
  if (overlay_.areas.empty() && overlay_.entrances.empty()) return;
  cv::Mat layer = image->clone();
  for (const auto& a : overlay_.areas) {
    std::vector<cv::Point> pts;
    for (const auto& p : a.polygon_px) pts.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::fillPoly(layer, std::vector<std::vector<cv::Point>>{pts}, a.color, cv::LINE_AA);
  }
  cv::addWeighted(layer, 0.25, *image, 0.75, 0, *image);
  for (const auto& a : overlay_.areas) {
    std::vector<cv::Point> pts;
    for (const auto& p : a.polygon_px) pts.emplace_back(cvRound(p.x), cvRound(p.y));
    cv::polylines(*image, std::vector<std::vector<cv::Point>>{pts}, true, a.color, 1, cv::LINE_AA);
  }
  for (const auto& e : overlay_.entrances) {
    const cv::Point p1(cvRound(e.p1_px.x), cvRound(e.p1_px.y)),
        p2(cvRound(e.p2_px.x), cvRound(e.p2_px.y));
    cv::line(*image, p1, p2, {255, 255, 255}, 3, cv::LINE_AA);
    cv::circle(*image, p1, 4, {0, 0, 255}, cv::FILLED, cv::LINE_AA);
    if (!e.label.empty()) Label(image, e.label, p2, {255, 255, 255});
  }
}

void Annotator::DrawPedestrians(const core::FrameResult& r, cv::Mat* image) const {
  char buf[64];
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  // A paper angle as an image direction: world (-cos, 0, sin) -> image (x, -z).
  auto dir = [&](double deg) { return cv::Point2d(-std::cos(deg * kDeg), -std::sin(deg * kDeg)); };
  for (const auto& p : r.pedestrians) {
    const cv::Point2d foot(p.box.CenterX(), p.box.Bottom());
    const double len = 0.45 * p.box.h;
    if (p.body_deg) {
      const cv::Point2d d = dir(*p.body_deg) * len;
      cv::arrowedLine(*image, foot, foot + d, {0, 255, 255}, 2, cv::LINE_AA, 0, 0.3);
    }
    if (p.head_deg) {
      const cv::Point2d head(p.box.CenterX(), p.box.y + 0.08 * p.box.h);
      cv::arrowedLine(*image, head, head + dir(*p.head_deg) * (0.6 * len), {255, 0, 255}, 1,
                      cv::LINE_AA, 0, 0.3);
    }
    if (!p.p_cross.empty()) {
      const double pc = p.p_cross.back();  // the longest horizon
      const int x = cvRound(p.box.Right()) + 3, y1 = cvRound(p.box.Bottom());
      const int h = cvRound(p.box.h), filled = cvRound(pc * h);
      cv::rectangle(*image, {x, y1 - h}, {x + 5, y1}, {40, 40, 40}, cv::FILLED);
      cv::rectangle(*image, {x, y1 - filled}, {x + 5, y1},
                    pc >= 0.5 ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 200, 0), cv::FILLED);
      std::snprintf(buf, sizeof(buf), "P %.2f", pc);
      cv::putText(*image, buf, {x - 2, y1 + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {0, 0, 0}, 3,
                  cv::LINE_AA);
      cv::putText(*image, buf, {x - 2, y1 + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.38, {255, 255, 255}, 1,
                  cv::LINE_AA);
    }
  }
}

void Annotator::DrawWarnings(const core::FrameResult& r, cv::Mat* image) const {
  if (!to_px_) return;
  char buf[64];
  constexpr double kDeg = 3.14159265358979323846 / 180.0;
  for (const auto& v : r.vehicles) {
    if (!v.from_obu) continue;
    // Footprint rectangle along the heading (compass: x = sin, y = cos).
    const cv::Point2d f(std::sin(v.heading_compass_deg * kDeg),
                        std::cos(v.heading_compass_deg * kDeg));
    const cv::Point2d l(-f.y, f.x);
    std::vector<cv::Point> pts;
    for (const auto& [a, b] : {std::pair{0.5, 0.5}, {0.5, -0.5}, {-0.5, -0.5}, {-0.5, 0.5}}) {
      const cv::Point2d m = v.position_m + a * v.length_m * f + b * v.width_m * l;
      const cv::Point2d px = to_px_(m);
      pts.emplace_back(cvRound(px.x), cvRound(px.y));
    }
    cv::polylines(*image, std::vector<std::vector<cv::Point>>{pts}, true, {255, 0, 255}, 2,
                  cv::LINE_AA);
    std::snprintf(buf, sizeof(buf), "%s %.0f km/h", v.label.c_str(), v.speed_mps * 3.6);
    Label(image, buf, pts[0], {255, 0, 255});
  }
  for (const auto& w : r.active_warnings) {
    const cv::Scalar c = w.level == core::Level::kImminent  ? cv::Scalar(0, 0, 255)
                         : w.level == core::Level::kWarning ? cv::Scalar(0, 140, 255)
                                                            : cv::Scalar(0, 230, 255);
    const cv::Point2d pp = to_px_(w.pedestrian_position_m), vp = to_px_(w.vehicle_position_m);
    const cv::Point2d cp = to_px_(w.conflict_point_m);
    cv::line(*image, pp, vp, c, w.level == core::Level::kAdvisory ? 1 : 3, cv::LINE_AA);
    cv::drawMarker(*image, cp, c, cv::MARKER_TILTED_CROSS, 14, 2, cv::LINE_AA);
    std::snprintf(buf, sizeof(buf), "#%llu %s %.1fs",
                  static_cast<unsigned long long>(w.conflict_id), core::LevelName(w.level),
                  w.time_to_conflict_s);
    Label(image, buf, {cvRound(0.5 * (pp.x + vp.x)), cvRound(0.5 * (pp.y + vp.y))}, c);
  }
}

void Annotator::Draw(const core::FrameResult& r, const std::string& status, cv::Mat* image) {
  char buf[96];
  DrawOverlay(image);
  if (config_.draw_detections && r.tracks.empty()) {
    for (const auto& d : r.detections) {
      const cv::Scalar color = ClassColor(d.cls);
      cv::rectangle(*image, ToRect(d.box), color, r.tracks.empty() ? 2 : 1);
      if (r.tracks.empty()) {
        std::snprintf(buf, sizeof(buf), "%s %.2f", core::ObjectClassName(d.cls), d.score);
        Label(image, buf, {cvRound(d.box.x), cvRound(d.box.y)}, color);
      }
    }
  }
  std::set<int> alive;
  for (const auto& t : r.tracks) {
    if (t.state == core::TrackState::kRemoved) continue;
    alive.insert(t.id);
    // Trails follow matched positions only: a lost track's prediction can drift and would
    // draw long false strokes.
    auto& trail = trails_[t.id];
    if (t.frames_since_update == 0) {
      trail.emplace_back(cvRound(t.box.CenterX()), cvRound(t.box.Bottom()));
      while (static_cast<int>(trail.size()) > config_.trail_length) trail.pop_front();
    }
    if (t.state == core::TrackState::kLost || t.state == core::TrackState::kTentative) continue;
    const cv::Scalar color = ClassColor(t.cls);
    const bool confirmed = t.state == core::TrackState::kConfirmed;
    for (size_t i = 1; i < trail.size(); ++i) cv::line(*image, trail[i - 1], trail[i], color, 2);
    cv::rectangle(*image, ToRect(t.box), color, confirmed ? 2 : 1);
    std::snprintf(buf, sizeof(buf), "#%d %s %.2f%s", t.id, core::ObjectClassName(t.cls), t.score,
                  confirmed ? "" : " ?");
    Label(image, buf, {cvRound(t.box.x), cvRound(t.box.y)}, color);
  }
  for (auto it = trails_.begin(); it != trails_.end();) {
    it = alive.count(it->first) ? std::next(it) : trails_.erase(it);
  }
  for (const auto& p : r.poses) {
    auto visible = [&](int i) { return p.image[i].visibility >= config_.min_visibility; };
    auto pt = [&](int i) { return cv::Point(cvRound(p.image[i].u_px), cvRound(p.image[i].v_px)); };
    for (const auto& [a, b] : PoseEdges()) {
      if (visible(a) && visible(b)) cv::line(*image, pt(a), pt(b), {255, 255, 255}, 2, cv::LINE_AA);
    }
    for (int i = 0; i < core::kNumPoseLandmarks; ++i) {
      if (!visible(i)) continue;
      const bool left = core::PoseLandmarkName(i)[0] == 'l';
      cv::circle(*image, pt(i), 3, left ? cv::Scalar(0, 165, 255) : cv::Scalar(255, 128, 0),
                 cv::FILLED, cv::LINE_AA);
    }
  }
  DrawPedestrians(r, image);
  DrawWarnings(r, image);
  if (!status.empty()) {
    cv::putText(*image, status, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 3, cv::LINE_AA);
    cv::putText(*image, status, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {255, 255, 255}, 1,
                cv::LINE_AA);
  }
}

}  // namespace p2cws::io
