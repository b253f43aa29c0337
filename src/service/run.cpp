#include "service/run.h"

#include <spdlog/spdlog.h>
#include <sys/resource.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "core/error.h"
#include "core/paths.h"
#include "features/feature_csv.h"
#include "io/annotated_video.h"
#include "io/json.h"
#include "io/jsonl_writer.h"
#include "io/vehicle_report.h"
#include "io/video_source.h"
#include "service/detect_ahead.h"
#include "service/messages.h"
#include "service/pipeline.h"
#include "service/v2x_out.h"
#include "warn/event_json.h"

namespace p2cws::service {

namespace {
namespace fs = std::filesystem;

// Nearest-rank percentile (q in (0, 1]; 1 = the maximum); 0 for no values.
double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(rank, 1, v.size()) - 1];
}

}  // namespace

io::SiteOverlay MakeSiteOverlay(const site::Site& site) {
  io::SiteOverlay o;
  for (const auto& r : site.regions) {
    // Road-like classes grey-blue, the rest green-ish; the label says which.
    const cv::Scalar c = r.ade20k == 6 ? cv::Scalar(160, 120, 80) : cv::Scalar(80, 160, 80);
    o.areas.push_back({r.label, r.polygon_px, c});
  }
  for (const auto& r : site.roads) o.areas.push_back({r.id, r.polygon_px, {200, 80, 40}});
  for (const auto& c : site.crosswalks) {
    if (!c.polygon_px.empty()) o.areas.push_back({c.id, c.polygon_px, {255, 255, 255}});
    for (size_t i = 0; i < c.entrances.size(); ++i)
      o.entrances.push_back({c.id + (c.entrances.size() > 1 ? "/" + std::to_string(i) : ""),
                             c.entrances[i].p1_px, c.entrances[i].p2_px});
  }
  return o;
}

nlohmann::json CheckSite(const std::string& site_path, const std::string& image,
                         const std::string& out) {
  const site::Site s = site::LoadSite(site_path);
  nlohmann::json j = {
      {"site", site_path}, {"name", s.name}, {"image_size_px", {s.width_px, s.height_px}}};
  nlohmann::json cws = nlohmann::json::array(), regions = nlohmann::json::array(),
                 roads = nlohmann::json::array(), lanes = nlohmann::json::array();
  int entrances = 0;
  for (const auto& c : s.crosswalks) {
    cws.push_back(c.id);
    entrances += static_cast<int>(c.entrances.size());
  }
  for (const auto& r : s.regions) regions.push_back({{"label", r.label}, {"ade20k", r.ade20k}});
  for (const auto& r : s.roads) roads.push_back(r.id);
  for (const auto& l : s.lanes) lanes.push_back(l.id);
  j["crosswalks"] = cws;
  j["entrances"] = entrances;
  j["regions"] = regions;
  j["roads"] = roads;
  j["lanes"] = lanes;
  if (s.ground)
    j["ground_plane"] = {{"points", s.ground->points.size()},
                         {"rms_error_m", s.ground->rms_error_m},
                         {"max_error_m", s.ground->max_error_m}};
  if (!image.empty()) {
    io::VideoSourceConfig sc;
    sc.uri = image;
    auto src = io::VideoSource::Open(sc);
    core::Frame f;
    if (!src->Read(&f)) throw core::Error("site check: cannot read a frame from '" + image + "'");
    site::CheckImageSize(s, f.image_bgr.cols, f.image_bgr.rows, image);
    if (!out.empty()) {
      io::Annotator ann;
      ann.SetOverlay(MakeSiteOverlay(s));
      cv::Mat canvas = f.image_bgr.clone();
      ann.Draw(core::FrameResult{}, s.name, &canvas);
      if (!cv::imwrite(out, canvas)) throw core::Error("site check: cannot write '" + out + "'");
    }
  }
  return j;
}

double PeakRssMb() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_maxrss) / 1024.0;  // Linux reports ru_maxrss in KiB
}

nlohmann::json RunVideo(const RunOptions& a, const RunProgress& progress) {
  const std::string input = a.input.empty() ? core::DemoVideo() : a.input;
  PipelineConfig cfg = LoadRunConfig(a.site, a.config);
  if (a.no_pose) cfg.schedule.pose = false;
  if (!a.pose_variant.empty()) cfg.pose.variant = a.pose_variant;
  if (a.threads > 0) cfg.threads = a.threads;
  if (!a.intent_model.empty()) cfg.intent.model_path = a.intent_model;
  if (a.no_intent) cfg.intent.enabled = false;
  if (a.no_track) cfg.tracking = false;

  io::VideoSourceConfig src_cfg;
  src_cfg.uri = input;
  auto source = io::VideoSource::Open(src_cfg);
  cfg.source_fps = source->Fps();
  if (cfg.site) site::CheckImageSize(*cfg.site, source->Width(), source->Height(), input);
  auto pipeline = Pipeline::Create(cfg);
  // Recorded OBU reports, replayed in video time through the same validator MQTT feeds live.
  std::unique_ptr<io::VehicleReportValidator> reports;
  std::unique_ptr<io::VehicleReportReplay> replay;
  int64_t report_lines_rejected = 0;
  if (!a.vehicle_reports.empty()) {
    if (!pipeline->WarningsActive())
      throw core::Error(
          "--vehicle-reports: the warning stage is off (it needs a site with a "
          "ground_plane)");
    io::VehicleReportConfig rc;
    rc.reference = cfg.site->reference;
    io::VehicleReportLog log = io::ReadVehicleReportFile(a.vehicle_reports, rc);
    for (size_t i = 0; i < log.errors.size(); ++i) {
      if (i < 10)
        spdlog::warn("{}", log.errors[i]);
      else if (i == 10)
        spdlog::warn("... and {} more bad lines", log.errors.size() - 10);
    }
    report_lines_rejected = static_cast<int64_t>(log.errors.size());
    spdlog::info("vehicle reports {}: {} reports, {} lines rejected", a.vehicle_reports,
                 log.reports.size(), log.errors.size());
    reports = std::make_unique<io::VehicleReportValidator>(rc);
    replay = std::make_unique<io::VehicleReportReplay>(std::move(log));
    pipeline->SetVehicleReports(reports.get());
  }

  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) throw core::Error("run: cannot create output folder '" + a.out + "': " + ec.message());
  io::JsonlWriter jsonl(a.out + "/frames.jsonl");
  std::unique_ptr<features::FeatureCsvWriter> csv;
  if (cfg.site) {
    features::FeatureCsvOptions co;
    co.crossing = features::FeatureCsvOptions::Crossing::kValues;  // the run-time state estimate
    co.t_us = true;
    csv = std::make_unique<features::FeatureCsvWriter>(a.out + "/features.csv", co);
  }
  std::unique_ptr<V2xPublisher> v2x_out;
  if (!a.pcap.empty()) {
    if (!pipeline->WarningsActive() || !cfg.site->reference)
      throw core::Error(
          "--pcap: V2X messages need a site with a ground_plane and a "
          "reference_position (docs/SITE.md)");
    V2xOutOptions vo;
    vo.pcap = a.pcap;
    vo.origin = *cfg.site->reference;
    v2x_out = std::make_unique<V2xPublisher>(vo);
  }
  std::unique_ptr<io::JsonlWriter> events;
  if (pipeline->WarningsActive())
    events = std::make_unique<io::JsonlWriter>(a.out + "/events.jsonl");
  // The annotated video is drawn and encoded on its own thread (io/annotated_video.h).
  std::unique_ptr<io::AnnotatedVideoWriter> video;
  if (!a.no_video) {
    io::Annotator annotator;
    if (cfg.site) annotator.SetOverlay(MakeSiteOverlay(*cfg.site));
    if (cfg.site && cfg.site->ground) {
      const site::GroundPlane g = *cfg.site->ground;
      annotator.SetGroundToImage([g](const cv::Point2d& m) { return g.ToPx(m); });
    }
    video = std::make_unique<io::AnnotatedVideoWriter>(
        a.out, source->Fps(), cv::Size(source->Width(), source->Height()), std::move(annotator));
  }
  std::map<std::string, int64_t> event_counts;
  std::map<uint64_t, core::Level> conflict_max_level;

  spdlog::info(
      "input {} ({}x{}, {:.1f} fps, {} frames), detector {}, pose {}, site {}, features "
      "{}, intention {}",
      input, source->Width(), source->Height(), source->Fps(), source->FrameCount(),
      cfg.detector.kind, cfg.schedule.pose ? cfg.pose.variant : "off",
      cfg.site ? cfg.site->path : "none",
      pipeline->FeatureMode().empty() ? "off" : pipeline->FeatureMode(),
      pipeline->IntentActive() ? "on" : "off");
  int64_t total = source->FrameCount();
  if (a.max_frames >= 0 && (total < 0 || a.max_frames < total)) total = a.max_frames;
  const auto t0 = std::chrono::steady_clock::now();
  core::Frame frame;
  int64_t n = 0, people = 0, poses = 0, ped_rows = 0, p_rows = 0;
  std::set<int> track_ids, ped_tracks, ped_tracks_p;
  const std::string video_id = fs::path(input).stem().string();
  // Per-frame times (docs/PERFORMANCE.md): the whole Process() call and each stage's share.
  int64_t last_t_us = 0;  // the last frame's time: the end-of-file V2X terminations
  std::vector<double> frame_ms;
  std::array<std::vector<double>, kNumStages> stage_frame_ms;
  // One frame's result: outputs, counters, progress.
  auto handle = [&](const core::Frame& frame, const core::FrameResult& r) {
    if (v2x_out) v2x_out->Tick(r.t_us, r.warnings, r.pedestrians, r.vehicles);
    last_t_us = r.t_us;
    for (const auto& e : r.warnings) {
      events->Write(warn::EventToJson(e));
      ++event_counts[core::EventKindName(e.kind)];
      core::Level& m = conflict_max_level[e.conflict_id];
      if (e.kind != core::EventKind::kCancel && e.level > m) m = e.level;
    }
    ++n;
    for (const auto& d : r.detections) people += d.cls == core::ObjectClass::kPerson;
    poses += static_cast<int64_t>(r.poses.size());
    for (const auto& t : r.tracks)
      if (t.state == core::TrackState::kConfirmed) track_ids.insert(t.id);
    for (const auto& p : r.pedestrians) {
      ++ped_rows;
      ped_tracks.insert(p.track_id);
      if (!p.p_cross.empty()) {
        ++p_rows;
        ped_tracks_p.insert(p.track_id);
      }
      if (csv)
        csv->Write(video_id.empty() ? "video" : video_id, std::to_string(p.track_id), r.frame_index,
                   p.features, p.has_pose, p.in_road ? 1 : 0, p.t_us);
    }
    jsonl.Write(io::ToJson(r));
    if (video) {
      char status[160];
      std::snprintf(status, sizeof(status),
                    "frame %lld  %zu detections  %zu tracks  %zu poses  %zu pedestrians",
                    static_cast<long long>(frame.index), r.detections.size(), r.tracks.size(),
                    r.poses.size(), r.pedestrians.size());
      video->Submit(frame.image_bgr.clone(), r, status);
    }
    if (progress) {
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      progress(n, total, n / std::max(s, 1e-9));
    }
  };
  auto feed = [&](const core::Frame& f) {
    if (replay) replay->FeedUntil(f.t_us * 1e-6, reports.get());
  };
  // Per-frame times: frame-to-decision (read -> result) and each stage's share of the frame.
  auto timed = [&](int64_t start_us, const std::array<double, kNumStages>& before) {
    frame_ms.push_back(static_cast<double>(SteadyMicros() - start_us) / 1e3);
    for (int s = 0; s < kNumStages; ++s)
      stage_frame_ms[s].push_back(pipeline->Stats().total_ms[s] - before[s]);
  };
  int64_t read = 0;
  if (a.sequential) {
    while ((a.max_frames < 0 || read < a.max_frames) && source->Read(&frame)) {
      ++read;
      const int64_t start_us = SteadyMicros();
      feed(frame);
      const std::array<double, kNumStages> before = pipeline->Stats().total_ms;
      core::FrameResult r = pipeline->Process(frame);
      timed(start_us, before);
      handle(frame, r);
    }
  } else {
    // Two threads (service/detect_ahead.h): the next frame's detection runs while this one is
    // finished; the same results as Process() in the same order.
    DetectAhead ahead(pipeline.get());
    auto next = [&] {
      const std::array<double, kNumStages> before = pipeline->Stats().total_ms;
      DetectAhead::Result out = ahead.Next(feed);
      timed(out.pushed_steady_us, before);
      handle(out.frame, out.result);
    };
    while ((a.max_frames < 0 || read < a.max_frames) && source->Read(&frame)) {
      ++read;
      ahead.Push(std::move(frame));
      frame = core::Frame();
      if (ahead.Pending() > 1) next();
    }
    while (ahead.Pending() > 0) next();
  }
  if (video) {
    video->Close();
    if (video->Failures() > 0) {
      spdlog::warn("annotated video {}: {} of {} frames could not be drawn or encoded",
                   video->Path(), video->Failures(), video->Failures() + video->Written());
    }
  }
  if (csv) csv->Close();
  // The file ended: a termination DENM for every conflict still broadcast (as a service does
  // at shutdown), so the pcap never ends on a live warning.
  if (v2x_out) v2x_out->TerminateActive(last_t_us);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto& st = pipeline->Stats();
  const auto& ss = source->Stats();
  nlohmann::json stages = nlohmann::json::object();
  for (int s = 0; s < kNumStages; ++s) {
    if (st.calls[s] == 0 && st.failures[s] == 0) continue;
    stages[StageName(s)] = {{"calls", st.calls[s]},
                            {"total_ms", st.total_ms[s]},
                            {"ms_per_call", st.calls[s] ? st.total_ms[s] / st.calls[s] : 0.0},
                            {"ms_per_frame", n ? st.total_ms[s] / n : 0.0},
                            {"ms_per_frame_p50", Percentile(stage_frame_ms[s], 0.50)},
                            {"ms_per_frame_p99", Percentile(stage_frame_ms[s], 0.99)},
                            {"failures", st.failures[s]}};
  }
  nlohmann::json outputs = {{"jsonl", a.out + "/frames.jsonl"},
                            {"video", video ? video->Path() : std::string()},
                            {"summary", a.out + "/summary.json"}};
  if (csv) outputs["features"] = a.out + "/features.csv";
  if (events) outputs["events"] = a.out + "/events.jsonl";
  if (v2x_out) outputs["pcap"] = a.pcap;
  nlohmann::json warnings = nullptr;
  if (pipeline->WarningsActive()) {
    nlohmann::json by_level = {{"advisory", 0}, {"warning", 0}, {"imminent", 0}};
    for (const auto& [id, level] : conflict_max_level)
      if (level != core::Level::kNone)
        by_level[core::LevelName(level)] = by_level[core::LevelName(level)].get<int>() + 1;
    warnings = {{"conflicts", conflict_max_level.size()},
                {"conflicts_by_max_level", by_level},
                {"events", event_counts},
                {"obu_vehicle_observations", st.obu_vehicles},
                {"obu_fused_with_camera_tracks", st.obu_fused}};
    if (reports) {
      const auto rs = reports->Stats();
      nlohmann::json rej = nlohmann::json::object();
      for (int k = 0; k < io::kNumReportRejects; ++k)
        if (rs.rejected[k] > 0)
          rej[io::ReportRejectName(static_cast<io::ReportReject>(k))] = rs.rejected[k];
      warnings["vehicle_reports"] = {{"file_lines_rejected", report_lines_rejected},
                                     {"accepted", rs.accepted},
                                     {"rejected", rej}};
    }
  }
  nlohmann::json summary = {{"input", input},
                            {"site", cfg.site ? cfg.site->path : ""},
                            {"feature_mode", pipeline->FeatureMode()},
                            {"intent", pipeline->IntentActive()},
                            {"frames", n},
                            {"wall_s", wall_s},
                            {"fps", n / std::max(wall_s, 1e-9)},
                            {"process_ms",
                             {{"p50", Percentile(frame_ms, 0.50)},
                              {"p99", Percentile(frame_ms, 0.99)},
                              {"max", Percentile(frame_ms, 1.0)}}},
                            {"pedestrians_per_s", ped_rows / std::max(wall_s, 1e-9)},
                            {"peak_rss_mb", PeakRssMb()},
                            {"person_detections", people},
                            {"poses", poses},
                            {"confirmed_tracks", track_ids.size()},
                            {"pedestrian_rows", ped_rows},
                            {"pedestrian_tracks", ped_tracks.size()},
                            {"p_cross_rows", p_rows},
                            {"p_cross_tracks", ped_tracks_p.size()},
                            {"pedestrians_pose_held", st.pedestrians_pose_held},
                            {"poses_skipped_budget", st.poses_skipped_budget},
                            {"poses_skipped_rate", st.poses_skipped_rate},
                            {"poses_far_from_crosswalks", st.poses_far},
                            {"poses_by_helper_thread", st.poses_by_helper},
                            {"pipeline_threads", a.sequential ? 1 : 2},
                            {"frames_tracker_predicted", st.detector_frames_predicted},
                            {"tracks_freed", st.tracks_freed},
                            {"decode_failures", ss.decode_failures},
                            {"video_frames_written", video ? video->Written() : 0},
                            {"video_frames_failed", video ? video->Failures() : 0},
                            {"warnings", warnings},
                            {"v2x", v2x_out ? v2x_out->Stats() : nlohmann::json(nullptr)},
                            {"stages", stages},
                            {"outputs", outputs}};
  std::ofstream(a.out + "/summary.json") << summary.dump(2) << "\n";
  return summary;
}

}  // namespace p2cws::service
