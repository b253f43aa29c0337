#include "intent/windowing.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"

namespace p2cws::intent {
namespace {
// Frame arithmetic in doubles with a guard against 0.1 + 0.2 style rounding before floor().
int64_t FloorFrames(double v) { return static_cast<int64_t>(std::floor(v + 1e-9)); }
}  // namespace

int WindowProtocol::ContextRows() const {
  return static_cast<int>(std::floor(sample_hz * context_s + 1e-9));
}

void WindowProtocol::Validate() const {
  auto bad = [](const std::string& field, const std::string& why) {
    throw core::Error("window protocol: " + field + " " + why);
  };
  if (!(context_s > 0) || context_s > 60) bad("context_s", "must be in (0, 60] seconds");
  if (horizons_s.empty()) bad("horizons_s", "needs at least one horizon");
  for (double h : horizons_s)
    if (!(h > 0) || h > 60) bad("horizons_s", "values must be in (0, 60] seconds");
  if (!(video_fps > 0)) bad("video_fps", "must be > 0");
  if (!(sample_hz > 0)) bad("sample_hz", "must be > 0");
  if (margin_frames < 1) bad("margin_frames", "must be >= 1");
  if (ContextRows() < 1) bad("context_s", "gives fewer than one row (sample_hz * context_s < 1)");
}

int64_t FramesNeeded(const WindowProtocol& p) {
  const double hmax = *std::max_element(p.horizons_s.begin(), p.horizons_s.end());
  // The label row of the farthest horizon must be at or after target - margin.
  return FloorFrames(p.video_fps * (p.context_s + hmax)) - p.margin_frames + 1;
}

std::vector<Window> MakeTrackWindows(const features::PcncTrack& track, int track_index,
                                     const WindowProtocol& p, WindowStride stride) {
  const auto& rows = track.rows;
  const int n = static_cast<int>(rows.size());
  const int T = p.ContextRows();
  const double context_frames = p.video_fps * p.context_s;
  std::vector<Window> out;

  int start = 0;
  while (start < n) {
    const int64_t f0 = rows[start].frame;
    // Context: rows [start, past) with frame < f0 + fps*c + margin.
    const double boundary = static_cast<double>(f0) + context_frames + p.margin_frames;
    int past = start;
    while (past < n && static_cast<double>(rows[past].frame) < boundary - 1e-9) ++past;
    if (past >= n) break;  // the track ends inside the context: no row past it, no window
    const int in_context = past - start;

    if (in_context >= T) {
      Window w;
      w.track = track_index;
      for (int i = past - T; i < past; ++i) w.rows.push_back(i);
      bool complete = true;
      for (double h : p.horizons_s) {
        const int64_t target =
            FloorFrames(static_cast<double>(f0) + p.video_fps * (p.context_s + h));
        const int64_t lo = target - p.margin_frames, hi = target + p.margin_frames;  // [lo, hi)
        auto it =
            std::lower_bound(rows.begin(), rows.end(), lo,
                             [](const features::PcncRow& r, int64_t f) { return r.frame < f; });
        int best = -1;
        int64_t best_dist = 0;
        for (; it != rows.end() && it->frame < hi; ++it) {
          const int64_t d = std::llabs(it->frame - target);
          if (best < 0 || d < best_dist) {  // strict: ties keep the earlier row
            best = static_cast<int>(it - rows.begin());
            best_dist = d;
          }
        }
        if (best < 0) {
          complete = false;
          break;
        }
        w.label_rows.push_back(best);
        w.labels.push_back(rows[best].crossing);
      }
      if (complete) {
        w.last_state = rows[w.rows.back()].crossing;
        out.push_back(std::move(w));
      }
    }
    start = (stride == WindowStride::kReference) ? past + 1 : start + 1;
  }
  return out;
}

std::vector<Window> MakeWindows(const std::vector<features::PcncTrack>& tracks,
                                const WindowProtocol& p, WindowStride stride) {
  p.Validate();
  std::vector<Window> all;
  for (size_t i = 0; i < tracks.size(); ++i) {
    auto w = MakeTrackWindows(tracks[i], static_cast<int>(i), p, stride);
    all.insert(all.end(), std::make_move_iterator(w.begin()), std::make_move_iterator(w.end()));
  }
  if (all.empty()) {
    std::ostringstream msg;
    msg << "no window: context " << p.context_s << " s (" << p.ContextRows()
        << " rows) + horizon up to " << *std::max_element(p.horizons_s.begin(), p.horizons_s.end())
        << " s needs tracks of " << FramesNeeded(p) << " frames or more";
    const features::PcncTrack* longest = nullptr;
    for (const auto& t : tracks)
      if (!longest || t.SpanFrames() > longest->SpanFrames()) longest = &t;
    if (longest)
      msg << "; the longest of " << tracks.size() << " track(s) is "
          << (longest->source.empty() ? "video " + longest->video + " ped " + longest->ped_id
                                      : longest->source)
          << " with " << longest->SpanFrames() << " frames (" << longest->rows.size() << " rows)";
    else
      msg << "; no track given";
    throw core::Error(msg.str());
  }
  return all;
}

}  // namespace p2cws::intent
