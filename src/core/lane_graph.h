// The lane graph's consistency rules, shared by the site-file parser (src/site) and the warning
// engine's site (src/warn): one place, so that a site file and a scenario reject the same graphs.
//
// A lane graph is a set of directed lanes, each with the ids of the lanes a vehicle may continue
// into at its end (`next`). It is valid when every `next` names a lane of the graph, no lane
// names itself or one lane twice, no chain of `next` leads back to a lane it left (a cycle: the
// prediction follows `next` without bound otherwise), and every successor starts within
// kMaxSuccessorGapM of its predecessor's end (a larger gap is a wrong id, not a junction; a gap
// up to that size is bridged by the prediction with a curve through the junction box, as a
// MAPEM's ingress lane and its egress lane across the intersection need).
//
//   std::optional<core::LaneGraphProblem> p = core::CheckLaneGraph(nodes);
//   if (p) throw core::Error(file + ": lanes[" + std::to_string(p->lane) + "]." + p->key + ...);
#pragma once

#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <vector>

namespace p2cws::core {

// 40 m: across the widest urban junction box (two 4-lane roads with turn bays and medians).
constexpr double kMaxSuccessorGapM = 40.0;

struct LaneGraphNode {
  std::string id;
  std::vector<std::string> next;
  cv::Point2d start_m, end_m;  // first and last centre-line point, site metres
};

struct LaneGraphProblem {
  size_t lane = 0;   // index of the offending lane
  std::string key;   // "next[2]" or "next"
  std::string what;  // the problem, naming the ids
};

// The first problem found (lanes in order, then their `next` in order), nullopt when valid.
std::optional<LaneGraphProblem> CheckLaneGraph(const std::vector<LaneGraphNode>& lanes);

}  // namespace p2cws::core
