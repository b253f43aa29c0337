// `p2cws track --det det.txt --out tracks.txt [--tracker sort|default] [--config c.yaml]`:
// runs a tracker (src/track/tracker.h) over a MOTChallenge detection file (RunTrackerOnMot in
// src/track/mot_runner.h: every frame, SORT's runner protocol) and writes the reported tracks
// in MOTChallenge format.
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>

#include "cli/command.h"
#include "core/error.h"
#include "track/mot_format.h"
#include "track/mot_runner.h"
#include "track/tracker.h"

namespace p2cws::cli {
namespace {

struct Args {
  std::string det, out, tracker = "default", config;
  double fps = 0;  // 0: from seqinfo.ini next to the det/ folder, else 30
  int64_t frames = 0;
  float min_score = 0;
  bool strict = false;
};

track::TrackerConfig MakeConfig(const Args& a, bool tracker_given) {
  if (a.tracker != "sort" && a.tracker != "default") {
    throw core::Error("--tracker: expected sort or default, got '" + a.tracker + "'");
  }
  track::TrackerConfig c =
      a.tracker == "sort" ? track::SortTrackerConfig() : track::TrackerConfig{};
  if (!a.config.empty()) {
    YAML::Node root;
    try {
      root = YAML::LoadFile(a.config);
    } catch (const YAML::Exception& e) {
      throw core::Error(a.config + ": " + e.what());
    }
    YAML::Node node = root["tracker"] ? root["tracker"] : root;
    if (tracker_given) node["algorithm"] = a.tracker;
    try {
      c = track::LoadTrackerConfig(node, a.config + ": tracker");
    } catch (const YAML::Exception& e) {
      throw core::Error(a.config + ": " + e.what());
    }
  }
  return c;
}

void RunTrack(const Args& a, bool tracker_given) {
  track::MotReadOptions opts;
  opts.kind = track::MotFileKind::kDetections;
  opts.strict = a.strict;
  const track::MotFile det = track::ReadMotFile(a.det, opts);
  if (det.stats.skipped > 0 || det.stats.out_of_order > 0) {
    spdlog::warn("{}: {}", a.det, track::DescribeReadStats(det.stats));
    for (const auto& m : det.stats.messages) spdlog::warn("  {}", m);
  }
  track::MotRunOptions run;
  run.min_score = a.min_score;
  track::MotSeqInfo given;  // --fps / --frames win over seqinfo.ini
  given.frame_rate = a.fps;
  given.length = a.frames;
  const track::MotSeqInfo seq = track::ReadMotSeqInfo(a.det, given);
  for (const auto& w : seq.warnings) spdlog::warn("{}", w);
  run.fps = seq.frame_rate > 0 ? seq.frame_rate : 30.0;
  run.last_frame = seq.length;

  const track::TrackerConfig config = MakeConfig(a, tracker_given);
  track::TrackerStats stats;
  const auto tracks = track::RunTrackerOnMot(det.records, config, run, &stats);

  std::ofstream out(a.out);
  if (!out) throw core::Error(a.out + ": cannot open for writing");
  track::WriteMotRecords(out, tracks);
  out.close();
  if (!out) throw core::Error(a.out + ": write failed");
  spdlog::info("{}: {} frames, {} detections -> {} boxes in {} ({} tracker, {} tracks created)",
               a.det, stats.updates, stats.detections, tracks.size(), a.out,
               track::TrackerAlgorithmName(config.algorithm), stats.tracks_created);
  if (stats.invalid_detections > 0) {
    spdlog::warn("{} invalid detections skipped", stats.invalid_detections);
  }
}

CommandRegistrar reg("track", [](CLI::App& app) {
  auto* cmd =
      app.add_subcommand("track", "Track a MOTChallenge detection file; write MOTChallenge tracks");
  auto args = std::make_shared<Args>();
  cmd->add_option("--det", args->det, "Detections, MOTChallenge det.txt")->required();
  cmd->add_option("--out", args->out, "Tracks to write, MOTChallenge format")->required();
  auto* tracker_opt = cmd->add_option("--tracker", args->tracker,
                                      "sort | default (overrides `algorithm` in --config)")
                          ->capture_default_str()
                          ->check(CLI::IsMember({"sort", "default"}));
  cmd->add_option("--config", args->config,
                  "YAML with tracker settings (under `tracker:` or at the top level)");
  cmd->add_option("--fps", args->fps,
                  "Sequence frame rate (default: seqinfo.ini beside det/, else 30)");
  cmd->add_option("--frames", args->frames, "Sequence length (default: last frame in --det)");
  cmd->add_option("--min-score", args->min_score, "Drop detections below this score")
      ->capture_default_str();
  cmd->add_flag("--strict", args->strict, "Fail on the first unusable line instead of skipping");
  cmd->callback([args, tracker_opt] { RunTrack(*args, tracker_opt->count() > 0); });
});

}  // namespace
}  // namespace p2cws::cli
