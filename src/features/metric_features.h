// The `metric` feature mode: the paper's features as its equations mean them (Sec. IV-D, V),
// in metres and seconds. Models for a site are trained in this mode on that site's own
// extracted data (`p2cws extract --features metric`); the PCNC-trained models need the `pcnc`
// mode (pcnc_features.h) instead. docs/FEATURES.md compares the two.
//
//   position   the foot point (bottom centre of the box) on the ground plane through the site
//              homography; without one, distances come from eq. (5) with Table I heights:
//              d = 1/2 (H1/h1 + H2/h2) |(u1, v1) - (u2, v2)|
//   speed      eq. (7): |l_t2 - l_t1| / dt over dt >= min_speed_dt_s (0.5 s); 0 until the track
//              has that much history (without a homography, pixels x H / h)
//   group      other pedestrians inside the group circle (5 m diameter: radius 2.5 m)
//   vehicle    the closest *approaching* vehicle (distance decreasing, Sec. V-B), measured to
//              its front-middle point (the bottom edge's end in its direction of motion);
//              angle eq. (8) between the body orientation (eq. 4, from the pose; the motion
//              direction without one) and the vehicle's direction; speed eq. (9)
//   crosswalk  the nearest entrance *midpoint*; angle between the body orientation and the
//              entrance line
//   location   majority ADE20K label of the 8 neighbours of each toe (16 samples, Sec. V-C)
//   crossing   the foot point inside a road or crosswalk polygon (the run-time state estimate)
//
// Contract: Process() once per frame in time order; per-track history inside until Forget().
#pragma once

#include <deque>
#include <opencv2/core/types.hpp>
#include <optional>
#include <unordered_map>
#include <vector>

#include "core/types.h"
#include "features/feature_values.h"
#include "features/knowledge_base.h"
#include "site/site.h"

namespace p2cws::features {

struct MetricConfig {
  double min_speed_dt_s = 0.5;         // eq. (7): dt >= 0.5 s for a stable speed
  double history_s = 2.0;              // motion history kept per track
  double min_vehicle_speed_mps = 0.5;  // below this a vehicle is standing: not approaching
};

struct MetricPedestrian {
  int track_id = -1;
  core::BoxTlwhPx box;
  const core::Pose3D* pose = nullptr;  // optional; must outlive Process()
};
struct MetricVehicle {
  int track_id = -1;
  core::ObjectClass cls = core::ObjectClass::kCar;
  core::BoxTlwhPx box;
};
struct MetricFrame {
  int64_t frame = 0;
  int64_t t_us = 0;
  std::vector<MetricPedestrian> pedestrians;
  std::vector<MetricVehicle> vehicles;
};

struct MetricResult {
  features::PedestrianMeasurement m;    // pose values are not filled here (PoseFeatureValues)
  std::optional<cv::Point2d> ground_m;  // foot point on the ground plane (with a homography)
  cv::Point2d velocity;                 // m/s on the ground (px/s without a homography)
  bool in_road = false;
  int vehicle_id = -1;  // the closest approaching vehicle, -1 when none
};

// The foot point of a box (bottom centre), image pixels.
cv::Point2d FootPointPx(const core::BoxTlwhPx& box);

// Majority label of the 8 neighbours of each point (the paper's 16 samples for two toes); ties
// to the smallest index; -1 when no sample is inside the image.
int ToeLocation(const site::Site& site, const std::vector<cv::Point2d>& points_px);

class MetricExtractor {
 public:
  MetricExtractor(const site::Site& site, MetricConfig config = {});
  void Process(const MetricFrame& frame, std::vector<MetricResult>* out);
  void Forget(int track_id);

 private:
  struct Sample {
    int64_t t_us;
    cv::Point2d pos;  // ground metres, or image pixels without a homography
    double h_px;
  };
  struct History {
    std::deque<Sample> samples;
  };
  // Position used for motion: ground foot point, or the pixel box centre.
  cv::Point2d MotionPosition(const core::BoxTlwhPx& box) const;
  // Velocity over >= min_speed_dt_s (m/s or px/s); false when the history is shorter.
  bool Velocity(const History& h, cv::Point2d* v) const;
  void Push(History* h, const Sample& s) const;

  // One track's motion in the current frame.
  struct Moving {
    cv::Point2d pos, vel;  // metres and m/s (ground), or pixels and px/s
    cv::Point2d vel_px;    // image velocity, px/s (for the front of a vehicle)
    bool has_vel = false;
  };
  // Adds the box's position at t_us to the track's history; its position and velocity now.
  Moving UpdateMotion(std::unordered_map<int, History>* tracks, int id, const core::BoxTlwhPx& box,
                      int64_t t_us);
  // A direction given in image pixels at an image point, as a direction in the position frame.
  cv::Point2d ImageDirToFrame(const cv::Point2d& at_px, const cv::Point2d& dir_px) const;
  // The features of pedestrian i of the frame (ped, veh: UpdateMotion of every track).
  void PedestrianFeatures(const MetricFrame& f, const std::vector<Moving>& veh,
                          const std::vector<Moving>& ped, size_t i, MetricResult* r) const;
  // Other pedestrians within the circle of group_diameter_m around pedestrian i.
  int GroupSize(const MetricFrame& f, const std::vector<Moving>& ped, size_t i) const;
  // Body direction in the position frame: eq. (4) from the pose, else the motion direction.
  std::optional<cv::Point2d> BodyDirection(const MetricPedestrian& p, const cv::Point2d& foot,
                                           const Moving& m) const;
  // Closest approaching vehicle (Sec. V-B, eq. 8), to its front-middle point: distance, speed,
  // v2p_cos, vehicle_id. Needs r->ground_m with a homography.
  void ClosestApproachingVehicle(const MetricFrame& f, const std::vector<Moving>& veh,
                                 const MetricPedestrian& p, const Moving& me,
                                 const std::optional<cv::Point2d>& body, MetricResult* r) const;
  // Nearest crosswalk entrance midpoint: distance and crosswalk_cos. Needs r->ground_m with a
  // homography.
  void NearestCrosswalk(const MetricPedestrian& p, const std::optional<cv::Point2d>& body,
                        MetricResult* r) const;
  // Location semantics under the toes (box bottom corners without a pose); the crossing state.
  void Location(const MetricPedestrian& p, MetricResult* r) const;

  const site::Site& site_;
  MetricConfig config_;
  std::unordered_map<int, History> peds_, vehicles_;
};

}  // namespace p2cws::features
