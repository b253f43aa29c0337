#include "runner/run.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/paths.h"
#include "core/system.h"
#include "io/vehicle_report.h"
#include "runner/conflict_sink.h"
#include "runner/sinks.h"

namespace p2cws::runner {

namespace fs = std::filesystem;

nlohmann::json RunVideo(const RunOptions& a, const RunProgress& progress) {
  RunnerConfig rc;
  rc.source.uri = a.input.empty() ? core::DemoVideo() : a.input;
  rc.pipeline = pipeline::LoadRunConfig(a.site, a.config);
  pipeline::PipelineConfig& cfg = rc.pipeline;
  if (a.no_pose) cfg.schedule.pose = false;
  if (!a.pose_variant.empty()) cfg.pose.variant = a.pose_variant;
  if (a.threads > 0) cfg.threads = a.threads;
  if (!a.intent_model.empty()) cfg.intent.model_path = a.intent_model;
  if (a.no_intent) cfg.intent.enabled = false;
  if (a.no_track) cfg.tracking = false;
  rc.runtime.live = false;  // a file: every frame, in order
  rc.runtime.max_frames = a.max_frames;
  rc.pipeline_threads = a.sequential ? 1 : 2;
  rc.vehicle_reports_file = a.vehicle_reports;
  if (!a.signals.empty()) {
    if (!cfg.site || !cfg.site->ground || !cfg.warn.enabled)
      throw core::Error(a.signals +
                        ": signal states need the warning stage (a site with a ground_plane)");
    auto plan = std::make_shared<const warn::SignalPlan>(warn::LoadSignalReplay(a.signals));
    cfg.warn.signals = plan;
    // A group the site names but the replay never sets stays unknown: say so (the replay may be
    // for a part of the intersection only, so it is not an error).
    std::set<int> used;
    for (const auto& l : cfg.site->lanes)
      if (l.signal_group) used.insert(*l.signal_group);
    for (const auto& c : cfg.site->crosswalks)
      if (c.signal_group) used.insert(*c.signal_group);
    for (int g : used)
      if (!plan->phases.count(g))
        spdlog::warn("{}: signal group {} of the site {} has no state in the replay", a.signals, g,
                     cfg.site->path);
  }

  // Recorded OBU reports go through the same validator MQTT feeds live.
  std::unique_ptr<io::VehicleReportValidator> reports;
  if (!a.vehicle_reports.empty()) {
    io::VehicleReportConfig vc;
    if (cfg.site) vc.reference = cfg.site->reference;
    reports = std::make_unique<io::VehicleReportValidator>(vc);
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) throw core::Error("run: cannot create output folder '" + a.out + "': " + ec.message());
  JsonlSink frames(a.out + "/frames.jsonl", JsonlSink::Records::kFrames);
  FeatureCsvSink features(a.out + "/features.csv");
  JsonlSink events(a.out + "/events.jsonl", JsonlSink::Records::kEvents);
  AnnotatedVideoSink video(a.out);
  V2xOutOptions vo;
  vo.pcap = a.pcap;
  if (!a.security_dir.empty()) {
    if (a.pcap.empty()) throw core::Error("run: --security signs the messages of --pcap: give one");
    vo.security = SecurityFromDir(a.security_dir);
    rc.offline_unix_start_us = core::UnixMicros();
  }
  V2xSink v2x(vo);
  ConflictSinkOptions co;
  co.store.path = a.out + "/conflicts.sqlite";
  co.store.truncate = true;  // like the other files of --out: this run's record only
  // OUT/clips/<conflict_id>.mp4 for the warning-level conflicts, unless --no-video; a file run
  // waits for the clip writer (nothing dropped, like annotated.mp4), no size cap.
  co.clips.enabled = !a.no_video;
  co.clips.block_when_full = true;
  if (co.clips.enabled) {
    std::error_code rm;
    fs::remove_all(a.out + "/clips", rm);  // this run's clips only, like the database
  }
  ConflictSink conflicts(co);
  std::vector<Sink*> sinks = {&frames, &features, &events, &conflicts};
  if (!a.no_video) sinks.push_back(&video);
  if (!a.pcap.empty()) sinks.push_back(&v2x);

  if (!a.pcap.empty() &&
      (!cfg.site || !cfg.site->ground || !cfg.warn.enabled || !cfg.site->reference))
    throw core::Error(
        "--pcap: V2X messages need a site with a ground_plane and a reference_position "
        "(docs/SITE.md)");
  auto runner = Runner::Start(rc, reports.get(), sinks, progress);
  const RunInfo& info = runner->Info();
  spdlog::info(
      "input {} ({}x{}, {:.1f} fps, {} frames), detector {}, pose {}, site {}, features "
      "{}, intention {}",
      info.input, info.width_px, info.height_px, info.fps, info.frame_count, cfg.detector.kind,
      cfg.schedule.pose ? cfg.pose.variant : "off", cfg.site ? cfg.site->path : "none",
      runner->Pipeline()->FeatureMode().empty() ? "off" : runner->Pipeline()->FeatureMode(),
      runner->Pipeline()->IntentActive() ? "on" : "off");
  runner->Finish();
  nlohmann::json summary = runner->Summary();
  nlohmann::json& outputs = summary["outputs"];
  if (!outputs.contains("video")) outputs["video"] = std::string();
  if (!summary.contains("video_frames_written")) summary["video_frames_written"] = 0;
  if (!summary.contains("video_frames_failed")) summary["video_frames_failed"] = 0;
  outputs["summary"] = a.out + "/summary.json";
  std::ofstream(a.out + "/summary.json") << summary.dump(2) << "\n";
  return summary;
}

}  // namespace p2cws::runner
