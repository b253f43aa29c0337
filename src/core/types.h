// Value types shared by every stage (see docs/ARCHITECTURE.md). Plain structs, no behaviour
// beyond small geometry helpers. Units and frames are in the names: `_px` image pixels
// (u right, v down), `_m` metres in the site's ground frame (ENU: x east, y north wherever the
// site is geo-referenced; docs/SITE.md), `_deg` with the convention named where it is declared.
// Two clocks, never mixed (core/system.h): `t_us` is microseconds on the source's clock (a
// file: from its start; a live camera: from when it was opened), `unix_us` the UNIX time of the
// same instant (live: the wall clock at arrival; offline: the run's start plus t_us).
#pragma once

#include <array>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/warning.h"
#include "features/feature_values.h"

namespace p2cws::core {

// Axis-aligned box, top-left corner plus size, image pixels. Double, end to end: a detector's
// float32 output converts exactly, and the tracker's filtered boxes, MOT files' decimals and the
// features computed from them (the `pcnc` arithmetic is float64 in the reference) keep their
// precision.
struct BoxTlwhPx {
  double x = 0, y = 0, w = 0, h = 0;

  double Area() const { return w > 0 && h > 0 ? w * h : 0.0; }
  double Right() const { return x + w; }
  double Bottom() const { return y + h; }
  double CenterX() const { return x + 0.5 * w; }
  double CenterY() const { return y + 0.5 * h; }
  bool Valid() const;  // finite, positive size
};

// Intersection over union; 0 when either box is empty.
double Iou(const BoxTlwhPx& a, const BoxTlwhPx& b);
// Clips `b` to [0,width) x [0,height); may return an empty box.
BoxTlwhPx ClipBox(const BoxTlwhPx& b, int width, int height);

// The object classes of the paper (Table I). Detectors map their own label sets onto these.
enum class ObjectClass : uint8_t { kPerson = 0, kCyclist, kCar, kBus, kTruck };
constexpr int kNumObjectClasses = 5;
const char* ObjectClassName(ObjectClass c);
std::optional<ObjectClass> ObjectClassFromName(const std::string& name);
bool IsVehicle(ObjectClass c);

// A vehicle's turn indicator, as a CAM's exteriorLights (v2x::IndicatorFromExteriorLights) or an
// OBU report's "indicator" key gives it; kNone also for hazard lights (both sides on).
enum class Indicator { kNone, kLeft, kRight };
const char* IndicatorName(Indicator i);                            // "none", "left", "right"
std::optional<Indicator> ParseIndicator(const std::string& text);  // nullopt for anything else

// One decoded video frame. `image_bgr` is 8-bit BGR as OpenCV decodes it.
struct Frame {
  cv::Mat image_bgr;
  int64_t index = 0;              // 0-based frame number in the source
  int64_t t_us = 0;               // source time: presentation time from the source start
  int64_t arrival_steady_us = 0;  // monotonic (steady_clock) time the source delivered it
  int64_t unix_us = 0;            // UNIX time of the frame, stamped by the runner (0: unknown)
};

struct Detection {
  BoxTlwhPx box;
  ObjectClass cls = ObjectClass::kPerson;
  float score = 0;           // detector confidence in [0,1]
  int source_class_id = -1;  // the detector's own label (e.g. COCO id), for diagnostics
};

// Track life-cycle (see src/track).
enum class TrackState : uint8_t { kTentative = 0, kConfirmed, kLost, kRemoved };
const char* TrackStateName(TrackState s);

struct Track {
  int id = -1;
  ObjectClass cls = ObjectClass::kPerson;
  TrackState state = TrackState::kTentative;
  BoxTlwhPx box;                    // current estimate (filtered) in pixels
  double vx_pxps = 0, vy_pxps = 0;  // centre velocity, pixels per second
  float score = 0;                  // score of the last associated detection
  int hits = 0;                     // total associated detections
  int age_frames = 0;               // frames since creation
  int frames_since_update = 0;
  // Set by the pipeline, not the tracker: a "person" that has not moved for a long time and has
  // never given a confident pose (a bin, a bollard; track::StaticFilter). Kept in the tracker,
  // left out of the scene and warning stages.
  bool is_static = false;
};

// BlazePose GHUM 3D landmark topology: 33 body landmarks (MediaPipe order).
constexpr int kNumPoseLandmarks = 33;
enum PoseLandmark : int {
  kNose = 0,
  kLeftEyeInner,
  kLeftEye,
  kLeftEyeOuter,
  kRightEyeInner,
  kRightEye,
  kRightEyeOuter,
  kLeftEar,
  kRightEar,
  kMouthLeft,
  kMouthRight,
  kLeftShoulder,
  kRightShoulder,
  kLeftElbow,
  kRightElbow,
  kLeftWrist,
  kRightWrist,
  kLeftPinky,
  kRightPinky,
  kLeftIndex,
  kRightIndex,
  kLeftThumb,
  kRightThumb,
  kLeftHip,
  kRightHip,
  kLeftKnee,
  kRightKnee,
  kLeftAnkle,
  kRightAnkle,
  kLeftHeel,
  kRightHeel,
  kLeftFootIndex,
  kRightFootIndex
};
const char* PoseLandmarkName(int i);

// The 14 joints the paper uses (Table II "3D pose feature", eq. (6)): shoulders, elbows,
// wrists, hips, knees, ankles, eyes — in the column order of the PCNC CSVs (pose_0 .. pose_13).
constexpr int kNumPaperJoints = 14;
// Index into the 33 BlazePose landmarks for paper joint j.
extern const std::array<int, kNumPaperJoints> kPaperJointToLandmark;
const char* PaperJointName(int j);

struct Landmark {
  float u_px = 0, v_px = 0;  // image position in the full frame
  float z_rel = 0;           // depth relative to the hips, same scale as u (MediaPipe's z)
  float visibility = 0;      // probability the landmark is visible (sigmoid), [0,1]
  float presence = 0;        // probability the landmark is inside the crop, [0,1]
};

struct WorldLandmark {
  float x_m = 0, y_m = 0, z_m = 0;  // metres, origin at the hip centre, y down (BlazePose world)
};

struct Pose3D {
  int track_id = -1;         // -1 when not associated with a track
  int detection_index = -1;  // index into FrameResult::detections when made from a detection
  BoxTlwhPx person_box;      // the box the crop was made from
  float pose_score = 0;      // the model's person-presence flag, [0,1]
  std::array<Landmark, kNumPoseLandmarks> image;
  std::array<WorldLandmark, kNumPoseLandmarks> world;
};

// What the scene, feature and intention stages know of one pedestrian track in one frame.
struct PedestrianResult {
  int track_id = -1;
  int64_t t_us = 0;        // the frame's time (the observation these values describe)
  BoxTlwhPx box;           // the track's box
  int pose_index = -1;     // into FrameResult::poses when this frame has a pose for it
  bool pose_held = false;  // the pose columns are the track's last valid pose (no pose now)
  bool has_pose = false;   // the track has had a valid pose (pose columns are meaningful)
  features::FeatureValues features{};   // F_t, PCNC encoding (features/feature_values.h)
  bool in_road = false;                 // foot point inside a road or crosswalk polygon (the state)
  std::optional<cv::Point2d> ground_m;  // foot point on the ground plane (site homography)
  cv::Point2d velocity_mps;             // ground-plane velocity (0 without a homography / history)
  std::optional<double> body_deg, head_deg;  // track-smoothed orientation, paper convention
  std::optional<double> body_deg_frame, head_deg_frame;  // from this frame's pose alone
  cv::Point2d velocity_pxps;       // the track's image velocity (box centre), pixels per second
  bool tentative = false;          // the track is not confirmed yet (near a road or crosswalk)
  std::vector<float> p_cross;      // P(crossing) per horizon (FrameResult::horizons_s), smoothed;
                                   // empty until the track covers the model's context
  std::vector<float> p_cross_raw;  // the same, before smoothing
  std::vector<uint8_t> crossing;   // per horizon, the decision with hysteresis
};

// A vehicle on the ground plane as the warning engine was given it this frame: a camera
// vehicle track (foot point through the homography) or an OBU report (which replaces a camera
// track within the fusion radius).
struct GroundVehicle {
  int64_t id = -1;    // camera: the track id; OBU: an id of its own (>= kObuIdBase)
  std::string label;  // OBU: the station id as sent; camera: ""
  bool from_obu = false;
  int64_t t_us = 0;  // observation time, source clock
  cv::Point2d position_m;
  double speed_mps = 0;  // OBU only (camera: the engine estimates them)
  double heading_compass_deg =
      0;  // OBU only: compass, degrees clockwise from north (y) towards east (x)
  double length_m = 4.5, width_m = 1.8;
  int fused_track_id = -1;             // OBU: the camera track it replaced, -1 when none
  std::optional<Indicator> indicator;  // OBU / CAM: the reported turn indicator, when reported
};
constexpr int64_t kObuIdBase = 1000000000;

// All results for one frame; stages fill their part.
struct FrameResult {
  int64_t frame_index = 0;
  int64_t t_us = 0;     // the frame's source time; every time in the result is on this clock
  int64_t unix_us = 0;  // the frame's UNIX time (Frame::unix_us)
  std::vector<Detection> detections;
  std::vector<Track> tracks;
  std::vector<Pose3D> poses;
  std::vector<PedestrianResult> pedestrians;  // with a site: every reported pedestrian track
  std::vector<double> horizons_s;             // of p_cross (the intention model's)
  std::vector<GroundVehicle> vehicles;        // with a ground plane: what the warning engine saw
  std::vector<WarningEvent> warnings;         // events decided on this frame (new/update/cancel)
  std::vector<WarningEvent> active_warnings;  // every conflict currently issued (for drawing)
};

}  // namespace p2cws::core
