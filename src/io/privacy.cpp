#include "io/privacy.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <set>

namespace p2cws::io {
namespace {

constexpr int kLastFaceLandmark = core::kMouthRight;  // 0..10: the face

bool HasFace(core::ObjectClass c) {
  return c == core::ObjectClass::kPerson || c == core::ObjectClass::kCyclist;
}

// A double-valued rectangle, grown to the minimum size about its centre and clipped.
cv::Rect Clip(double x0, double y0, double x1, double y1, const PrivacyConfig& c, cv::Size size) {
  if (!std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) || !std::isfinite(y1))
    return {};
  const double m = c.min_region_px;
  if (x1 - x0 < m) {
    const double cx = 0.5 * (x0 + x1);
    x0 = cx - 0.5 * m;
    x1 = cx + 0.5 * m;
  }
  if (y1 - y0 < m) {
    const double cy = 0.5 * (y0 + y1);
    y0 = cy - 0.5 * m;
    y1 = cy + 0.5 * m;
  }
  // Outwards to whole pixels; a thousandth of a pixel is rounding (1/7 in float), not a pixel.
  constexpr double kEps = 1e-3;
  const int ix0 = static_cast<int>(std::floor(std::clamp(x0 + kEps, 0.0, double(size.width))));
  const int iy0 = static_cast<int>(std::floor(std::clamp(y0 + kEps, 0.0, double(size.height))));
  const int ix1 = static_cast<int>(std::ceil(std::clamp(x1 - kEps, 0.0, double(size.width))));
  const int iy1 = static_cast<int>(std::ceil(std::clamp(y1 - kEps, 0.0, double(size.height))));
  if (ix1 <= ix0 || iy1 <= iy0) return {};
  return {ix0, iy0, ix1 - ix0, iy1 - iy0};
}

cv::Rect HeadOfBox(const core::BoxTlwhPx& b, const PrivacyConfig& c, cv::Size size) {
  if (!b.Valid()) return {};
  return Clip(b.x, b.y - c.head_margin * b.h, b.Right(), b.y + c.head_fraction * b.h, c, size);
}

// The face landmarks' box, grown; empty when no face landmark is finite.
cv::Rect FaceOfPose(const core::Pose3D& p, const PrivacyConfig& c, cv::Size size) {
  double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
  for (int i = 0; i <= kLastFaceLandmark; ++i) {
    const core::Landmark& l = p.image[i];
    if (!std::isfinite(l.u_px) || !std::isfinite(l.v_px)) continue;
    x0 = std::min<double>(x0, l.u_px);
    x1 = std::max<double>(x1, l.u_px);
    y0 = std::min<double>(y0, l.v_px);
    y1 = std::max<double>(y1, l.v_px);
  }
  if (!(x1 >= x0)) return {};
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  double side = std::max(x1 - x0, y1 - y0) * (1 + 2 * c.landmark_margin);
  if (p.person_box.Valid()) {
    side = std::max(side, c.min_head_fraction * p.person_box.h);
    side = std::min(side, 0.5 * p.person_box.h);  // landmarks spread wider are not a face
  }
  return Clip(cx - 0.5 * side, cy - 0.5 * side, cx + 0.5 * side, cy + 0.5 * side, c, size);
}

void Obscure(cv::Mat& roi, const PrivacyConfig& c) {
  const int longer = std::max(roi.cols, roi.rows);
  const int cells = std::max(1, c.cells);
  const int cw = std::clamp(cells * roi.cols / longer, 1, roi.cols);
  const int ch = std::clamp(cells * roi.rows / longer, 1, roi.rows);
  cv::Mat small, big;
  cv::resize(roi, small, cv::Size(cw, ch), 0, 0, cv::INTER_AREA);
  cv::resize(small, big, roi.size(), 0, 0, cv::INTER_LINEAR);
  const double sigma =
      std::max(0.8, static_cast<double>(c.smooth_sigma_frac) * std::min(roi.cols, roi.rows));
  cv::GaussianBlur(big, big, cv::Size(), sigma, sigma, cv::BORDER_REPLICATE);
  big.copyTo(roi);
}

}  // namespace

const char* FacePrivacyName(FacePrivacy f) { return f == FacePrivacy::kBlur ? "blur" : "off"; }

std::vector<cv::Rect> FaceRegions(const core::FrameResult& r, const PrivacyConfig& c,
                                  cv::Size size) {
  std::vector<cv::Rect> out;
  std::set<int> posed_tracks, posed_detections;
  std::vector<core::BoxTlwhPx> covered;  // boxes whose head is already in `out`
  auto add = [&](cv::Rect rect) {
    if (rect.area() > 0) out.push_back(rect);
  };
  for (const core::Pose3D& p : r.poses) {
    cv::Rect face = FaceOfPose(p, c, size);
    if (face.area() == 0) face = HeadOfBox(p.person_box, c, size);
    add(face);
    if (p.track_id >= 0) posed_tracks.insert(p.track_id);
    if (p.detection_index >= 0) posed_detections.insert(p.detection_index);
    if (p.person_box.Valid()) covered.push_back(p.person_box);
  }
  for (const core::Track& t : r.tracks) {
    if (!HasFace(t.cls) || t.state == core::TrackState::kRemoved || posed_tracks.count(t.id))
      continue;
    add(HeadOfBox(t.box, c, size));
    if (t.box.Valid()) covered.push_back(t.box);
  }
  constexpr double kSameBoxIou = 0.5;
  for (size_t i = 0; i < r.detections.size(); ++i) {
    const core::Detection& d = r.detections[i];
    if (!HasFace(d.cls) || posed_detections.count(static_cast<int>(i))) continue;
    const bool known = std::any_of(covered.begin(), covered.end(), [&](const auto& b) {
      return core::Iou(b, d.box) >= kSameBoxIou;
    });
    if (!known) add(HeadOfBox(d.box, c, size));
  }
  return out;
}

void BlurFaces(cv::Mat& bgr, const core::FrameResult& r, const PrivacyConfig& c) {
  if (c.faces == FacePrivacy::kOff || bgr.empty()) return;
  for (const cv::Rect& rect : FaceRegions(r, c, bgr.size())) {
    cv::Mat roi = bgr(rect);
    Obscure(roi, c);
  }
}

}  // namespace p2cws::io
