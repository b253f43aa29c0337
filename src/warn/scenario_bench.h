// The scenario bench (docs/WARNINGS.md, "Scenario bench"): plays scenario files through the warning
// engine and scores them against their expectations.
//
// Playback: ticks at rate_hz from the earliest path time to 1 s past the latest (plus
// lost_after_s, so that the engine's cancels are seen); at each tick every object whose path
// covers the time is observed at its interpolated position plus Gaussian noise of sigma noise_m
// (std::mt19937_64 seeded with `seed` and the Box-Muller transform below: the same numbers on
// every standard library), in file order (pedestrians, then vehicles; x then y). P(crossing) is
// given with horizon p_cross_horizon_s from its first time on.
//
// Scoring:
//   warn: true   pass when the first warning (level warning or imminent) for the expected pair
//                comes at or before by_s; lead = conflict_s - that time.
//   warn: false  pass when no pair reaches level warning (advisories are allowed).
//   sensitivity = passed / all warn: true scenarios, specificity = passed / all warn: false
//   scenarios; median_lead_s over the passed warn: true scenarios that give conflict_s. A file
//   that fails to load is an error: it fails and counts in neither rate.
//
//   warn::BenchReport r = warn::RunScenarioDir("tests/scenarios");
//   std::cout << warn::FormatBenchTable(r);       // or BenchReportJson(r).dump(2)
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "warn/config.h"
#include "warn/scenario.h"
#include "warn/types.h"

namespace p2cws::warn {

// ln(x) for a finite x > 0 from + - * / and frexp only: x = m 2^e with m in [sqrt(1/2), sqrt(2)),
// ln m = 2 atanh((m - 1) / (m + 1)) by its series to 1e-17. Within 2 ulp of std::log; the same
// bits on every IEEE-754 machine compiled without FMA contraction (-ffp-contract=off). NaN for
// x <= 0, NaN or infinite x.
double ExactLog(double x);

// Standard normal deviates from a 64-bit Mersenne Twister by Marsaglia's polar method (Marsaglia &
// Bray 1964), so results do not depend on std::normal_distribution's implementation. Only IEEE-754
// operations that are correctly rounded everywhere (+ - * / sqrt, and frexp) are used: the
// logarithm is ExactLog below, not libm's, whose last bit differs between glibc on x86-64 and on
// aarch64. The same seed gives the same deviates, bit for bit, on every machine (the scenarios'
// goldens hold on arm64; docs/INSTALL.md).
class GaussianNoise {
 public:
  explicit GaussianNoise(uint64_t seed) : rng_(seed) {}
  double Next();
  // Two deviates as a 2-D offset. y is drawn first: that is the order in which GCC on x86-64
  // evaluated the arguments of the `cv::Point2d(Next(), Next())` this replaces (C++ leaves the
  // order unspecified; GCC on aarch64 goes left to right, which gave arm64 other noise), kept so
  // that the recorded scenario results stand.
  cv::Point2d NextPoint() {
    const double y = Next();
    const double x = Next();
    return {x, y};
  }

 private:
  double Uniform();  // in [0, 1)
  std::mt19937_64 rng_;
  bool has_spare_ = false;
  double spare_ = 0;
};

struct FirstWarning {
  int64_t pedestrian = -1, vehicle = -1;
  Level level = Level::kNone;
  double t_s = 0;  // scenario time
};

struct ScenarioResult {
  std::string file;  // file name (without the directory)
  std::string name;
  bool pass = false;
  std::string error;  // non-empty: the file could not be loaded
  ScenarioExpect expect;
  // For warn: true the expected pair's first warning; for warn: false the first warning of any
  // pair (a false alarm).
  std::optional<double> warning_s;
  std::optional<double> lead_s;
  Level max_level = Level::kNone;            // of the expected pair (warn: false: of any pair)
  std::vector<FirstWarning> first_warnings;  // first time each (pedestrian, vehicle, level)
  std::vector<WarningEvent> events;          // everything the engine emitted
  std::string outcome;                       // "ok", "late", "missed", "false warning", "error"
};

struct BenchReport {
  std::vector<ScenarioResult> results;
  std::optional<double> sensitivity, specificity, median_lead_s;
  int passed = 0, failed = 0, errors = 0;
};

// `on_tick` (optional) sees every tick's input and the events it produced (e.g. to publish them
// as V2X messages).
using TickObserver = std::function<void(const TickInput&, const std::vector<WarningEvent>&)>;
ScenarioResult RunScenario(const Scenario& scenario, const EngineConfig& config = {},
                           const TickObserver& on_tick = {});
// Every *.yaml in `dir` (sorted by name); a file that does not load becomes an error result and
// the others still run. Throws core::Error when `dir` is not a readable directory or has no
// *.yaml file.
BenchReport RunScenarioDir(const std::string& dir, const EngineConfig& config = {});
// Scores already-run results (used by RunScenarioDir).
BenchReport Summarise(std::vector<ScenarioResult> results);

// A fixed-width table: file, expected, first warning, lead, the levels issued (in order), pass;
// then the rates.
std::string FormatBenchTable(const BenchReport& report);
// {"scenarios": [{"file", "name", "pass", "first_warning": [{"pedestrian", "vehicle", "level",
//  "t_s"}], ...}], "sensitivity", "specificity", "median_lead_s"} (docs/WARNINGS.md's shape; each
//  scenario
// also has "expect", "warning_s", "lead_s", "max_level", "outcome" and "error" when it failed).
nlohmann::json BenchReportJson(const BenchReport& report);

}  // namespace p2cws::warn
