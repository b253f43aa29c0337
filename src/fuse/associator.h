// Cross-camera association on the ground plane (docs/SITE.md "Several cameras", issue 21's
// fusion stage): the tracks of several cameras of one intersection become intersection-wide
// objects with ids that are stable while any camera sees the object.
//
// Contract
//   Inputs : per time step, every camera's confirmed tracks as ground-plane observations (site
//            metres, with each camera's ground-plane uncertainty: far from a camera one pixel is
//            many centimetres, GroundSigmaM), in any order.
//   Outputs: the fused objects of that step: id, class group, inverse-variance position and
//            velocity, and the camera tracks that make it up.
//   Policy : a (camera, track) keeps its fused object while their positions agree; a new
//            (camera, track) joins the fused object it is closest to within the gate (normalised
//            distance <= gate_sigma, distance <= max_gate_m, velocities within
//            velocity_gate_mps) that no other track of the same camera holds this step, else it
//            starts one together with the closest gated new track of another camera, else alone.
//            A track that disagrees with the rest of its object for split_after_steps steps in
//            a row leaves it; two objects made of different cameras that agree (the same gate)
//            for merge_after_steps steps in a row become one, the older id staying (a person
//            first seen at a crop's edge, where the cut box puts the foot point metres off,
//            starts an object of its own and would otherwise stay two). Objects no camera has
//            seen for stale_s are dropped.
//            Persons and vehicles (car, bus, truck, cyclist) are never associated with each other.
//   Threads: one Associator per intersection, called from one thread.
#pragma once

#include <cstdint>
#include <map>
#include <opencv2/core/types.hpp>
#include <string>
#include <utility>
#include <vector>

#include "core/types.h"
#include "site/site.h"

namespace p2cws::fuse {

struct Observation {
  std::string camera;
  int64_t track_id = -1;
  core::ObjectClass cls = core::ObjectClass::kPerson;
  cv::Point2d ground_m;
  cv::Point2d velocity_mps;
  bool has_velocity = false;
  double sigma_m = 0.3;  // 1-sigma ground position uncertainty of this camera here, metres
  core::BoxTlwhPx box;   // in the camera's pixels (passed through for outputs)
};

struct Member {
  std::string camera;
  int64_t track_id = -1;
  core::BoxTlwhPx box;
};

struct FusedObject {
  int64_t id = -1;
  core::ObjectClass cls = core::ObjectClass::kPerson;  // of the most certain member
  cv::Point2d ground_m, velocity_mps;
  bool has_velocity = false;
  double sigma_m = 0;
  std::vector<Member> members;  // sorted by camera id
};

struct AssociatorConfig {
  double gate_sigma = 3.0;         // normalised distance d / sqrt(s1² + s2²)
  double max_gate_m = 2.5;         // never further apart than this, whatever the uncertainty
  double velocity_gate_mps = 1.5;  // when both have a velocity
  int split_after_steps = 5;       // consecutive disagreeing steps before a track leaves
  int merge_after_steps = 1;       // consecutive agreeing steps before two objects merge
  double stale_s = 2.0;            // an object nobody sees for this long is dropped
};

class Associator {
 public:
  explicit Associator(AssociatorConfig config = {});
  // One time step (t_s increasing); returns the fused objects seen in it, sorted by id.
  std::vector<FusedObject> Update(double t_s, const std::vector<Observation>& observations);
  int64_t NextId() const { return next_id_; }

 private:
  struct Track {
    int64_t fused_id = -1;
    int disagree_steps = 0;
    double last_seen_s = 0;
  };
  struct Object {
    core::ObjectClass cls = core::ObjectClass::kPerson;
    cv::Point2d ground_m, velocity_mps;
    bool has_velocity = false;
    double sigma_m = 0;
    double last_seen_s = 0;
  };
  using TrackKey = std::pair<std::string, int64_t>;

  bool Gated(const Observation& o, const cv::Point2d& pos_m, double sigma_m,
             const cv::Point2d& vel_mps, bool has_vel, double* cost) const;

  AssociatorConfig config_;
  std::map<TrackKey, Track> tracks_;
  std::map<int64_t, Object> objects_;
  std::map<std::pair<int64_t, int64_t>, int> agree_steps_;  // (older, younger) object ids
  int64_t next_id_ = 1;
};

// 1-sigma ground uncertainty of a foot point at image pixel `px` for a pixel uncertainty
// `sigma_px`: sigma_px times the largest singular value of the homography's Jacobian there
// (metres per pixel in the worst direction).
double GroundSigmaM(const site::GroundPlane& g, const cv::Point2d& px, double sigma_px);

// Persons (kPerson) and vehicles (every other class) are separate groups.
bool SameGroup(core::ObjectClass a, core::ObjectClass b);

}  // namespace p2cws::fuse
