#include "core/lane_graph.h"

#include <cmath>
#include <map>
#include <sstream>

namespace p2cws::core {

std::optional<LaneGraphProblem> CheckLaneGraph(const std::vector<LaneGraphNode>& lanes) {
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < lanes.size(); ++i) index.emplace(lanes[i].id, i);
  for (size_t i = 0; i < lanes.size(); ++i) {
    const LaneGraphNode& l = lanes[i];
    for (size_t k = 0; k < l.next.size(); ++k) {
      const std::string key = "next[" + std::to_string(k) + "]";
      const std::string& n = l.next[k];
      const auto it = index.find(n);
      if (it == index.end()) {
        return LaneGraphProblem{i, key, "lane '" + l.id + "': no lane '" + n + "' in the site"};
      }
      if (n == l.id) return LaneGraphProblem{i, key, "lane '" + l.id + "' names itself"};
      for (size_t j = 0; j < k; ++j) {
        if (l.next[j] == n) {
          return LaneGraphProblem{i, key, "lane '" + l.id + "' names '" + n + "' twice"};
        }
      }
      const cv::Point2d d = lanes[it->second].start_m - l.end_m;
      const double gap = std::hypot(d.x, d.y);
      if (gap > kMaxSuccessorGapM) {
        std::ostringstream s;
        s << "lane '" << n << "' starts " << gap << " m from the end of lane '" << l.id
          << "' (at most " << kMaxSuccessorGapM << " m: a successor continues the lane)";
        return LaneGraphProblem{i, key, s.str()};
      }
    }
  }
  // Cycles: depth-first search, colouring lanes on the current path.
  std::vector<int> colour(lanes.size(), 0);  // 0 new, 1 on the path, 2 done
  std::vector<size_t> path;
  std::optional<LaneGraphProblem> found;
  auto visit = [&](auto&& self, size_t i) -> void {
    colour[i] = 1;
    path.push_back(i);
    for (size_t k = 0; k < lanes[i].next.size(); ++k) {
      if (found) return;
      const size_t j = index.at(lanes[i].next[k]);
      if (colour[j] == 1) {
        std::string chain;
        bool on = false;
        for (size_t p : path) {
          on = on || p == j;
          if (on) chain += "'" + lanes[p].id + "' -> ";
        }
        chain += "'" + lanes[j].id + "'";
        found = LaneGraphProblem{i, "next[" + std::to_string(k) + "]",
                                 "the lanes form a cycle: " + chain};
        return;
      }
      if (colour[j] == 0) self(self, j);
    }
    path.pop_back();
    colour[i] = 2;
  };
  for (size_t i = 0; i < lanes.size() && !found; ++i) {
    if (colour[i] == 0) visit(visit, i);
  }
  return found;
}

}  // namespace p2cws::core
