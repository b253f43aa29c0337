// Minimal line charts drawn with OpenCV (no plotting library on the target): enough for the
// Fig. 9 reproduction. Torch-free.
#pragma once

#include <string>
#include <vector>

namespace p2cws::intent {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;  // same length; NaN y values leave a gap
  int color_index = 0;       // into a fixed colour-blind-safe palette
  bool dashed = false;
  bool thin = false;  // thin grey-ish reference lines (baselines)
};

struct PlotSpec {
  std::string title, x_label, y_label;
  double y_min = 0.0, y_max = 1.0;
  int width_px = 900, height_px = 600;
};

// Writes a PNG; throws core::Error when the file cannot be written.
void WriteLinePlot(const std::string& path, const PlotSpec& spec,
                   const std::vector<PlotSeries>& series);

}  // namespace p2cws::intent
