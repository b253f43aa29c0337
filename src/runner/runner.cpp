#include "runner/runner.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <map>
#include <set>

#include "core/error.h"
#include "core/log_throttle.h"
#include "core/system.h"
#include "pipeline/detect_ahead.h"

namespace p2cws::runner {

namespace {

// Nearest-rank percentile (q in (0, 1]; 1 = the maximum); 0 for no values.
double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::clamp<size_t>(rank, 1, v.size()) - 1];
}

}  // namespace

struct Runner::Counters {
  int64_t frames = 0, people = 0, poses = 0, ped_rows = 0, p_rows = 0;
  std::set<int> track_ids, ped_tracks, ped_tracks_p;
  std::vector<double> frame_ms;
  std::array<std::vector<double>, pipeline::kNumStages> stage_frame_ms;
  std::map<std::string, int64_t> event_counts;
  std::map<uint64_t, core::Level> conflict_max_level;
  int64_t last_t_us = 0, last_unix_us = 0;
};

Runner::~Runner() { Stop(); }

std::unique_ptr<Runner> Runner::Start(const RunnerConfig& config,
                                      io::VehicleReportValidator* reports, std::vector<Sink*> sinks,
                                      RunProgress progress) {
  if (config.pipeline_threads != 1 && config.pipeline_threads != 2)
    throw core::Error("runner: pipeline_threads must be 1 or 2");
  std::unique_ptr<Runner> r(new Runner());
  r->config_ = config;
  r->reports_ = reports;
  r->sinks_ = std::move(sinks);
  r->progress_ = std::move(progress);
  r->counters_ = std::make_unique<Counters>();
  r->start_steady_us_ = core::SteadyMicros();
  r->info_.input = config.source.uri;
  r->info_.live = config.runtime.live;
  if (!config.vehicle_reports_file.empty()) r->LoadReplay();
  if (!config.runtime.live) {
    // A file: everything is checked before the first frame, errors go to the caller.
    r->Begin(io::VideoSource::Open(config.source));
    return r;
  }
  // Live: the camera may not be there yet. The caller's control plane (status, health, signals)
  // runs from now on; the camera is opened, and the rest started, on a thread of its own.
  r->starter_ = std::thread([p = r.get()] { p->OpenLoop(); });
  return r;
}

void Runner::LoadReplay() {
  const pipeline::PipelineConfig& pc = config_.pipeline;
  const bool warnings = config_.pipeline_enabled && pc.site && pc.site->ground && pc.warn.enabled;
  if (!warnings)
    throw core::Error(config_.vehicle_reports_file +
                      ": vehicle reports need the warning stage (a site with a ground_plane)");
  if (!reports_) throw core::Error("runner: vehicle reports need a validator");
  io::VehicleReportLog log =
      io::ReadVehicleReportFile(config_.vehicle_reports_file, reports_->Config());
  for (size_t i = 0; i < log.errors.size(); ++i) {
    if (i < 10)
      spdlog::warn("{}", log.errors[i]);
    else if (i == 10)
      spdlog::warn("... and {} more bad lines", log.errors.size() - 10);
  }
  report_lines_rejected_ = static_cast<int64_t>(log.errors.size());
  spdlog::info("vehicle reports {}: {} reports, {} lines rejected", config_.vehicle_reports_file,
               log.reports.size(), log.errors.size());
  replay_ = std::make_unique<io::VehicleReportReplay>(std::move(log));
}

void Runner::OpenLoop() {
  io::VideoSourceConfig sc = config_.source;
  sc.wait_for_first_frame = false;  // one attempt per call: this loop backs off, and stops
  double delay_s = std::max(0.1, sc.reconnect_delay_s);
  core::LogThrottle throttle(3, 60);
  while (!stop_requested_) {
    std::unique_ptr<io::VideoSource> source;
    try {
      source = io::VideoSource::Open(sc);
    } catch (const core::Error& e) {
      {
        std::lock_guard<std::mutex> lock(start_mu_);
        camera_problem_ = std::string("camera unavailable: ") + e.what();
      }
      if (auto n = throttle.Allow("open"); n >= 0)
        spdlog::warn("runner: {} (retrying in {:.1f} s){}", e.what(), delay_s, core::Suppressed(n));
      std::unique_lock<std::mutex> lock(start_mu_);
      start_cv_.wait_for(lock, std::chrono::duration<double>(delay_s),
                         [&] { return stop_requested_.load(); });
      delay_s = std::min(2 * delay_s, std::max(delay_s, sc.reconnect_max_delay_s));
      continue;
    }
    try {
      Begin(std::move(source));
    } catch (...) {
      std::lock_guard<std::mutex> lock(start_mu_);
      fatal_ = std::current_exception();
      start_cv_.notify_all();
    }
    return;
  }
}

void Runner::Begin(std::unique_ptr<io::VideoSource> source) {
  pipeline::PipelineConfig pc = config_.pipeline;
  if (pc.site)
    site::CheckImageSize(*pc.site, source->Width(), source->Height(), config_.source.uri);
  pc.source_fps = source->Fps();
  pc.live = config_.runtime.live;  // the adaptive detect interval acts only on a live source
  // Live, OBU and CAM reports carry UNIX time (GNSS): the warning stage reads them at each
  // frame's unix_us. Offline, a recorded file is in the video's own time.
  pc.reports_unix_time = config_.runtime.live;
  if (config_.pipeline_enabled) {
    pipeline_ = pipeline::Pipeline::Create(pc);
    if (reports_) pipeline_->SetVehicleReports(reports_);
  }
  info_.input = config_.source.uri;
  info_.width_px = source->Width();
  info_.height_px = source->Height();
  info_.fps = source->Fps();
  info_.frame_count = source->FrameCount();
  info_.site = pc.site;
  info_.pipeline = pipeline_.get();
  info_.live = config_.runtime.live;
  info_.privacy = pc.privacy;
  for (Sink* s : sinks_) s->Open(info_);

  wall_origin_us_ = core::UnixMicros();
  steady_origin_us_ = core::SteadyMicros();
  std::vector<Runtime::SinkFn> fns = {[this](const ProcessedFrame& p) { Count(p); }};
  for (Sink* s : sinks_) fns.emplace_back([s](const ProcessedFrame& p) { s->Write(p); });
  std::unique_ptr<Runtime> rt =
      Runtime::Start(config_.runtime, std::move(source), MakeStaged(), std::move(fns));
  std::lock_guard<std::mutex> lock(start_mu_);
  runtime_ = std::move(rt);
  camera_problem_.clear();
  start_cv_.notify_all();
}

bool Runner::RightSize(const core::Frame& f) {
  if (f.image_bgr.empty() ||
      (f.image_bgr.cols == info_.width_px && f.image_bgr.rows == info_.height_px))
    return true;  // an empty image is the pipeline's to count (a decode failure)
  ++wrong_size_frames_;
  last_wrong_size_steady_us_ = core::SteadyMicros();
  const std::string what = "camera frames are " + std::to_string(f.image_bgr.cols) + "x" +
                           std::to_string(f.image_bgr.rows) + ", the run started at " +
                           std::to_string(info_.width_px) + "x" + std::to_string(info_.height_px) +
                           " (the site's size): frames skipped";
  {
    std::lock_guard<std::mutex> lock(start_mu_);
    wrong_size_problem_ = what;
  }
  static core::LogThrottle throttle(3, 60);
  if (auto n = throttle.Allow("size"); n >= 0)
    spdlog::warn("runner: frame {}: {}{}", f.index, what, core::Suppressed(n));
  return false;
}

StagedProcess Runner::MakeStaged() {
  if (!pipeline_ || config_.pipeline_threads == 1) {
    // One frame at a time: start holds it, finish stamps it and runs Process() (the stage times
    // go with it) — or, without a pipeline, hands the frame on with an empty result.
    StagedProcess staged;
    staged.depth = 1;
    auto pending = std::make_shared<std::optional<core::Frame>>();
    auto started = std::make_shared<int64_t>(0);
    staged.start = [this, pending, started](core::Frame f) {
      if (!RightSize(f)) return;
      *started = core::SteadyMicros();
      *pending = std::move(f);
    };
    staged.pending = [pending] { return pending->has_value() ? size_t{1} : size_t{0}; };
    staged.ready = [] { return true; };
    staged.finish = [this, pending, started] {
      core::Frame f = Stamp(std::move(**pending));
      pending->reset();
      if (!pipeline_) {
        ProcessedFrame p;
        p.start_steady_us = *started;
        p.result.frame_index = f.index;
        p.result.t_us = f.t_us;
        p.result.unix_us = f.unix_us;
        p.frame = std::move(f);
        return p;
      }
      const auto before = pipeline_->Stats().total_ms;
      FeedReports(f);
      core::FrameResult res = pipeline_->Process(f);
      return Timed(std::move(f), std::move(res), *started, before);
    };
    return staged;
  } else {
    ahead_ = std::make_unique<pipeline::DetectAhead>(pipeline_.get());
    StagedProcess staged;
    staged.start = [this](core::Frame f) {
      if (RightSize(f)) ahead_->Push(Stamp(std::move(f)));
    };
    staged.pending = [this] { return ahead_->Pending(); };
    staged.ready = [this] { return ahead_->FrontReady(); };
    staged.set_notify = [this](std::function<void()> notify) {
      ahead_->SetOnDetected(std::move(notify));
    };
    staged.finish = [this] {
      const auto before = pipeline_->Stats().total_ms;
      pipeline::DetectAhead::Result out =
          ahead_->Next([this](const core::Frame& f) { FeedReports(f); });
      return Timed(std::move(out.frame), std::move(out.result), out.pushed_steady_us, before);
    };
    return staged;
  }
}

core::Frame Runner::Stamp(core::Frame f) const {
  f.unix_us = config_.runtime.live ? wall_origin_us_ + (f.arrival_steady_us - steady_origin_us_)
                                   : config_.offline_unix_start_us + f.t_us;
  return f;
}

void Runner::FeedReports(const core::Frame& f) {
  if (!replay_) return;
  // The file is in source time; the validator on UNIX time when live.
  const double shift_s = config_.runtime.live ? static_cast<double>(f.unix_us - f.t_us) / 1e6 : 0.0;
  replay_->FeedUntil(static_cast<double>(f.t_us) * 1e-6, reports_, shift_s);
}

ProcessedFrame Runner::Timed(core::Frame frame, core::FrameResult result, int64_t start_steady_us,
                             const std::array<double, pipeline::kNumStages>& before) {
  ProcessedFrame p;
  p.start_steady_us = start_steady_us;
  const auto& st = pipeline_->Stats();
  p.stage_ms.resize(pipeline::kNumStages);
  for (int s = 0; s < pipeline::kNumStages; ++s) p.stage_ms[s] = st.total_ms[s] - before[s];
  {
    std::lock_guard<std::mutex> lock(stats_mu_);
    pstats_ = st;
  }
  p.frame = std::move(frame);
  p.result = std::move(result);
  return p;
}

void Runner::Count(const ProcessedFrame& p) {
  Counters& c = *counters_;
  const core::FrameResult& r = p.result;
  ++c.frames;
  c.last_t_us = r.t_us;
  c.last_unix_us = p.frame.unix_us;
  // Frame-to-decision: from when the worker started the frame (offline, a frame waits for the
  // worker first; live that wait is in the runtime's glass-to-result latency).
  const int64_t start_us = p.start_steady_us > 0 ? p.start_steady_us : p.frame.arrival_steady_us;
  if (p.done_steady_us > 0)
    c.frame_ms.push_back(static_cast<double>(p.done_steady_us - start_us) / 1e3);
  for (size_t s = 0; s < p.stage_ms.size() && s < c.stage_frame_ms.size(); ++s)
    c.stage_frame_ms[s].push_back(p.stage_ms[s]);
  for (const auto& e : r.warnings) {
    ++c.event_counts[core::EventKindName(e.kind)];
    core::Level& m = c.conflict_max_level[e.conflict_id];
    if (e.kind != core::EventKind::kCancel && e.level > m) m = e.level;
  }
  for (const auto& d : r.detections) c.people += d.cls == core::ObjectClass::kPerson;
  c.poses += static_cast<int64_t>(r.poses.size());
  for (const auto& t : r.tracks)
    if (t.state == core::TrackState::kConfirmed) c.track_ids.insert(t.id);
  for (const auto& ped : r.pedestrians) {
    ++c.ped_rows;
    c.ped_tracks.insert(ped.track_id);
    if (!ped.p_cross.empty()) {
      ++c.p_rows;
      c.ped_tracks_p.insert(ped.track_id);
    }
  }
  if (progress_) {
    const double s = static_cast<double>(core::SteadyMicros() - start_steady_us_) / 1e6;
    int64_t total = info_.frame_count;
    const int64_t max = config_.runtime.max_frames;
    if (max >= 0 && (total < 0 || max < total)) total = max;
    progress_(c.frames, total, static_cast<double>(c.frames) / std::max(s, 1e-9));
  }
}

Runtime* Runner::Started() const {
  std::lock_guard<std::mutex> lock(start_mu_);
  return runtime_.get();
}

void Runner::CheckStart() const {
  std::lock_guard<std::mutex> lock(start_mu_);
  if (fatal_) std::rethrow_exception(fatal_);
}

bool Runner::WaitFor(double seconds) const {
  Runtime* rt = nullptr;
  {
    std::unique_lock<std::mutex> lock(start_mu_);
    start_cv_.wait_for(lock, std::chrono::duration<double>(seconds),
                       [&] { return runtime_ || fatal_; });
    rt = runtime_.get();
  }
  return rt != nullptr && rt->WaitFor(seconds);
}

void Runner::Finish() {
  CheckStart();
  if (Runtime* rt = Started()) rt->Wait();
  Stop();
}

void Runner::Stop() {
  if (stopped_) return;
  stopped_ = true;
  {
    std::lock_guard<std::mutex> lock(start_mu_);
    stop_requested_ = true;
    start_cv_.notify_all();
  }
  if (starter_.joinable()) starter_.join();  // an open in progress ends within its timeout
  wall_s_ = static_cast<double>(core::SteadyMicros() - start_steady_us_) / 1e6;
  Runtime* rt = Started();
  if (!rt) return;  // the camera never opened: no frame, nothing to close
  rt->Stop();
  if (ahead_) ahead_.reset();  // joins the helper thread; the runtime no longer calls it
  RunEnd end;
  end.last_t_us = counters_->last_t_us;
  end.last_unix_us = counters_->last_unix_us;
  end.now_unix_us = core::UnixMicros();
  end.live = config_.runtime.live;
  for (Sink* s : sinks_) {
    try {
      s->Close(end);
    } catch (const std::exception& e) {
      spdlog::error("runner: closing an output failed: {}", e.what());
    }
  }
}

RuntimeStats Runner::Stats() const {
  if (Runtime* rt = Started()) return rt->Stats();
  RuntimeStats s;  // the camera is not open yet
  s.source_state = io::SourceState::kReconnecting;
  return s;
}

bool Runner::Progressing(double within_s) const {
  Runtime* rt = Started();
  return rt != nullptr && rt->Progressing(within_s);
}

std::optional<std::pair<int, int>> Runner::CameraSize() const {
  if (!Started()) return std::nullopt;
  return std::make_pair(info_.width_px, info_.height_px);
}

io::VideoSourceStats Runner::SourceStats() const {
  Runtime* rt = Started();
  return rt ? rt->Source().Stats() : io::VideoSourceStats{};
}

std::vector<std::string> Runner::Problems() const {
  std::vector<std::string> out;
  {
    std::lock_guard<std::mutex> lock(start_mu_);
    if (!runtime_ && !camera_problem_.empty()) out.push_back(camera_problem_);
    if (!runtime_ && camera_problem_.empty()) out.emplace_back("camera: connecting");
  }
  const int64_t last = last_wrong_size_steady_us_.load();
  if (last > 0 && core::SteadyMicros() - last < 2000000) {
    std::lock_guard<std::mutex> lock(start_mu_);
    out.push_back(wrong_size_problem_);
  }
  return out;
}

pipeline::PipelineStats Runner::PipelineStatsNow() const {
  std::lock_guard<std::mutex> lock(stats_mu_);
  return pstats_;
}

nlohmann::json Runner::Summary() const {
  using nlohmann::json;
  const Counters& c = *counters_;
  const pipeline::PipelineStats st = pipeline_ ? pipeline_->Stats() : pipeline::PipelineStats{};
  const int64_t n = c.frames;
  const double wall_s =
      stopped_ ? wall_s_ : static_cast<double>(core::SteadyMicros() - start_steady_us_) / 1e6;
  json stages = json::object();
  for (int s = 0; s < pipeline::kNumStages; ++s) {
    if (st.calls[s] == 0 && st.failures[s] == 0) continue;
    stages[pipeline::StageName(s)] = {
        {"calls", st.calls[s]},
        {"total_ms", st.total_ms[s]},
        {"ms_per_call", st.calls[s] ? st.total_ms[s] / st.calls[s] : 0.0},
        {"ms_per_frame", n ? st.total_ms[s] / n : 0.0},
        {"ms_per_frame_p50", Percentile(c.stage_frame_ms[s], 0.50)},
        {"ms_per_frame_p99", Percentile(c.stage_frame_ms[s], 0.99)},
        {"failures", st.failures[s]}};
  }
  json warnings = nullptr;
  if (pipeline_ && pipeline_->WarningsActive()) {
    json by_level = {{"advisory", 0}, {"warning", 0}, {"imminent", 0}};
    for (const auto& [id, level] : c.conflict_max_level)
      if (level != core::Level::kNone)
        by_level[core::LevelName(level)] = by_level[core::LevelName(level)].get<int>() + 1;
    warnings = {{"conflicts", c.conflict_max_level.size()},
                {"conflicts_by_max_level", by_level},
                {"events", c.event_counts},
                {"obu_vehicle_observations", st.obu_vehicles},
                {"obu_fused_with_camera_tracks", st.obu_fused}};
    if (reports_ && replay_) {
      const auto rs = reports_->Stats();
      json rej = json::object();
      for (int k = 0; k < io::kNumReportRejects; ++k)
        if (rs.rejected[k] > 0)
          rej[io::ReportRejectName(static_cast<io::ReportReject>(k))] = rs.rejected[k];
      warnings["vehicle_reports"] = {{"file_lines_rejected", report_lines_rejected_},
                                     {"accepted", rs.accepted},
                                     {"rejected", rej}};
    }
  }
  const std::string mode = pipeline_ ? pipeline_->FeatureMode() : std::string();
  json summary = {{"input", info_.input},
                  {"site", info_.site ? info_.site->path : ""},
                  {"feature_mode", mode},
                  {"intent", pipeline_ && pipeline_->IntentActive()},
                  {"frames", n},
                  {"wall_s", wall_s},
                  {"fps", static_cast<double>(n) / std::max(wall_s, 1e-9)},
                  {"process_ms",
                   {{"p50", Percentile(c.frame_ms, 0.50)},
                    {"p99", Percentile(c.frame_ms, 0.99)},
                    {"max", Percentile(c.frame_ms, 1.0)}}},
                  {"pedestrians_per_s", static_cast<double>(c.ped_rows) / std::max(wall_s, 1e-9)},
                  {"peak_rss_mb", core::PeakRssMb()},
                  {"person_detections", c.people},
                  {"poses", c.poses},
                  {"confirmed_tracks", c.track_ids.size()},
                  {"pedestrian_rows", c.ped_rows},
                  {"pedestrian_tracks", c.ped_tracks.size()},
                  {"p_cross_rows", c.p_rows},
                  {"p_cross_tracks", c.ped_tracks_p.size()},
                  {"pedestrians_pose_held", st.pedestrians_pose_held},
                  {"poses_skipped_budget", st.poses_skipped_budget},
                  {"poses_skipped_rate", st.poses_skipped_rate},
                  {"poses_far_from_crosswalks", st.poses_far},
                  {"poses_by_helper_thread", st.poses_by_helper},
                  {"pipeline_threads", config_.pipeline_threads},
                  {"frames_tracker_predicted", st.detector_frames_predicted},
                  {"detect_interval", st.detect_interval},
                  {"detect_interval_max_seen", st.detect_interval_max_seen},
                  {"tracks_freed", st.tracks_freed},
                  {"pedestrian_rows_tentative", st.tentative_rows},
                  {"static_track_frames", st.static_track_frames},
                  {"decode_failures", SourceStats().decode_failures},
                  {"frames_wrong_size", wrong_size_frames_.load()},
                  {"warnings", warnings},
                  {"v2x", nullptr},
                  {"stages", stages},
                  {"outputs", json::object()}};
  for (const Sink* s : sinks_) s->Summarise(&summary);
  return summary;
}

}  // namespace p2cws::runner
