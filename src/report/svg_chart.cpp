#include "report/svg_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace p2cws::report {
namespace {

// Layout of every chart (pixels): room for the title and legend above, tick labels left and
// below, and rotated category labels when they are long.
constexpr double kLeftPx = 64, kRightPx = 24, kTopPx = 58, kBottomPx = 56;
constexpr double kRotatedBottomPx = 96;
constexpr const char* kFont = "font-family=\"sans-serif\"";
constexpr const char* kAxisColour = "#333333";
constexpr const char* kGridColour = "#e4e4e4";

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  std::string s = buf;
  while (!s.empty() && s.back() == '0') s.pop_back();
  if (!s.empty() && s.back() == '.') s.pop_back();
  return s == "-0" ? "0" : s;
}

std::string TickLabel(double v) {
  char buf[32];
  if (std::fabs(v - std::round(v)) < 1e-9) {
    std::snprintf(buf, sizeof buf, "%.0f", v);
  } else {
    std::snprintf(buf, sizeof buf, "%g", v);
  }
  return buf;
}

struct Frame {
  double x0, y0, x1, y1;  // the plot area: left, top, right, bottom
  double y_max;
};

class Svg {
 public:
  Svg(const ChartSize& size) : w_(size.width_px), h_(size.height_px) {
    out_ << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
         << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << w_ << "\" height=\"" << h_
         << "\" viewBox=\"0 0 " << w_ << " " << h_ << "\">\n"
         << "<rect x=\"0\" y=\"0\" width=\"" << w_ << "\" height=\"" << h_
         << "\" fill=\"white\"/>\n";
  }
  void Text(double x, double y, const std::string& s, int size_px, const char* anchor,
            const std::string& extra = "") {
    out_ << "<text x=\"" << Num(x) << "\" y=\"" << Num(y) << "\" " << kFont << " font-size=\""
         << size_px << "\" text-anchor=\"" << anchor << "\"" << extra << ">" << XmlEscape(s)
         << "</text>\n";
  }
  void Line(double x0, double y0, double x1, double y1, const std::string& colour, double width,
            const std::string& extra = "") {
    out_ << "<line x1=\"" << Num(x0) << "\" y1=\"" << Num(y0) << "\" x2=\"" << Num(x1) << "\" y2=\""
         << Num(y1) << "\" stroke=\"" << colour << "\" stroke-width=\"" << Num(width) << "\""
         << extra << "/>\n";
  }
  void Rect(double x, double y, double w, double h, const std::string& fill,
            const std::string& title = "") {
    out_ << "<rect x=\"" << Num(x) << "\" y=\"" << Num(y) << "\" width=\"" << Num(w)
         << "\" height=\"" << Num(h) << "\" fill=\"" << fill << "\"";
    if (title.empty()) {
      out_ << "/>\n";
    } else {
      out_ << "><title>" << XmlEscape(title) << "</title></rect>\n";
    }
  }
  void Polyline(const std::vector<std::pair<double, double>>& pts, const std::string& colour) {
    if (pts.size() == 1) {
      out_ << "<circle cx=\"" << Num(pts[0].first) << "\" cy=\"" << Num(pts[0].second)
           << "\" r=\"2.5\" fill=\"" << colour << "\"/>\n";
      return;
    }
    out_ << "<polyline fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1.8\" points=\"";
    for (const auto& p : pts) out_ << Num(p.first) << "," << Num(p.second) << " ";
    out_ << "\"/>\n";
  }
  // Title, then the legend on one line under it.
  void Header(const std::string& title,
              const std::vector<std::pair<std::string, std::string>>& legend,
              const std::string& note) {
    Text(w_ / 2.0, 20, title, 15, "middle", " font-weight=\"bold\"");
    double x = kLeftPx;
    for (const auto& [name, colour] : legend) {
      Rect(x, 32, 12, 12, colour);
      Text(x + 16, 42, name, 12, "start");
      x += 28 + 7.0 * static_cast<double>(name.size());
    }
    if (!note.empty()) Text(w_ - kRightPx, 42, note, 11, "end", " fill=\"#555555\"");
  }
  // Axes, horizontal grid lines and the y ticks; returns the plot area.
  Frame Axes(double data_max, const std::string& x_label, const std::string& y_label,
             double bottom_px) {
    const std::vector<double> ticks = NiceTicks(0, data_max, 5, /*integer=*/true);
    Frame f{kLeftPx, kTopPx, w_ - kRightPx, h_ - bottom_px, ticks.back()};
    for (double t : ticks) {
      const double y = Y(f, t);
      Line(f.x0, y, f.x1, y, kGridColour, 1);
      Text(f.x0 - 6, y + 4, TickLabel(t), 11, "end");
    }
    Line(f.x0, f.y1, f.x1, f.y1, kAxisColour, 1.2);
    Line(f.x0, f.y0, f.x0, f.y1, kAxisColour, 1.2);
    Text(w_ / 2.0, h_ - 8, x_label, 12, "middle");
    const double cy = (f.y0 + f.y1) / 2;
    Text(16, cy, y_label, 12, "middle", " transform=\"rotate(-90 16 " + Num(cy) + ")\"");
    return f;
  }
  static double Y(const Frame& f, double v) { return f.y1 - (f.y1 - f.y0) * v / f.y_max; }
  std::string Finish() {
    out_ << "</svg>\n";
    return out_.str();
  }

 private:
  double w_, h_;
  std::ostringstream out_;
};

std::vector<std::pair<std::string, std::string>> Legend(const std::vector<Series>& series) {
  std::vector<std::pair<std::string, std::string>> l;
  if (series.size() > 1) {
    for (const auto& s : series) l.emplace_back(s.name, s.colour);
  }
  return l;
}

// Largest stacked total over the categories / bins.
double StackMax(const std::vector<Series>& series, size_t n) {
  double m = 0;
  for (size_t i = 0; i < n; ++i) {
    double sum = 0;
    for (const auto& s : series) sum += i < s.values.size() ? s.values[i] : 0;
    m = std::max(m, sum);
  }
  return m;
}

// Stacked bars in the slots [x_left(i), x_left(i) + width).
template <typename XLeft>
void DrawStacks(Svg& svg, const Frame& f, const std::vector<Series>& series, size_t n, XLeft x_left,
                double width, const std::vector<std::string>& names) {
  for (size_t i = 0; i < n; ++i) {
    double base = 0;
    for (const auto& s : series) {
      const double v = i < s.values.size() ? s.values[i] : 0;
      if (v <= 0) continue;
      const double top = Svg::Y(f, base + v), bottom = Svg::Y(f, base);
      svg.Rect(x_left(i), top, width, bottom - top, s.colour,
               names[i] + ": " + s.name + " " + TickLabel(v));
      base += v;
    }
  }
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target, bool integer) {
  if (!(hi > lo)) return {lo, lo + 1};
  const double raw = (hi - lo) / std::max(1, target);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  if (integer) step = std::max(step, 1.0);
  std::vector<double> ticks;
  for (int i = 0;; ++i) {
    const double t = lo + i * step;
    ticks.push_back(t);
    if (t >= hi - 1e-9 * step) break;
  }
  return ticks;
}

std::string XmlEscape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string StackedBarSvg(const BarChart& chart) {
  Svg svg(chart.size);
  const size_t n = chart.categories.size();
  bool rotate = n > 12;
  for (const auto& c : chart.categories) rotate = rotate || c.size() > 6;
  svg.Header(chart.title, Legend(chart.series), "");
  const Frame f = svg.Axes(
      StackMax(chart.series, n), chart.x_label, chart.y_label,
      rotate && n > 0 && chart.categories.front().size() > 3 ? kRotatedBottomPx : kBottomPx);
  const double slot = n > 0 ? (f.x1 - f.x0) / static_cast<double>(n) : 0;
  const double bar = slot * 0.75;
  DrawStacks(
      svg, f, chart.series, n, [&](size_t i) { return f.x0 + slot * i + (slot - bar) / 2; }, bar,
      chart.categories);
  for (size_t i = 0; i < n; ++i) {
    const double cx = f.x0 + slot * (i + 0.5);
    const std::string& label = chart.categories[i];
    if (rotate && label.size() > 3) {
      svg.Text(cx, f.y1 + 14, label, 11, "end",
               " transform=\"rotate(-35 " + Num(cx) + " " + Num(f.y1 + 14) + ")\"");
    } else {
      svg.Text(cx, f.y1 + 15, label, 11, "middle");
    }
  }
  return svg.Finish();
}

std::string HistogramSvg(const HistogramChart& chart) {
  Svg svg(chart.size);
  size_t n = 0;
  for (const auto& s : chart.series) n = std::max(n, s.values.size());
  svg.Header(chart.title, Legend(chart.series), chart.note);
  const Frame f = svg.Axes(StackMax(chart.series, n), chart.x_label, chart.y_label, kBottomPx);
  const double hi = chart.lo + chart.bin_width * static_cast<double>(std::max<size_t>(n, 1));
  const auto x_of = [&](double v) {
    return f.x0 + (f.x1 - f.x0) * (v - chart.lo) / (hi - chart.lo);
  };
  std::vector<std::string> names;
  for (size_t i = 0; i < n; ++i) {
    names.push_back("[" + TickLabel(chart.lo + chart.bin_width * i) + ", " +
                    TickLabel(chart.lo + chart.bin_width * (i + 1)) + ")");
  }
  const double bin_px = (f.x1 - f.x0) / static_cast<double>(std::max<size_t>(n, 1));
  DrawStacks(
      svg, f, chart.series, n, [&](size_t i) { return f.x0 + bin_px * i + 0.5; },
      std::max(1.0, bin_px - 1.0), names);
  for (double t : NiceTicks(chart.lo, hi, 10)) {
    if (t > hi + 1e-9) break;
    svg.Line(x_of(t), f.y1, x_of(t), f.y1 + 4, kAxisColour, 1);
    svg.Text(x_of(t), f.y1 + 16, TickLabel(t), 11, "middle");
  }
  for (size_t i = 0; i < chart.markers.size(); ++i) {
    const Marker& m = chart.markers[i];
    const double x = x_of(m.x);
    svg.Line(x, f.y0 - 4, x, f.y1, m.colour, 1.5, " stroke-dasharray=\"5,3\"");
    // One label line per marker, so that close thresholds do not overprint.
    svg.Text(x + 3, f.y0 + 8 + 13.0 * static_cast<double>(i), m.label, 11, "start",
             " fill=\"" + m.colour + "\"");
  }
  return svg.Finish();
}

std::string LineSvg(const LineChart& chart) {
  Svg svg(chart.size);
  std::vector<std::pair<std::string, std::string>> legend;
  double y_max = 0;
  for (const auto& s : chart.series) {
    legend.emplace_back(s.name, s.colour);
    for (const auto& p : s.points) y_max = std::max(y_max, p.second);
  }
  svg.Header(chart.title, legend, "");
  const Frame f = svg.Axes(y_max, chart.x_label, chart.y_label, kBottomPx);
  const double span = chart.x_max > chart.x_min ? chart.x_max - chart.x_min : 1;
  const auto x_of = [&](double v) { return f.x0 + (f.x1 - f.x0) * (v - chart.x_min) / span; };
  for (const auto& [x, label] : chart.x_ticks) {
    svg.Line(x_of(x), f.y1, x_of(x), f.y1 + 4, kAxisColour, 1);
    svg.Text(x_of(x), f.y1 + 16, label, 11, "middle");
  }
  for (const auto& s : chart.series) {
    std::vector<std::pair<double, double>> run;
    for (size_t i = 0; i < s.points.size(); ++i) {
      if (i > 0 && chart.max_gap_x > 0 &&
          s.points[i].first - s.points[i - 1].first > chart.max_gap_x) {
        svg.Polyline(run, s.colour);
        run.clear();
      }
      run.emplace_back(x_of(s.points[i].first), Svg::Y(f, s.points[i].second));
    }
    if (!run.empty()) svg.Polyline(run, s.colour);
  }
  return svg.Finish();
}

}  // namespace p2cws::report
