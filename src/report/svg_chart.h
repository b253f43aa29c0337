// A small SVG chart writer of our own (no plotting library): axes with "nice" ticks, labels,
// stacked bars, histograms with marked thresholds, lines, a legend. Each function returns a
// complete, standalone SVG document (XML; text escaped) that a browser shows at its size.
//
//   BarChart c{"Conflicts per hour", "hour of day (UTC)", "conflicts"};
//   c.categories = {"0", "1", ...};
//   c.series = {{"advisory", "#f2c400", {...}}, {"warning", "#f28500", {...}}};
//   const std::string svg = StackedBarSvg(c);
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace p2cws::report {

struct ChartSize {
  int width_px = 760;
  int height_px = 360;
};

struct Series {
  std::string name;
  std::string colour;          // any SVG colour ("#f28500")
  std::vector<double> values;  // one per category / bin
};

// Categorical x axis; the series are stacked bottom-first.
struct BarChart {
  std::string title, x_label, y_label;
  std::vector<std::string> categories;
  std::vector<Series> series;
  ChartSize size;
};

// A vertical line at x (data units) with a label, e.g. a severity threshold.
struct Marker {
  double x = 0;
  std::string label;
  std::string colour = "#c00000";
};

// Contiguous bins [lo + i * bin_width, lo + (i + 1) * bin_width); series stacked bottom-first.
struct HistogramChart {
  std::string title, x_label, y_label;
  double lo = 0;
  double bin_width = 1;
  std::vector<Series> series;
  std::vector<Marker> markers;
  std::string note;  // one line under the title (e.g. "3 above 5 s, 2 without a PET")
  ChartSize size;
};

struct LineSeries {
  std::string name;
  std::string colour;
  std::vector<std::pair<double, double>> points;  // (x, y), x ascending
};

// Numeric x axis with the caller's ticks (e.g. times); a series' line is broken where two
// consecutive points are further apart than max_gap_x (no data there, not zero).
struct LineChart {
  std::string title, x_label, y_label;
  std::vector<LineSeries> series;
  std::vector<std::pair<double, std::string>> x_ticks;  // (x, label)
  double x_min = 0, x_max = 1;
  double max_gap_x = 0;  // 0: never broken
  ChartSize size;
};

std::string StackedBarSvg(const BarChart& chart);
std::string HistogramSvg(const HistogramChart& chart);
std::string LineSvg(const LineChart& chart);

// Tick values from lo up to the first one >= hi, with a step of 1, 2 or 5 x 10^k giving about
// `target` ticks (at least 1 when `integer`: counts); {lo, lo + 1} when hi <= lo (an empty chart
// still has axes). NiceTicks(0, 7) == {0, 2, 4, 6, 8}.
std::vector<double> NiceTicks(double lo, double hi, int target = 5, bool integer = false);

// &, <, >, " and ' as XML entities.
std::string XmlEscape(const std::string& text);

}  // namespace p2cws::report
