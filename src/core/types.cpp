#include "core/types.h"

#include <algorithm>
#include <cmath>

namespace p2cws::core {

bool BoxTlwhPx::Valid() const {
  return std::isfinite(x) && std::isfinite(y) && std::isfinite(w) && std::isfinite(h) && w > 0 &&
         h > 0;
}

double Iou(const BoxTlwhPx& a, const BoxTlwhPx& b) {
  const double ix = std::max(0.0, std::min(a.Right(), b.Right()) - std::max(a.x, b.x));
  const double iy = std::max(0.0, std::min(a.Bottom(), b.Bottom()) - std::max(a.y, b.y));
  const double inter = ix * iy;
  const double uni = a.Area() + b.Area() - inter;
  return uni > 0 ? inter / uni : 0.0;
}

BoxTlwhPx ClipBox(const BoxTlwhPx& b, int width, int height) {
  const double x0 = std::clamp(b.x, 0.0, static_cast<double>(width));
  const double y0 = std::clamp(b.y, 0.0, static_cast<double>(height));
  const double x1 = std::clamp(b.Right(), 0.0, static_cast<double>(width));
  const double y1 = std::clamp(b.Bottom(), 0.0, static_cast<double>(height));
  return {x0, y0, std::max(0.0, x1 - x0), std::max(0.0, y1 - y0)};
}

const char* ObjectClassName(ObjectClass c) {
  switch (c) {
    case ObjectClass::kPerson:
      return "person";
    case ObjectClass::kCyclist:
      return "cyclist";
    case ObjectClass::kCar:
      return "car";
    case ObjectClass::kBus:
      return "bus";
    case ObjectClass::kTruck:
      return "truck";
  }
  return "unknown";
}

std::optional<ObjectClass> ObjectClassFromName(const std::string& name) {
  for (int i = 0; i < kNumObjectClasses; ++i) {
    const auto c = static_cast<ObjectClass>(i);
    if (name == ObjectClassName(c)) return c;
  }
  return std::nullopt;
}

bool IsVehicle(ObjectClass c) {
  return c == ObjectClass::kCar || c == ObjectClass::kBus || c == ObjectClass::kTruck;
}

const char* IndicatorName(Indicator i) {
  switch (i) {
    case Indicator::kLeft:
      return "left";
    case Indicator::kRight:
      return "right";
    case Indicator::kNone:
      break;
  }
  return "none";
}

std::optional<Indicator> ParseIndicator(const std::string& text) {
  for (const Indicator i : {Indicator::kNone, Indicator::kLeft, Indicator::kRight}) {
    if (text == IndicatorName(i)) return i;
  }
  return std::nullopt;
}

const char* TrackStateName(TrackState s) {
  switch (s) {
    case TrackState::kTentative:
      return "tentative";
    case TrackState::kConfirmed:
      return "confirmed";
    case TrackState::kLost:
      return "lost";
    case TrackState::kRemoved:
      return "removed";
  }
  return "unknown";
}

namespace {
constexpr const char* kLandmarkNames[kNumPoseLandmarks] = {
    "nose",        "left_eye_inner",  "left_eye",        "left_eye_outer", "right_eye_inner",
    "right_eye",   "right_eye_outer", "left_ear",        "right_ear",      "mouth_left",
    "mouth_right", "left_shoulder",   "right_shoulder",  "left_elbow",     "right_elbow",
    "left_wrist",  "right_wrist",     "left_pinky",      "right_pinky",    "left_index",
    "right_index", "left_thumb",      "right_thumb",     "left_hip",       "right_hip",
    "left_knee",   "right_knee",      "left_ankle",      "right_ankle",    "left_heel",
    "right_heel",  "left_foot_index", "right_foot_index"};
}  // namespace

const char* PoseLandmarkName(int i) {
  return i >= 0 && i < kNumPoseLandmarks ? kLandmarkNames[i] : "invalid";
}

// Paper joint order (PCNC pose_0..pose_13): the reference takes OpenPose BODY_25 joints 2-7 and
// 9-16 of VIBE's 49-joint output, i.e. R shoulder, R elbow, R wrist, L shoulder, L elbow,
// L wrist, R hip, R knee, R ankle, L hip, L knee, L ankle, R eye, L eye (checked on the released
// rows: docs/INTENTION.md). These are the same anatomical joints of BlazePose's 33.
const std::array<int, kNumPaperJoints> kPaperJointToLandmark = {
    kRightShoulder, kRightElbow, kRightWrist, kLeftShoulder, kLeftElbow, kLeftWrist, kRightHip,
    kRightKnee,     kRightAnkle, kLeftHip,    kLeftKnee,     kLeftAnkle, kRightEye,  kLeftEye};

const char* PaperJointName(int j) {
  if (j < 0 || j >= kNumPaperJoints) return "invalid";
  return PoseLandmarkName(kPaperJointToLandmark[j]);
}

}  // namespace p2cws::core
