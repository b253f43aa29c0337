// Conflict scenarios for the warning engine's bench (docs/WARNINGS.md, "Scenario bench"): the YAML
// file format and its loader. This is a boundary parser (it reads files); the engine itself does no
// I/O.
//
//   name: CPNA-25 50 km/h            # free text (required)
//   description: ...                 # optional; the physics behind the expectation
//   rate_hz: 15                      # observation rate fed to the engine (required)
//   noise_m: 0.0                     # Gaussian sigma added to every observed position (default 0)
//   seed: 7                          # of that noise (default 1)
//   site:                            # metres, x east, y north (warn::SiteGeometry)
//     crosswalks: [{id: cw1, polygon_m: [[x, y], ...]}]
//     roads: [{id: road, polygon_m: [[x, y], ...]}]
//     lanes: [{id: eastbound, centerline_m: [[x, y], ...], width_m: 3.5}]   # driving direction
//       # optional per lane: next: [ids] (successors at its end), signal_group: 1,
//       # stop_line_m: [[x, y], [x, y]]; per crosswalk: signal_group: 3 (its pedestrian signal)
//   signals:                         # optional: the signal plan (states from t_s on)
//     - {group: 1, phases: [[0.0, green], [9.0, amber], [12.0, red]]}
//   pedestrians:
//     - id: 1
//       path: [[t_s, x_m, y_m], ...]  # linear in between; observed only from first to last time
//       p_cross: [[t_s, p], ...]      # optional: intention model output, held from each time on
//   vehicles:
//     - id: 1
//       path: [[t_s, x_m, y_m], ...]
//       length_m: 4.5                 # optional (4.5 x 1.8 default)
//       width_m: 1.8
//       indicator: left               # optional: left | right | none (reported all along)
//   expect:
//     warn: true                      # false: no pair may reach level warning
//     pedestrian: 1                   # required when warn is true
//     vehicle: 1
//     by_s: 5.06                      # first warning (warning or imminent) at or before this
//     conflict_s: 6.98                # optional, informational: when they would collide
//
// Errors: core::Error "<file>: <key path> (line N): <problem>" for a missing or unknown key, a
// wrong type, a non-finite number, a path whose time does not increase or that implies a speed
// above max_pedestrian_speed_mps / max_vehicle_speed_mps, an unknown id in `expect`, a lane graph
// problem (an unknown lane in `next`, a cycle, a successor far from the lane's end:
// core/lane_graph.h), a signal group a lane or crosswalk uses that `signals` does not define, a
// phase time that does not increase, a state other than red / amber / green.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "warn/signals.h"
#include "warn/types.h"

namespace YAML {
class Node;
}

namespace p2cws::warn {

struct PathPoint {
  double t_s = 0;
  cv::Point2d position_m;
};

struct ScenarioPedestrian {
  int64_t id = -1;
  std::vector<PathPoint> path;
  std::vector<std::pair<double, double>> p_cross;  // (t_s, p), increasing t_s
};

struct ScenarioVehicle {
  int64_t id = -1;
  std::vector<PathPoint> path;
  std::optional<double> length_m, width_m;
  std::optional<Indicator> indicator;
};

struct ScenarioExpect {
  bool warn = false;
  std::optional<int64_t> pedestrian, vehicle;
  std::optional<double> by_s, conflict_s;
};

struct Scenario {
  std::string file;  // as given to the loader
  std::string name, description;
  double rate_hz = 15;
  double noise_m = 0;
  uint64_t seed = 1;
  SiteGeometry site;
  std::vector<ScenarioPedestrian> pedestrians;
  std::vector<ScenarioVehicle> vehicles;
  SignalPlan signals;  // empty: no signals
  ScenarioExpect expect;
};

// Plausibility limits of a scripted path (the fastest sprinters reach ~12 m/s; 70 m/s is
// 252 km/h): a faster segment is a typo in the file, not a scenario.
constexpr double kMaxPedestrianSpeedMps = 12.0;
constexpr double kMaxVehicleSpeedMps = 70.0;

Scenario LoadScenario(const std::string& path);
// `file` names the source in messages.
Scenario ParseScenario(const YAML::Node& root, const std::string& file);

// Linear interpolation of a path at t_s; nullopt outside [first, last] time.
std::optional<cv::Point2d> PathPosition(const std::vector<PathPoint>& path, double t_s);

}  // namespace p2cws::warn
