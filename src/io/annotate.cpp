#include "io/annotate.h"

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

void Annotator::Draw(const core::FrameResult& r, const std::string& status, cv::Mat* image) {
  char buf[96];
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
  if (!status.empty()) {
    cv::putText(*image, status, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {0, 0, 0}, 3, cv::LINE_AA);
    cv::putText(*image, status, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, {255, 255, 255}, 1,
                cv::LINE_AA);
  }
}

}  // namespace p2cws::io
