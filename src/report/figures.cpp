#include "report/figures.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "report/time_range.h"

namespace p2cws::report {
namespace {

constexpr int64_t kBucketMs = 15 * 60 * 1000;  // counts_15min's interval
constexpr int64_t kHourMs = 3600 * 1000;

std::vector<Series> LevelSeries(const std::vector<LevelCounts>& counts) {
  std::vector<Series> series;
  for (int l = 0; l < kLevels; ++l) {
    Series s{kLevelNames[l], kLevelColours[l], {}};
    for (const auto& c : counts) s.values.push_back(c[l]);
    series.push_back(std::move(s));
  }
  return series;
}

std::string Seconds(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

}  // namespace

std::optional<int> LevelIndex(const std::string& max_level) {
  for (int l = 0; l < kLevels; ++l) {
    if (max_level == kLevelNames[l]) return l;
  }
  return std::nullopt;
}

std::array<LevelCounts, 24> CountByHourAndLevel(const std::vector<ConflictRow>& conflicts) {
  std::array<LevelCounts, 24> counts{};
  for (const auto& c : conflicts) {
    const auto l = LevelIndex(c.max_level);
    if (l) ++counts[HourOfDayUtc(c.start_unix_ms)][*l];
  }
  return counts;
}

Histogram MakeHistogram(const std::vector<ConflictRow>& conflicts,
                        std::optional<double> ConflictRow::*value, double lo, double hi,
                        double bin_width) {
  Histogram h;
  h.lo = lo;
  h.bin_width = bin_width;
  const auto n = static_cast<size_t>(std::lround((hi - lo) / bin_width));
  h.bins.assign(n, LevelCounts{});
  for (const auto& c : conflicts) {
    const auto& v = c.*value;
    const auto l = LevelIndex(c.max_level);
    if (!l) continue;
    if (!v || std::isnan(*v)) {
      ++h.missing;
    } else if (*v < lo) {
      ++h.below;
    } else {
      const auto i = static_cast<size_t>(std::floor((*v - lo) / bin_width));
      if (i >= n) {
        ++h.above;
      } else {
        ++h.bins[i][*l];
      }
    }
  }
  return h;
}

CategoryCounts CountByCrosswalk(const std::vector<ConflictRow>& conflicts) {
  std::map<std::string, LevelCounts> m;
  for (const auto& c : conflicts) {
    const auto l = LevelIndex(c.max_level);
    if (l) ++m[c.crosswalk_id.value_or("(none)")][*l];
  }
  CategoryCounts out;
  for (const auto& [name, counts] : m) {
    out.names.push_back(name);
    out.counts.push_back(counts);
  }
  return out;
}

CategoryCounts CountByManeuver(const std::vector<ConflictRow>& conflicts) {
  CategoryCounts out;
  out.names = {"straight", "left", "right", "unknown"};
  out.counts.assign(out.names.size(), LevelCounts{});
  for (const auto& c : conflicts) {
    const auto l = LevelIndex(c.max_level);
    if (!l) continue;
    auto it = std::find(out.names.begin(), out.names.end(), c.maneuver);
    if (it == out.names.end()) {
      out.names.push_back(c.maneuver);
      out.counts.push_back(LevelCounts{});
      it = out.names.end() - 1;
    }
    ++out.counts[it - out.names.begin()][*l];
  }
  return out;
}

Volumes VolumesPer15Min(const std::vector<CountRow>& counts) {
  std::map<int64_t, std::pair<int64_t, int64_t>> by_bucket;
  for (const auto& r : counts) {
    if (!r.crosswalk_id.empty()) continue;
    auto& b = by_bucket[r.bucket_unix_ms];
    b.first += r.pedestrians;
    b.second += r.vehicles;
  }
  Volumes v;
  for (const auto& [t, pv] : by_bucket) {
    v.bucket_unix_ms.push_back(t);
    v.pedestrians.push_back(pv.first);
    v.vehicles.push_back(pv.second);
  }
  return v;
}

LevelCounts CountByLevel(const std::vector<ConflictRow>& conflicts) {
  LevelCounts n{};
  for (const auto& c : conflicts) {
    if (const auto l = LevelIndex(c.max_level)) ++n[*l];
  }
  return n;
}

std::optional<double> Median(const std::vector<ConflictRow>& conflicts,
                             std::optional<double> ConflictRow::*value) {
  std::vector<double> v;
  for (const auto& c : conflicts) {
    if ((c.*value) && !std::isnan(*(c.*value))) v.push_back(*(c.*value));
  }
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return v.size() % 2 == 1 ? v[m] : (v[m - 1] + v[m]) / 2;
}

std::vector<const ConflictRow*> MostSevere(const std::vector<ConflictRow>& conflicts, size_t n) {
  std::vector<const ConflictRow*> rows;
  rows.reserve(conflicts.size());
  for (const auto& c : conflicts) rows.push_back(&c);
  constexpr double kUnknown = std::numeric_limits<double>::infinity();
  const auto key = [&](const ConflictRow* c) {
    return std::make_tuple(-LevelIndex(c->max_level).value_or(-1), c->pet_s.value_or(kUnknown),
                           c->min_ttc_s.value_or(kUnknown), c->min_distance_m.value_or(kUnknown),
                           c->start_unix_ms, c->rsu_id, c->conflict_id);
  };
  std::sort(rows.begin(), rows.end(),
            [&](const ConflictRow* a, const ConflictRow* b) { return key(a) < key(b); });
  if (rows.size() > n) rows.resize(n);
  return rows;
}

std::string HourOfDaySvg(const std::array<LevelCounts, 24>& counts) {
  BarChart c;
  c.title = "Conflicts per hour of day, by highest level";
  c.x_label = "hour of day (UTC), conflicts by start time";
  c.y_label = "conflicts";
  for (int h = 0; h < 24; ++h) c.categories.push_back(std::to_string(h));
  c.series = LevelSeries(std::vector<LevelCounts>(counts.begin(), counts.end()));
  return StackedBarSvg(c);
}

std::string HistogramFigureSvg(const Histogram& h, const std::string& title,
                               const std::string& x_label, const std::string& unit,
                               const std::vector<Marker>& markers) {
  HistogramChart c;
  c.title = title;
  c.x_label = x_label;
  c.y_label = "conflicts";
  c.lo = h.lo;
  c.bin_width = h.bin_width;
  c.series = LevelSeries(h.bins);
  c.markers = markers;
  const double hi = h.lo + h.bin_width * static_cast<double>(h.bins.size());
  std::vector<std::string> notes;
  if (h.above > 0) notes.push_back(std::to_string(h.above) + " at or above " + Seconds(hi) + unit);
  if (h.below > 0) notes.push_back(std::to_string(h.below) + " below " + Seconds(h.lo) + unit);
  if (h.missing > 0) notes.push_back(std::to_string(h.missing) + " unknown");
  for (size_t i = 0; i < notes.size(); ++i) c.note += (i > 0 ? ", " : "") + notes[i];
  return HistogramSvg(c);
}

std::string CategorySvg(const CategoryCounts& cat, const std::string& title,
                        const std::string& x_label) {
  BarChart c;
  c.title = title;
  c.x_label = x_label;
  c.y_label = "conflicts";
  c.categories = cat.names;
  c.series = LevelSeries(cat.counts);
  return StackedBarSvg(c);
}

std::string VolumesSvg(const Volumes& v) {
  LineChart c;
  c.title = "Pedestrians and vehicles per 15 minutes (whole camera views)";
  c.x_label = "interval start (UTC)";
  c.y_label = "road users per 15 min";
  c.max_gap_x = kBucketMs;  // a missing interval: the unit was not running, not zero
  LineSeries ped{"pedestrians", "#1f77b4", {}}, veh{"vehicles", "#555555", {}};
  for (size_t i = 0; i < v.bucket_unix_ms.size(); ++i) {
    const double t = static_cast<double>(v.bucket_unix_ms[i]);
    ped.points.emplace_back(t, static_cast<double>(v.pedestrians[i]));
    veh.points.emplace_back(t, static_cast<double>(v.vehicles[i]));
  }
  c.series = {ped, veh};
  if (v.bucket_unix_ms.empty()) {
    c.x_min = 0;
    c.x_max = 1;
    return LineSvg(c);
  }
  const int64_t t0 = v.bucket_unix_ms.front(), t1 = v.bucket_unix_ms.back() + kBucketMs;
  c.x_min = static_cast<double>(t0);
  c.x_max = static_cast<double>(t1);
  // Ticks on whole hours (UTC), at most about 8 of them.
  constexpr int64_t kSteps[] = {1, 2, 3, 6, 12, 24, 48, 168};
  int64_t step = kSteps[0] * kHourMs;
  for (int64_t s : kSteps) {
    step = s * kHourMs;
    if ((t1 - t0) / step <= 8) break;
  }
  if (t1 - t0 < kHourMs) step = kBucketMs;
  for (int64_t t = (t0 + step - 1) / step * step; t <= t1; t += step) {
    const std::string full = FormatUtc(t);  // "2026-01-01 08:00 UTC"
    const bool new_day = t == (t0 + step - 1) / step * step || HourOfDayUtc(t) < step / kHourMs ||
                         HourOfDayUtc(t) == 0;
    c.x_ticks.emplace_back(static_cast<double>(t),
                           new_day ? full.substr(5, 11) : full.substr(11, 5));
  }
  return LineSvg(c);
}

}  // namespace p2cws::report
