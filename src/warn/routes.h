// Vehicle hypotheses over the lane graph (docs/WARNINGS.md, "Turns and signals").
//
// A route is a sequence of lanes that follow one another through `next`; its centre-lines are
// joined into one polyline (a gap between a lane's end and its successor's start, as between a
// MAPEM's ingress and egress lanes, is bridged by a quadratic curve tangent to both). Each vertex
// of the joined line carries its local radius (the circle through the points curve_probe_m either
// side) and so the comfortable curve speed v_c = sqrt(lateral_accel_mps2 R), needed from
// curve_probe_m before the vertex on (where the curve its probe sees may begin).
//
// At a branch every successor starts a route; a route's probability is 1 / (number of successors)
// at the first branch it takes (later branches are not yet in question) times the likelihood of the
// vehicle's state under it:
//   * speed: the deceleration a_req it needs to reach every curve speed ahead in time
//     (max over vertices of (v^2 - v_c^2) / (2 d), d to where v_c is needed): 1 up to
//     turn_decel_mps2, falling linearly to implausible_likelihood at turn_decel_max_mps2 (a car too
//     fast for the turn is not turning);
//   * the indicator when reported: P(indicator | maneuver) = indicator_hit on the turn's side,
//     indicator_false on the other (and for each side when going straight), the rest for none;
//   * yaw rate |w| >= yaw_rate_min_dps at >= 2 m/s: the turns to that side x yaw_rate_factor;
//   * a significant deceleration: turning routes x decel_turn_factor;
//   * a lateral offset >= lateral_offset_m to one side of the lane: turns to that side x
//     lateral_offset_factor;
// then normalised over the vehicle's routes. The maneuver of a route is its heading change from
// the start of the vehicle's lane to the route's end: left / right from maneuver_turn_deg on, else
// straight.
//
// Pure functions over value types; no I/O.
#pragma once

#include <optional>
#include <vector>

#include "warn/config.h"
#include "warn/kinematics.h"
#include "warn/types.h"

namespace p2cws::warn {

struct Route {
  std::vector<int> lanes;                        // indices into the site's lanes, in driving order
  core::Polyline2d line;                         // the joined centre-line
  std::vector<double> lane_start_s, lane_end_s;  // arc length of each lane's first / last point
  std::vector<double> vertex_s;                  // arc length of each vertex of `line`
  std::vector<double> vertex_vmax;  // curve speed at each vertex (infinity on a straight)
  int branches = 0;                 // branch points the route takes (a lane with >= 2 next)
  double prior = 1;                 // 1 / (number of successors) at the first of them
};

// Joins the lanes (a path through `next`) into a route.
Route BuildRoute(const std::vector<Lane>& lanes, const std::vector<int>& lane_path,
                 const EngineConfig& config);

// Every route from lane `base` through `next` until a lane without successors or until the
// route reaches `min_length_m` past arc length `from_s` of the base lane; at most max_routes
// (depth first, successors in file order).
std::vector<Route> RoutesFrom(const std::vector<Lane>& lanes, int base, double from_s,
                              double min_length_m, const EngineConfig& config,
                              size_t max_routes = 16);

// The signed heading change along the route from arc length s to its end, degrees (> 0 left).
double RouteTurnDeg(const Route& route, double s);
Maneuver ManeuverOf(double turn_deg, const EngineConfig& config);

// What the likelihood uses about the vehicle now.
struct VehicleEvidence {
  double speed_mps = 0;
  double accel_mps2 = 0;               // along-track, after the deadband (0: not significant)
  std::optional<double> yaw_rate_dps;  // > 0 turning left; nullopt below 2 m/s
  double lateral_m = 0;                // offset from the lane centre, > 0 left
  std::optional<Indicator> indicator;
};

// Unnormalised likelihood x prior of one route for a vehicle at arc length s on it.
double RouteWeight(const Route& route, double s, Maneuver maneuver, const VehicleEvidence& ev,
                   const EngineConfig& config);
// The speed factor alone (1, falling to implausible_likelihood), and the deceleration it needs.
double CurveSpeedLikelihood(const Route& route, double s, double speed_mps,
                            const EngineConfig& config, double* a_req_mps2 = nullptr);

// Prediction along a route: like PredictVehicle (constant along-track acceleration, the lateral
// offset kept), but never faster than the route's curve speeds allow when braking at
// turn_decel_mps2 towards them (a turning vehicle slows to its curve speed), regaining speed
// after a curve at most at exit_accel_mps2, and — when stop_s is set — braking at
// signal_decel_mps2 to rest with its centre at stop_s (a stop at a red signal).
constexpr double kExitAccelMps2 = 1.5;
Trajectory PredictVehicleOnRoute(const VehicleMotion& motion, const Route& route,
                                 std::optional<double> stop_s, const EngineConfig& config);

}  // namespace p2cws::warn
