// The offline job behind `p2cws run`: a video (file, image folder, camera, stream) through the
// pipeline, every frame, writing into `out`:
//   annotated.mp4   site overlay, boxes, track ids and trails, skeletons, orientation arrows,
//                   P(crossing) bars (MJPG .avi when the OpenCV build cannot write MP4)
//   frames.jsonl    one JSON object per frame (docs/OUTPUTS.md)
//   features.csv    with a site: PCNC's columns plus t_us, one row per pedestrian track and frame
//   events.jsonl    with a ground plane: one line per warning event (new, update, cancel)
//   summary.json    frames, wall time, FPS, per-stage timings and failures, counters
// Deterministic for files: nothing is dropped.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "io/annotate.h"
#include "site/site.h"

namespace p2cws::service {

struct RunOptions {
  std::string input;  // empty: the demo video
  std::string out = "out/run";
  std::string site;          // site file (with optional pipeline sections)
  std::string config;        // run config whose sections override the site file's
  std::string intent_model;  // overrides intent.model
  bool no_intent = false;
  // Recorded OBU vehicle reports (JSON Lines, io/vehicle_report.h), replayed in video time:
  // each report is delivered when the video reaches its t_s. Bad lines are reported and skipped.
  std::string vehicle_reports;
  // Write the DENMs / CPMs the RSU would have sent (service/v2x_out.h) to this pcap; needs the
  // site's reference_position. Message time = 2026-01-01T00:00:00Z + video time.
  std::string pcap;
  int64_t max_frames = -1;
  std::string pose_variant;
  int threads = 0;
  bool no_video = false, no_pose = false, no_track = false;
  // One thread, Pipeline::Process() per frame. Default: two (service/detect_ahead.h): the next
  // frame's detection, and then a share of this frame's pose crops, on a helper thread; the
  // results are the same.
  bool sequential = false;
};

// `progress(done, total, fps)` after every frame (total -1 when unknown).
using RunProgress = std::function<void(int64_t, int64_t, double)>;

// Runs and returns summary.json's object. Throws core::Error for bad options, config, site,
// model or input (before the first frame).
nlohmann::json RunVideo(const RunOptions& options, const RunProgress& progress = {});

// Peak resident set size of this process, MiB.
double PeakRssMb();

// The site's regions, roads, crosswalks and entrances as an annotation overlay.
io::SiteOverlay MakeSiteOverlay(const site::Site& site);

// `p2cws site check`: loads and validates `site_path` (core::Error on any problem), returns a
// summary {name, image_size_px, crosswalks: [ids], entrances, regions, roads, lanes,
// ground_plane: {points, rms_error_m, max_error_m}}; with `image` (a picture or a video, its
// first frame; checked against image_size_px) and `out`, writes the overlay drawn on it.
nlohmann::json CheckSite(const std::string& site_path, const std::string& image,
                         const std::string& out);

}  // namespace p2cws::service
