#include "warn/signals.h"

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.h"

namespace p2cws::warn {

const char* SignalStateName(SignalState s) {
  switch (s) {
    case SignalState::kGreen:
      return "green";
    case SignalState::kAmber:
      return "amber";
    default:
      return "red";
  }
}

std::optional<SignalState> ParseSignalState(const std::string& text) {
  if (text == "red") return SignalState::kRed;
  if (text == "amber") return SignalState::kAmber;
  if (text == "green") return SignalState::kGreen;
  return std::nullopt;
}

std::map<int, SignalInput> SignalPlan::StatesAt(double t_s) const {
  std::map<int, SignalInput> out;
  for (const auto& [group, list] : phases) {
    for (size_t i = 0; i < list.size(); ++i) {
      if (list[i].first > t_s + 1e-9) break;
      SignalInput in;
      in.state = list[i].second;
      if (i + 1 < list.size()) {
        in.next_change_us = static_cast<int64_t>(std::llround(list[i + 1].first * 1e6));
      }
      out[group] = in;
    }
  }
  return out;
}

std::vector<int> SignalPlan::Groups() const {
  std::vector<int> g;
  for (const auto& kv : phases) g.push_back(kv.first);
  return g;
}

SignalPlan ParseSignalReplay(const std::string& text, const std::string& name) {
  SignalPlan plan;
  std::istringstream in(text);
  std::string line;
  int number = 0, lines = 0;
  double last_t = -std::numeric_limits<double>::infinity();
  while (std::getline(in, line)) {
    ++number;
    const std::string at = name + ":" + std::to_string(number) + ": ";
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const nlohmann::json::exception& e) {
      throw core::Error(at + "not a JSON object: " + e.what());
    }
    if (!j.is_object()) throw core::Error(at + "not a JSON object");
    for (const auto& kv : j.items()) {
      if (kv.key() != "t_s" && kv.key() != "group" && kv.key() != "state") {
        throw core::Error(at + "unknown key '" + kv.key() + "' (allowed: t_s, group, state)");
      }
    }
    for (const char* k : {"t_s", "group", "state"}) {
      if (!j.contains(k)) throw core::Error(at + "missing key '" + std::string(k) + "'");
    }
    if (!j["t_s"].is_number()) throw core::Error(at + "t_s: expected a number");
    const double t = j["t_s"].get<double>();
    if (!std::isfinite(t) || t < 0) throw core::Error(at + "t_s: must be a finite time >= 0");
    if (t < last_t) {
      throw core::Error(at + "t_s: " + j["t_s"].dump() + " is before the previous line's time");
    }
    if (!j["group"].is_number_integer()) throw core::Error(at + "group: expected an integer");
    const int64_t group = j["group"].get<int64_t>();
    if (group < 0 || group > 255) {
      throw core::Error(at + "group: " + std::to_string(group) +
                        " is outside 0..255 (SignalGroupID)");
    }
    if (!j["state"].is_string()) throw core::Error(at + "state: expected red, amber or green");
    const auto state = ParseSignalState(j["state"].get<std::string>());
    if (!state) {
      throw core::Error(at + "state: '" + j["state"].get<std::string>() +
                        "' is not red, amber or green");
    }
    auto& list = plan.phases[static_cast<int>(group)];
    if (!list.empty() && list.back().first == t) {
      list.back().second = *state;  // a later line at the same time replaces the state
    } else {
      list.emplace_back(t, *state);
    }
    last_t = t;
    ++lines;
  }
  if (lines == 0) throw core::Error(name + ": no signal state in the file");
  return plan;
}

SignalPlan LoadSignalReplay(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw core::Error(path + ": cannot open the signal replay file");
  std::ostringstream s;
  s << f.rdbuf();
  return ParseSignalReplay(s.str(), path);
}

}  // namespace p2cws::warn
