// The reference evaluation protocol of the paper's intention study (Section V, Table III),
// made deterministic. Pure C++, no LibTorch.
//
// A window starts at a row with frame f0 and takes the rows with frame < f0 + fps*c + margin
// (c = context_s); it needs at least T = floor(sample_hz * c) of them and uses the last T in
// temporal order. The label for horizon h is `crossing` at the row whose frame is nearest to
// target = floor(f0 + fps*(c + h)) among the rows with frame in [target - margin,
// target + margin) (ties: the earlier row); without such a row for every horizon there is no
// window. Reference stride: the next window starts at the row after the first row past the
// context. Dense stride (training only): a window may start at every row.
//
// The reference code samples the T context rows at random from the context (in random order)
// and the label row at random among the candidates; both are replaced here by the deterministic
// choices above.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "features/pcnc_csv.h"

namespace p2cws::intent {

struct WindowProtocol {
  double context_s = 0.5;               // c, seconds of context
  std::vector<double> horizons_s{1.5};  // h, seconds ahead (one model head each)
  double video_fps = 30.0;              // the frame numbers are of a 30 fps video
  double sample_hz = 15.0;              // T = floor(sample_hz * c) rows per window
  int margin_frames = 3;                // context boundary slack and label search half-width

  int ContextRows() const;  // T
  // Throws core::Error naming the field when a value is out of range.
  void Validate() const;
};

enum class WindowStride { kReference, kDense };

struct Window {
  int track = -1;               // index into the track list given to MakeWindows
  std::vector<int> rows;        // T context row indices into that track, temporal order
  std::vector<int> label_rows;  // one per horizon
  std::vector<int> labels;      // crossing at label_rows
  int last_state = 0;           // crossing at rows.back(): the copy-state prediction
};

// Windows of one track (track index `track_index` is recorded in each window).
std::vector<Window> MakeTrackWindows(const features::PcncTrack& track, int track_index,
                                     const WindowProtocol& protocol, WindowStride stride);
// Windows of every track, in track order. Throws core::Error when no track is long enough for
// a single window (naming the request and the longest track), never returns an empty list.
std::vector<Window> MakeWindows(const std::vector<features::PcncTrack>& tracks,
                                const WindowProtocol& protocol, WindowStride stride);

// Frames a track must span (first to last row) for one window: floor(fps*(c + max h)) - margin
// + 1, for messages and checks.
int64_t FramesNeeded(const WindowProtocol& protocol);

}  // namespace p2cws::intent
