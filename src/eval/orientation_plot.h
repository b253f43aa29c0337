// The paper's Fig. 8 as PNG images drawn with OpenCV (no plotting library needed):
//   (a) the distribution of absolute errors (histogram, count per error bin);
//   (b) the cumulation of absolute errors per ground-truth angle (sum of errors per angle bin);
// plus a diagnostic the paper lacks: estimate vs ground truth scatter, where a constant offset
// shows as a shifted diagonal and a mirrored axis as the anti-diagonal.
// Misses (NaN errors) are left out of all three and counted in the title.
#pragma once

#include <string>
#include <vector>

namespace p2cws::eval {

struct OrientationPlotConfig {
  int width_px = 900, height_px = 520;
  double error_bin_deg = 5;   // Fig. 8a bin width
  double angle_bin_deg = 10;  // Fig. 8b bin width; bins are centred on multiples of it
};

// Each writes one PNG; throws core::Error when the file cannot be written.
void WriteErrorHistogramPng(const std::vector<double>& errors_deg, const std::string& title,
                            const OrientationPlotConfig& config, const std::string& path);
void WriteErrorPerAnglePng(const std::vector<double>& truth_deg,
                           const std::vector<double>& errors_deg, const std::string& title,
                           const OrientationPlotConfig& config, const std::string& path);
// `estimate_deg[i]` NaN for a miss.
void WriteEstimateScatterPng(const std::vector<double>& truth_deg,
                             const std::vector<double>& estimate_deg, const std::string& title,
                             const OrientationPlotConfig& config, const std::string& path);

}  // namespace p2cws::eval
