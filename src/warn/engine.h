// The collision-warning engine: who warns whom, when, at what level (docs/WARNINGS.md).
//
// Inputs (per tick, 10-30 Hz): pedestrians and vehicles observed on the site's ground plane
// (metres; warn/types.h), each with its own timestamp and noise; a pedestrian's P(crossing) per
// horizon when the intention model has one; a vehicle's measured speed / heading when it reports
// them itself (OBU). The engine estimates velocities and accelerations itself
// (warn/kinematics.h), predicts every pedestrian-vehicle pair over the horizon, decides conflicts
// and levels (warn/conflict.h), and keeps each conflict's id, level and re-issue schedule.
// Outputs: WarningEvents — new / update (re-issued at reissue_hz and on each level change) /
// cancel — each carrying the conflict id, crosswalk id, both objects, the predicted conflict
// time and point, time to conflict, P(crossing), level and the decision timestamp.
//
//   warn::WarningEngine engine(site, warn::EngineConfig{});   // throws core::Error if invalid
//   for (each frame) {
//     warn::TickInput tick{frame.t_us, pedestrians, vehicles};
//     for (const warn::WarningEvent& e : engine.Process(tick)) publish(e);
//   }
//
// Errors: the constructor throws core::Error for an invalid site or config (naming the lane /
// polygon and the problem). Process never throws for bad data: a non-finite position, a
// timestamp that goes back or lies after the tick, a probability outside [0, 1] is counted in
// stats() and skipped. Deterministic: the same ticks give the same events. One thread at a time.
#pragma once

#include <cstdint>
#include <limits>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "warn/config.h"
#include "warn/conflict.h"
#include "warn/kinematics.h"
#include "warn/types.h"

namespace p2cws::warn {

struct EngineStats {
  int64_t ticks = 0;
  int64_t rejected_ticks = 0;  // tick time before the previous tick
  int64_t observations = 0;
  int64_t rejected_observations = 0;
  int64_t pairs_assessed = 0;
  int64_t events_new = 0, events_update = 0, events_cancel = 0;
};

// Throws core::Error naming the element (e.g. "site.lanes[1] 'eastbound'") when a polygon is not
// simple, a centre-line has fewer than 2 distinct points, a width is not positive, ids repeat.
void ValidateSiteGeometry(const SiteGeometry& site, const std::string& where);

// The lane graph and signal keys of a site (core/lane_graph.h's rules; a stop line of two
// distinct finite points; a signal group in 0..255 and, when site.signal_groups is set, one of
// them): the first problem as the key path ("lanes[1].next[0]", "crosswalks[0].signal_group")
// and what is wrong, for loaders that name the line; nullopt when valid. ValidateSiteGeometry
// applies it too.
struct SiteProblem {
  std::string key, what;
};
std::optional<SiteProblem> FindLaneGraphProblem(const SiteGeometry& site);

class WarningEngine {
 public:
  explicit WarningEngine(SiteGeometry site, EngineConfig config = {});

  // Ingests the tick's observations, decides at tick.t_us, returns the events of this tick
  // (at most one per conflict, ordered by conflict id).
  std::vector<WarningEvent> Process(const TickInput& tick);

  // The latest event of every conflict currently issued (for drawing and dashboards).
  std::vector<WarningEvent> ActiveConflicts() const;

  const EngineStats& stats() const { return stats_; }
  const EngineConfig& config() const { return config_; }
  const SiteGeometry& site() const { return site_; }

 private:
  struct Pedestrian {
    KinematicFilter filter;
    int64_t last_t_us = 0;
    std::optional<double> p_cross;
    bool tentative = false;  // the latest observation's
  };
  struct Vehicle {
    KinematicFilter filter;
    int64_t last_t_us = 0;
    double length_m = 0, width_m = 0;
    int lane = -1;
    std::optional<cv::Point2d> heading;    // last known direction of travel
    std::optional<Indicator> indicator{};  // as of the latest observation (nullopt: unreported)
  };
  // One vehicle prediction hypothesis (a route of the lane graph, or the single lane / heading).
  struct VehicleHypothesis {
    Trajectory trajectory;
    Maneuver maneuver = Maneuver::kStraight;
    double p = 1;
    double speed_mps = 0;  // along the hypothesis' direction now (the level's v)
    bool runner = false;   // facing red and unable to stop before the stop line
  };
  struct PairState {
    uint64_t id = 0;
    bool active = false;
    int onset = 0;
    Level level = Level::kNone;
    int64_t next_issue_us = 0;
    int64_t clear_since_us = -1;
    int64_t lower_since_us = -1;
    WarningEvent last;
  };
  using PairKey = std::pair<int64_t, int64_t>;  // (pedestrian id, vehicle id)
  struct VehiclePrediction {
    KinematicFilter::Estimate est;
    double speed_mps = 0;  // along the lane / heading
    bool moving = false;   // ready, with a direction, at least min_vehicle_speed_mps
    std::vector<VehicleHypothesis> hypotheses;  // probability >= maneuver_p_min, most likely first
    double length_m = 0, width_m = 0;
  };
  // What one tick says about one pair (the most severe pedestrian hypothesis).
  struct Decision {
    PairAssessment a;
    PedestrianHypothesis hypothesis = PedestrianHypothesis::kMoving;
    KinematicFilter::Estimate ped, veh;
    std::optional<double> p_cross;
    bool tentative = false;  // the pedestrian's track is unconfirmed
    double speed_mps = 0;
    Maneuver maneuver = Maneuver::kStraight;
    double maneuver_p = 1;
    bool runner = false;           // the deciding vehicle hypothesis runs a red
    bool runner_on_green = false;  // ... through a crosswalk whose pedestrians have green
  };
  // One prediction hypothesis of a pedestrian.
  struct PedestrianPrediction {
    PedestrianHypothesis hypothesis;
    Trajectory trajectory;
  };

  // The steps of Process().
  void IngestAll(const TickInput& tick);
  void DropLost(int64_t t_us, std::vector<WarningEvent>* events);
  std::map<int64_t, VehiclePrediction> PredictVehicles(int64_t t_us);
  std::map<PairKey, Decision> AssessPairs(int64_t t_us,
                                          const std::map<int64_t, VehiclePrediction>& vehicles);
  // `d` is null when the pair was not assessed this tick (an object not ready or not moving).
  void Decide(const PairKey& key, const Decision* d, int64_t t_us,
              std::vector<WarningEvent>* events);
  void Ingest(const PedestrianObservation& o, int64_t tick_us);
  void Ingest(const VehicleObservation& o, int64_t tick_us);
  std::vector<PedestrianPrediction> PredictPedestrianHypotheses(const Pedestrian& p,
                                                                int64_t t_us) const;
  std::vector<VehicleHypothesis> LaneHypotheses(const Vehicle& v, const VehicleMotion& m,
                                                const KinematicFilter::Estimate& est) const;
  void UpdateSignals(const TickInput& tick);
  // The known state of a group (nullopt: no such group / unknown now).
  std::optional<SignalState> SignalOf(const std::optional<int>& group) const;
  int NearestCrosswalk(const cv::Point2d& p) const;  // within crosswalk_near_m, else -1
  std::optional<cv::Point2d> StartDirection(const cv::Point2d& p) const;
  bool OnRoad(const cv::Point2d& p) const;
  // Off every road and crosswalk: the unit direction to the nearest one; nullopt on them or
  // when the site has none.
  std::optional<cv::Point2d> ApproachNormal(const cv::Point2d& p) const;
  std::string CrosswalkAt(const cv::Point2d& p) const;
  cv::Matx22d PositionCov(double sigma_m, const std::optional<cv::Matx22d>& cov) const;

  SiteGeometry site_;
  EngineConfig config_;
  std::vector<cv::Point2d> crosswalk_axis_;  // unit crossing direction of each crosswalk
  bool lane_graph_ = false;  // some lane has `next` or a signal group: routes are predicted
  std::vector<std::vector<int>> predecessors_;  // per lane, the lanes whose `next` names it
  std::map<int, SignalInput> signals_;          // this tick's signal states
  std::map<int, int64_t> green_since_us_;       // when a group last turned green (seen change)
  std::map<int, int64_t> amber_since_us_;       // when a group last turned amber (seen change)
  std::map<int64_t, Pedestrian> pedestrians_;
  std::map<int64_t, Vehicle> vehicles_;
  std::map<PairKey, PairState> pairs_;
  uint64_t next_conflict_id_ = 1;
  int64_t last_tick_us_ = std::numeric_limits<int64_t>::min();
  EngineStats stats_;
};

}  // namespace p2cws::warn
