// What each figure of the report shows, as plain numbers (the tests check these), and the SVG
// of each (svg_chart.h). docs/ANALYTICS.md, "The report", lists the figures and their queries.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "report/load.h"
#include "report/svg_chart.h"

namespace p2cws::report {

// The warning engine's levels (docs/WARNINGS.md), in increasing severity.
constexpr int kLevels = 3;
constexpr std::array<const char*, kLevels> kLevelNames = {"advisory", "warning", "imminent"};
constexpr std::array<const char*, kLevels> kLevelColours = {"#f2c400", "#f28500", "#d62020"};
// 0 advisory, 1 warning, 2 imminent; nullopt for anything else.
std::optional<int> LevelIndex(const std::string& max_level);

using LevelCounts = std::array<int, kLevels>;

struct FigureConfig {
  // PET histogram (s). Thresholds: 1.0 s is the warning engine's pet_serious_s ("the usual
  // serious-conflict PET", docs/WARNINGS.md); 1.5 s is the FHWA SSAM default conflict
  // threshold (Gettman et al. 2008, for TTC), the usual wider screen.
  double pet_max_s = 5.0;
  double pet_bin_s = 0.25;
  std::vector<Marker> pet_markers = {{1.0, "1 s serious (pet_serious_s)", "#c00000"},
                                     {1.5, "1.5 s (SSAM)", "#7030a0"}};
  // TTC histogram (s): 1.5 s is SSAM's default TTC threshold; the engine's advisory horizon
  // is 6 s (advisory_s), so every conflict's min_ttc_s is below it.
  double ttc_max_s = 6.0;
  double ttc_bin_s = 0.25;
  std::vector<Marker> ttc_markers = {{1.5, "1.5 s (SSAM)", "#7030a0"}};
};

// (a) Conflicts per hour of day (UTC) by max_level.
std::array<LevelCounts, 24> CountByHourAndLevel(const std::vector<ConflictRow>& conflicts);

// Bins [lo + i * bin_width, lo + (i + 1) * bin_width), by level.
struct Histogram {
  double lo = 0, bin_width = 1;
  std::vector<LevelCounts> bins;
  int below = 0;    // value < lo
  int above = 0;    // value >= lo + bins.size() * bin_width
  int missing = 0;  // NULL
  int BinTotal(size_t i) const { return bins[i][0] + bins[i][1] + bins[i][2]; }
};
Histogram MakeHistogram(const std::vector<ConflictRow>& conflicts,
                        std::optional<double> ConflictRow::*value, double lo, double hi,
                        double bin_width);

// (d) Conflicts by level per crosswalk ("(none)" for NULL; sorted by id) and per maneuver
// (straight, left, right, unknown, then any other value).
struct CategoryCounts {
  std::vector<std::string> names;
  std::vector<LevelCounts> counts;
};
CategoryCounts CountByCrosswalk(const std::vector<ConflictRow>& conflicts);
CategoryCounts CountByManeuver(const std::vector<ConflictRow>& conflicts);

// (e) Pedestrians and vehicles per 15 minutes: the crosswalk_id = '' rows (the whole view),
// summed over cameras and RSUs per bucket, in bucket order.
struct Volumes {
  std::vector<int64_t> bucket_unix_ms;
  std::vector<int64_t> pedestrians;
  std::vector<int64_t> vehicles;
};
Volumes VolumesPer15Min(const std::vector<CountRow>& counts);

// Key numbers.
LevelCounts CountByLevel(const std::vector<ConflictRow>& conflicts);
std::optional<double> Median(const std::vector<ConflictRow>& conflicts,
                             std::optional<double> ConflictRow::*value);

// The n most severe: highest level, then smallest PET (unknown last), then smallest TTC, then
// smallest gap, then earliest.
std::vector<const ConflictRow*> MostSevere(const std::vector<ConflictRow>& conflicts, size_t n);

// The SVG of each figure.
std::string HourOfDaySvg(const std::array<LevelCounts, 24>& counts);
std::string HistogramFigureSvg(const Histogram& h, const std::string& title,
                               const std::string& x_label, const std::string& unit,
                               const std::vector<Marker>& markers);
std::string CategorySvg(const CategoryCounts& c, const std::string& title,
                        const std::string& x_label);
std::string VolumesSvg(const Volumes& v);

}  // namespace p2cws::report
