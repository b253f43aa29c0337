// The offline job behind `p2cws run`: the runner (runner.h) over a video (file, image folder,
// camera, stream), every frame, with the file sinks (sinks.h) writing into `out`:
//   annotated.mp4   site overlay, boxes, track ids and trails, skeletons, orientation arrows,
//                   P(crossing) bars (MJPG .avi when the OpenCV build cannot write MP4)
//   frames.jsonl    one JSON object per frame (docs/OUTPUTS.md)
//   features.csv    with a site: PCNC's columns plus t_us, one row per pedestrian track and frame
//   events.jsonl    with a ground plane: one line per warning event (new, update, cancel)
//   conflicts.sqlite the conflict record (docs/ANALYTICS.md): conflicts, 100 ms samples, counts
//                   per 15 minutes; started empty
//   clips/<id>.mp4  an annotated clip of each conflict that reached `warning` (not with
//                   --no-video; docs/ANALYTICS.md, "Clips and privacy"); started empty
//   summary.json    frames, wall time, FPS, per-stage timings and failures, counters
// Deterministic for files: nothing is dropped.
#pragma once

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "runner/runner.h"

namespace p2cws::runner {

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
  // Signal states replayed in video time (JSON Lines {"t_s", "group", "state"}, warn/signals.h)
  // into the warning engine; a bad line is an error naming the file and line.
  std::string signals;
  // Write the DENMs / CPMs the RSU would have sent (runner/v2x_publisher.h) to this pcap; needs the
  // site's reference_position. Message time = 2026-01-01T00:00:00Z + video time.
  std::string pcap;
  // Sign the messages of --pcap (`--security DIR`: at.cert, at.key, root.cert, aa.cert); the
  // offline clock then starts at the moment of the run (inside the certificate's validity).
  std::string security_dir;
  int64_t max_frames = -1;
  std::string pose_variant;
  int threads = 0;
  bool no_video = false, no_pose = false, no_track = false;
  // One thread, Pipeline::Process() per frame. Default: two (pipeline/detect_ahead.h): the next
  // frame's detection, and then a share of this frame's pose crops, on a helper thread; the
  // results are the same.
  bool sequential = false;
};

// Runs and returns summary.json's object. Throws core::Error for bad options, config, site,
// model or input (before the first frame).
nlohmann::json RunVideo(const RunOptions& options, const RunProgress& progress = {});

}  // namespace p2cws::runner
