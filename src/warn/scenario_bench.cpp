#include "warn/scenario_bench.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "core/error.h"
#include "warn/engine.h"

namespace p2cws::warn {
namespace {

constexpr double kTimeEps = 1e-6;  // seconds: tolerance of by_s comparisons (tick rounding)

int64_t ToUs(double t_s) { return static_cast<int64_t>(std::llround(t_s * 1e6)); }

std::optional<double> PCrossAt(const ScenarioPedestrian& p, double t_s) {
  std::optional<double> v;
  for (const auto& [t, prob] : p.p_cross) {
    if (t <= t_s + 1e-9) v = prob;
  }
  return v;
}

std::optional<double> Median(std::vector<double> v) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

nlohmann::json Opt(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::string Fixed(const std::optional<double>& v, int decimals = 2) {
  if (!v) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(decimals) << *v;
  return s.str();
}

// The levels the scored pair went through, in the order they were first issued
// ("advisory>warning>imminent"); "none" when nothing was issued.
std::string LevelSequence(const ScenarioResult& r) {
  std::string seq;
  Level seen = Level::kNone;
  for (const FirstWarning& f : r.first_warnings) {
    const bool scored =
        !r.expect.warn || (f.pedestrian == *r.expect.pedestrian && f.vehicle == *r.expect.vehicle);
    if (!scored || f.level <= seen) continue;
    seen = f.level;
    seq += std::string(seq.empty() ? "" : ">") + LevelName(f.level);
  }
  return seq.empty() ? "none" : seq;
}

std::string Expected(const ScenarioResult& r) {
  if (!r.error.empty()) return "-";
  if (!r.expect.warn) return "no warning";
  return "warn " + std::to_string(*r.expect.pedestrian) + "/" + std::to_string(*r.expect.vehicle) +
         " by " + Fixed(r.expect.by_s);
}

}  // namespace

double ExactLog(double x) {
  if (!(x > 0) || !std::isfinite(x)) return std::numeric_limits<double>::quiet_NaN();
  constexpr double kLn2 = 0.693147180559945309417;
  constexpr double kSqrtHalf = 0.707106781186547524401;
  int e = 0;
  double m = std::frexp(x, &e);  // exact: x = m 2^e, m in [0.5, 1)
  if (m < kSqrtHalf) {
    m *= 2;  // exact
    --e;
  }
  const double s = (m - 1) / (m + 1);  // |s| <= 0.1716, s^2 <= 0.0295
  const double s2 = s * s;
  // sum_k s2^k / (2k + 1) by Horner; the k = 12 term is below 1e-19.
  double p = 1.0 / 25;
  for (int k = 11; k >= 0; --k) p = p * s2 + 1.0 / (2 * k + 1);
  return static_cast<double>(e) * kLn2 + 2 * s * p;
}

double GaussianNoise::Uniform() {
  // 53 random bits -> [0, 1), exactly.
  return static_cast<double>(rng_() >> 11) * (1.0 / 9007199254740992.0);
}

double GaussianNoise::Next() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  // A point uniform in the unit disc (rejection: 21.5 % of pairs), then its radius mapped so that
  // both coordinates are independent standard normals.
  double u = 0, v = 0, s = 0;
  do {
    u = 2 * Uniform() - 1;
    v = 2 * Uniform() - 1;
    s = u * u + v * v;
  } while (s >= 1 || s == 0);
  const double f = std::sqrt(-2 * ExactLog(s) / s);
  spare_ = v * f;
  has_spare_ = true;
  return u * f;
}

ScenarioResult RunScenario(const Scenario& sc, const EngineConfig& config,
                           const TickObserver& on_tick) {
  ScenarioResult res;
  res.file = std::filesystem::path(sc.file).filename().string();
  res.name = sc.name;
  res.expect = sc.expect;

  WarningEngine engine(sc.site, config);
  GaussianNoise noise(sc.seed);
  double t0 = std::numeric_limits<double>::infinity(), t1 = -t0;
  for (const auto& p : sc.pedestrians) {
    t0 = std::min(t0, p.path.front().t_s);
    t1 = std::max(t1, p.path.back().t_s);
  }
  for (const auto& v : sc.vehicles) {
    t0 = std::min(t0, v.path.front().t_s);
    t1 = std::max(t1, v.path.back().t_s);
  }
  if (!std::isfinite(t0)) t0 = t1 = 0;
  const double t_end = t1 + config.lost_after_s + 1.0;
  const double dt = 1.0 / sc.rate_hz;
  std::map<std::tuple<int64_t, int64_t, int>, double> first;  // (ped, veh, level) -> t_s
  for (int64_t k = 0;; ++k) {
    const double t = t0 + k * dt;
    if (t > t_end + kTimeEps) break;
    TickInput tick;
    tick.t_us = ToUs(t);
    tick.signals = sc.signals.StatesAt(t);
    for (const auto& p : sc.pedestrians) {
      const auto pos = PathPosition(p.path, t);
      if (!pos) continue;
      PedestrianObservation o;
      o.id = p.id;
      o.t_us = tick.t_us;
      o.position_m = *pos;
      if (sc.noise_m > 0) o.position_m += sc.noise_m * noise.NextPoint();
      o.sigma_m = sc.noise_m;
      if (const auto pc = PCrossAt(p, t)) o.p_cross = {{config.p_cross_horizon_s, *pc}};
      tick.pedestrians.push_back(o);
    }
    for (const auto& v : sc.vehicles) {
      const auto pos = PathPosition(v.path, t);
      if (!pos) continue;
      VehicleObservation o;
      o.id = v.id;
      o.t_us = tick.t_us;
      o.position_m = *pos;
      if (sc.noise_m > 0) o.position_m += sc.noise_m * noise.NextPoint();
      o.sigma_m = sc.noise_m;
      o.length_m = v.length_m;
      o.width_m = v.width_m;
      o.indicator = v.indicator;
      tick.vehicles.push_back(o);
    }
    const std::vector<WarningEvent> events = engine.Process(tick);
    if (on_tick) on_tick(tick, events);
    for (const WarningEvent& e : events) {
      res.events.push_back(e);
      if (e.kind == EventKind::kCancel) continue;
      const auto key = std::make_tuple(e.pedestrian_id, e.vehicle_id, static_cast<int>(e.level));
      if (!first.count(key)) first[key] = e.t_us * 1e-6;
    }
  }
  for (const auto& [key, t] : first) {
    res.first_warnings.push_back(
        {std::get<0>(key), std::get<1>(key), static_cast<Level>(std::get<2>(key)), t});
  }
  std::sort(res.first_warnings.begin(), res.first_warnings.end(),
            [](const FirstWarning& a, const FirstWarning& b) {
              return std::tie(a.t_s, a.pedestrian, a.vehicle, a.level) <
                     std::tie(b.t_s, b.pedestrian, b.vehicle, b.level);
            });

  // Scoring.
  auto relevant = [&](const FirstWarning& f) {
    return !sc.expect.warn ||
           (f.pedestrian == *sc.expect.pedestrian && f.vehicle == *sc.expect.vehicle);
  };
  for (const FirstWarning& f : res.first_warnings) {
    if (!relevant(f)) continue;
    res.max_level = std::max(res.max_level, f.level);
    if (f.level >= Level::kWarning && (!res.warning_s || f.t_s < *res.warning_s)) {
      res.warning_s = f.t_s;
    }
  }
  if (sc.expect.warn) {
    res.pass = res.warning_s && *res.warning_s <= *sc.expect.by_s + kTimeEps;
    res.outcome = res.pass ? "ok" : res.warning_s ? "late" : "missed";
    if (res.warning_s && sc.expect.conflict_s) res.lead_s = *sc.expect.conflict_s - *res.warning_s;
  } else {
    res.pass = !res.warning_s;
    res.outcome = res.pass ? "ok" : "false warning";
  }
  return res;
}

BenchReport Summarise(std::vector<ScenarioResult> results) {
  BenchReport r;
  r.results = std::move(results);
  int pos = 0, tp = 0, neg = 0, tn = 0;
  std::vector<double> leads;
  for (const auto& s : r.results) {
    if (!s.error.empty()) {
      ++r.errors;
      ++r.failed;
      continue;
    }
    s.pass ? ++r.passed : ++r.failed;
    if (s.expect.warn) {
      ++pos;
      if (s.pass) {
        ++tp;
        if (s.lead_s) leads.push_back(*s.lead_s);
      }
    } else {
      ++neg;
      if (s.pass) ++tn;
    }
  }
  if (pos) r.sensitivity = static_cast<double>(tp) / pos;
  if (neg) r.specificity = static_cast<double>(tn) / neg;
  r.median_lead_s = Median(leads);
  return r;
}

BenchReport RunScenarioDir(const std::string& dir, const EngineConfig& config) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw core::Error(dir + ": not a directory");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.is_regular_file() && entry.path().extension() == ".yaml") {
      files.push_back(entry.path().string());
    }
  }
  if (ec) throw core::Error(dir + ": cannot list the directory: " + ec.message());
  if (files.empty()) throw core::Error(dir + ": no *.yaml scenario files");
  std::sort(files.begin(), files.end());
  std::vector<ScenarioResult> results;
  for (const auto& f : files) {
    try {
      results.push_back(RunScenario(LoadScenario(f), config));
    } catch (const core::Error& e) {
      ScenarioResult bad;
      bad.file = fs::path(f).filename().string();
      bad.error = e.what();
      bad.outcome = "error";
      results.push_back(bad);
    }
  }
  return Summarise(std::move(results));
}

std::string FormatBenchTable(const BenchReport& report) {
  std::ostringstream s;
  size_t wf = 4;
  for (const auto& r : report.results) wf = std::max(wf, r.file.size());
  s << std::left << std::setw(wf) << "file"
    << "  " << std::setw(22) << "expected"
    << "  " << std::right << std::setw(8) << "warn[s]"
    << "  " << std::setw(7) << "lead[s]"
    << "  " << std::left << std::setw(26) << "levels"
    << "  "
    << "result\n";
  for (const auto& r : report.results) {
    s << std::left << std::setw(wf) << r.file << "  " << std::setw(22) << Expected(r) << "  "
      << std::right << std::setw(8) << Fixed(r.warning_s) << "  " << std::setw(7) << Fixed(r.lead_s)
      << "  " << std::left << std::setw(26) << (r.error.empty() ? LevelSequence(r) : "-") << "  "
      << (r.pass ? "pass" : "FAIL (" + r.outcome + ")") << "\n";
  }
  for (const auto& r : report.results) {
    if (!r.error.empty()) s << "error: " << r.error << "\n";
  }
  s << report.passed << " passed, " << report.failed << " failed (" << report.errors
    << " errors); sensitivity " << Fixed(report.sensitivity, 3) << ", specificity "
    << Fixed(report.specificity, 3) << ", median lead " << Fixed(report.median_lead_s) << " s\n";
  return s.str();
}

nlohmann::json BenchReportJson(const BenchReport& report) {
  nlohmann::json scenarios = nlohmann::json::array();
  for (const auto& r : report.results) {
    nlohmann::json j;
    j["file"] = r.file;
    j["name"] = r.error.empty() ? nlohmann::json(r.name) : nlohmann::json(nullptr);
    j["pass"] = r.pass;
    nlohmann::json fw = nlohmann::json::array();
    for (const auto& f : r.first_warnings) {
      fw.push_back({{"pedestrian", f.pedestrian},
                    {"vehicle", f.vehicle},
                    {"level", LevelName(f.level)},
                    {"t_s", f.t_s}});
    }
    j["first_warning"] = fw;
    j["outcome"] = r.outcome;
    if (!r.error.empty()) {
      j["error"] = r.error;
    } else {
      nlohmann::json ex = {{"warn", r.expect.warn}};
      if (r.expect.pedestrian) ex["pedestrian"] = *r.expect.pedestrian;
      if (r.expect.vehicle) ex["vehicle"] = *r.expect.vehicle;
      if (r.expect.by_s) ex["by_s"] = *r.expect.by_s;
      if (r.expect.conflict_s) ex["conflict_s"] = *r.expect.conflict_s;
      j["expect"] = ex;
      j["warning_s"] = Opt(r.warning_s);
      j["lead_s"] = Opt(r.lead_s);
      j["max_level"] = LevelName(r.max_level);
    }
    scenarios.push_back(j);
  }
  return {{"scenarios", scenarios},
          {"sensitivity", Opt(report.sensitivity)},
          {"specificity", Opt(report.specificity)},
          {"median_lead_s", Opt(report.median_lead_s)},
          {"passed", report.passed},
          {"failed", report.failed},
          {"errors", report.errors}};
}

}  // namespace p2cws::warn
