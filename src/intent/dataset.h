// Windows turned into model inputs: the F_t rows of every window, gathered once (torch-free).
#pragma once

#include <string>
#include <vector>

#include "features/feature_vector.h"
#include "features/pcnc_csv.h"
#include "intent/windowing.h"

namespace p2cws::intent {

struct WindowSet {
  int T = 0;  // context rows per window
  int D = 0;  // F_t size (50 or 51)
  int H = 0;  // horizons
  std::vector<double> horizons_s;
  std::vector<Window> windows;
  std::vector<float> x;            // windows.size() * T * D, raw F_t (AssembleFt), row-major
  std::vector<int> labels;         // windows.size() * H
  std::vector<int> last_state;     // windows.size(): crossing at the last context row
  std::vector<std::string> group;  // windows.size(): the track's `video` (for grouped CV)

  int size() const { return static_cast<int>(windows.size()); }
  const float* Row(int w) const { return x.data() + static_cast<size_t>(w) * T * D; }
  int Label(int w, int h) const { return labels[static_cast<size_t>(w) * H + h]; }
  bool IsTransition(int w, int h) const { return Label(w, h) != last_state[w]; }
};

// Throws core::Error when no window fits (see MakeWindows).
WindowSet BuildWindowSet(const std::vector<features::PcncTrack>& tracks,
                         const WindowProtocol& protocol, WindowStride stride,
                         const features::FeatureConfig& features);

// Subset of a window set (windows in the order given).
WindowSet SelectWindows(const WindowSet& set, const std::vector<int>& indices);

}  // namespace p2cws::intent

namespace p2cws::intent {
// Concatenation of window sets of the same shape (T, D, horizons).
WindowSet ConcatWindowSets(const std::vector<const WindowSet*>& sets);
}  // namespace p2cws::intent
