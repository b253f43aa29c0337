#include "service/serve.h"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <optional>

#include "core/error.h"
#include "core/log_throttle.h"
#include "core/system.h"
#include "pipeline/pipeline.h"
#include "runner/conflict_sink.h"
#include "runner/runner.h"
#include "runner/sinks.h"
#include "service/cam_input.h"
#include "service/instance_lock.h"
#include "service/metrics.h"
#include "service/signal_input.h"
#include "site/site.h"
#include "v2x/security/secured.h"

namespace p2cws::service {
namespace {

using nlohmann::json;

// --- helpers ---------------------------------------------------------------------------------

std::atomic<bool> g_signal_stop{false};
extern "C" void OnStopSignal(int) { g_signal_stop = true; }

core::LogThrottle& Throttle() {
  static core::LogThrottle t(3, 60);
  return t;
}

json HealthJson(const ServeConfig& c, const runner::Runner& runner, const MqttLink* link) {
  const runner::RuntimeStats rt = runner.Stats();
  const bool progressing = runner.Progressing(c.watchdog_progress_s);
  json reasons = json::array();
  for (const std::string& p : runner.Problems()) reasons.push_back(p);
  if (rt.source_state != io::SourceState::kOk && reasons.empty()) {
    reasons.push_back(std::string("camera ") + io::SourceStateName(rt.source_state));
  }
  if (rt.frames_processed == 0) {
    reasons.push_back("starting: no frame processed yet");
  } else if (!progressing) {
    reasons.push_back("no frame processed in " +
                      std::to_string(static_cast<int>(c.watchdog_progress_s)) + " s");
  }
  if (link && link->State() != BrokerState::kConnected) reasons.push_back("broker disconnected");
  return {{"healthy", reasons.empty()},
          {"reasons", reasons},
          {"rsu_id", c.rsu_id},
          {"camera_state", io::SourceStateName(rt.source_state)},
          {"broker_state", link ? BrokerStateName(link->State()) : "disabled"},
          {"fps_in", rt.fps_in},
          {"fps_processed", rt.fps_processed},
          {"dropped_frames", rt.dropped_capture + rt.dropped_publish},
          {"latency_p50_ms", rt.latency_p50_ms},
          {"latency_p99_ms", rt.latency_p99_ms},
          {"frames_processed", rt.frames_processed},
          {"v2x_security", !c.v2x_enabled             ? "disabled"
                           : c.v2x.security.enabled() ? "signed"
                                                      : "unsigned"}};
}

// Status to MQTT and systemd, readiness and the watchdog, until the source ends, a signal or
// `stop`, or run_for_s. Returns why it stopped.
std::string ControlLoop(const ServeConfig& c, const runner::Runner& runner, MqttLink* link,
                        const std::optional<site::Site>& site, std::atomic<bool>* stop,
                        std::chrono::steady_clock::time_point t0) {
  uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
  bool ready_sent = false;
  auto last_status = std::chrono::steady_clock::now() - std::chrono::hours(1);
  auto last_watchdog = last_status;
  while (true) {
    runner.CheckStart();  // live: what failed once the camera opened ends the service (exit 2)
    if (runner.WaitFor(0.1)) return "source ended";
    const auto now = std::chrono::steady_clock::now();
    if (g_signal_stop || (stop && *stop)) return "signal";
    if (c.run_for_s > 0 && std::chrono::duration<double>(now - t0).count() >= c.run_for_s)
      return "run_for_s";
    const bool progressing = runner.Progressing(c.watchdog_progress_s);
    if (progressing && !ready_sent) {
      sd_notify(0, "READY=1");
      ready_sent = true;
    }
    // The watchdog is fed only while frames are actually processed: a hung camera or pipeline
    // makes systemd restart the unit.
    if (watchdog && progressing &&
        now - last_watchdog >= std::chrono::microseconds(watchdog_usec / 2)) {
      sd_notify(0, "WATCHDOG=1");
      last_watchdog = now;
    }
    if (now - last_status < std::chrono::duration<double>(c.status_period_s)) continue;
    last_status = now;
    const runner::RuntimeStats rs = runner.Stats();
    json h = HealthJson(c, runner, link);
    if (link) {
      json status = h;
      status["state"] = h["healthy"].get<bool>() ? "online" : "degraded";
      if (site && site->reference) {
        status["reference_position"] = {{"lat_deg", site->reference->lat_deg},
                                        {"lon_deg", site->reference->lon_deg}};
      }
      status.erase("healthy");
      link->SetStatus(status);
    }
    const std::string line = fmt::format(
        "{} fps in, {:.1f} processed, camera {}, broker {}", rs.fps_in, rs.fps_processed,
        io::SourceStateName(rs.source_state), link ? BrokerStateName(link->State()) : "disabled");
    sd_notify(0, ("STATUS=" + line).c_str());
    if (!h["healthy"].get<bool>()) {
      if (auto n = Throttle().Allow("degraded"); n >= 0) {
        spdlog::warn("serve: degraded: {}{}", h["reasons"].dump(), core::Suppressed(n));
      }
    }
  }
}

// The runner's configuration from the service's.
// "<rsu_id>-" with what a file name should not hold replaced by '_'.
std::string ClipPrefix(const std::string& rsu_id) {
  std::string p = rsu_id;
  for (char& ch : p)
    if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '-' && ch != '_' && ch != '.')
      ch = '_';
  return p + "-";
}

runner::RunnerConfig RunnerConfigOf(const ServeConfig& c) {
  runner::RunnerConfig rc;
  rc.source = c.source;
  rc.pipeline_enabled = c.pipeline_enabled;
  if (c.pipeline_enabled) {
    rc.pipeline = pipeline::LoadPipelineConfig(c.pipeline_config);
    if (!c.pose_variant.empty()) rc.pipeline.pose.variant = c.pose_variant;
    if (c.threads > 0) rc.pipeline.detector.num_threads = rc.pipeline.pose.num_threads = c.threads;
  }
  if (c.privacy_faces) rc.pipeline.privacy.faces = *c.privacy_faces;
  rc.runtime = c.runtime;
  rc.pipeline_threads = c.pipeline_threads;
  rc.vehicle_reports_file = c.vehicle_reports_file;
  rc.offline_unix_start_us = core::UnixMicros();  // a file played by the service starts now
  return rc;
}

// The service's keys of the summary (beside the runner's).
void AddServiceSummary(const runner::Runner& runner, const MqttStats& mqtt,
                       const io::VehicleReportStats& reports, int64_t emitted, json* s) {
  const runner::RuntimeStats rt = runner.Stats();
  const io::VideoSourceStats src = runner.SourceStats();
  (*s)["runtime"] = {{"captured", rt.frames_in},
                     {"processed", rt.frames_processed},
                     {"dropped_capture", rt.dropped_capture},
                     {"dropped_publish", rt.dropped_publish},
                     {"failed", rt.process_failures},
                     {"latency_ms", {{"p50", rt.latency_p50_ms}, {"p99", rt.latency_p99_ms}}}};
  (*s)["camera"] = {{"decode_failures", src.decode_failures},
                    {"reconnects", src.reconnects},
                    {"stale_frames", src.stale_frames},
                    {"loops", src.loops}};
  (*s)["warnings_emitted"] = emitted;
  (*s)["mqtt"] = {{"sent", mqtt.warnings_sent},
                  {"acked", mqtt.warnings_acked},
                  {"expired", mqtt.warnings_expired},
                  {"connects", mqtt.connects},
                  {"glass_to_mqtt_ms",
                   {{"p50", mqtt.glass_to_mqtt_p50_ms}, {"p99", mqtt.glass_to_mqtt_p99_ms}}}};
  (*s)["vehicle_reports"] = {{"received", reports.received},
                             {"accepted", reports.accepted},
                             {"rejected", reports.Rejected()}};
}

// The `record:` files: the same sinks as `p2cws run`.
struct RecordSinks {
  explicit RecordSinks(const ServeConfig& c)
      : frames(c.record_dir + "/frames.jsonl", runner::JsonlSink::Records::kFrames),
        features(c.record_dir + "/features.csv"),
        events(c.record_dir + "/events.jsonl", runner::JsonlSink::Records::kEvents),
        video(c.record_dir) {}
  void Add(const ServeConfig& c, std::vector<runner::Sink*>* sinks) {
    std::error_code ec;
    std::filesystem::create_directories(c.record_dir, ec);
    if (ec) throw core::Error(c.path + ": record.dir: cannot create '" + c.record_dir + "'");
    for (runner::Sink* s :
         {static_cast<runner::Sink*>(&frames), static_cast<runner::Sink*>(&features),
          static_cast<runner::Sink*>(&events)})
      sinks->push_back(s);
    if (c.record_video) sinks->push_back(&video);
  }
  runner::JsonlSink frames;
  runner::FeatureCsvSink features;
  runner::JsonlSink events;
  runner::AnnotatedVideoSink video;
};

// The dashboard's check of an edited site: drawn for the camera's image size, which is known
// once the source is open (nullopt until then: saving is refused).
std::string CheckSiteForCamera(const site::Site& s, std::optional<std::pair<int, int>> size) {
  if (!size) return "the camera is not open yet, so its image size is unknown: try again";
  const auto [w, h] = *size;
  if (s.width_px == w && s.height_px == h) return "";
  return "image_size_px: the site is drawn for " + std::to_string(s.width_px) + "x" +
         std::to_string(s.height_px) + " but the camera delivers " + std::to_string(w) + "x" +
         std::to_string(h) + " (the unit would not start with it)";
}

}  // namespace

json RunService(const ServeConfig& c, std::atomic<bool>* stop, WarningProducer producer) {
  const auto t0 = std::chrono::steady_clock::now();
  // SIGTERM / SIGINT from the first instant: a stop while models load or the camera is away
  // still ends with the summary and exit 0.
  g_signal_stop = false;
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  struct sigaction old_term {
  }, old_int{};
  sigaction(SIGTERM, &sa, &old_term);
  sigaction(SIGINT, &sa, &old_int);
  struct RestoreSignals {
    struct sigaction *term, *intr;
    ~RestoreSignals() {
      sigaction(SIGTERM, term, nullptr);
      sigaction(SIGINT, intr, nullptr);
    }
  } restore{&old_term, &old_int};
  // One instance per unit identity (service/instance_lock.h): a second one would share the
  // HTTP port, the MQTT client id and the status topic.
  const auto lock = InstanceLock::Acquire(c.state_dir, c.rsu_id);
  // Site: its reference position lets OBUs send lat/lon, and V2X positions are relative to it.
  std::optional<site::Site> site;
  if (!c.site_path.empty()) site = site::LoadSite(c.site_path);
  io::VehicleReportConfig vr_cfg = c.vehicle_reports;
  if (site && site->reference) vr_cfg.reference = site->reference;
  io::VehicleReportValidator reports(vr_cfg);
  LiveSink::Options lo;
  if (!c.scripted_warnings.empty()) lo.scripted = LoadScriptedWarnings(c.scripted_warnings);
  lo.warning_validity_s = c.mqtt.warning_validity_s;
  lo.jpeg_rate_hz = c.http.jpeg_rate_hz;
  lo.run_tag = std::to_string(core::UnixMillis());
  lo.producer = std::move(producer);
  runner::RunnerConfig rc = RunnerConfigOf(c);

  std::vector<runner::Sink*> sinks;
  // V2X out (DENM per conflict, CPM of the camera's objects) and CAMs in.
  std::optional<runner::V2xSink> v2x;
  std::unique_ptr<CamInput> cams;
  std::shared_ptr<SignalInput> signals;  // the SPATEM states: to the engine, on /metrics
  if (c.v2x_enabled) {
    if (!site || !site->reference)
      throw core::Error(c.path + ": v2x: needs `site:` with a reference_position (docs/SITE.md)");
    runner::V2xOutOptions o = c.v2x;
    o.clock_synchronised = c.v2x_clock_synchronised;
    std::unique_ptr<v2x::sec::SecuredReceiver> verifier, signal_verifier;
    if (o.security.enabled()) {
      // Checked now, before anything starts: a bad file is a start-up error (exit 2).
      const v2x::sec::Credentials cred = v2x::sec::Credentials::Load(
          {o.security.certificate, o.security.key, o.security.trust}, core::UnixMicros());
      spdlog::info("serve: v2x: signing with {} (HashedId8 {}), trust: {} certificate(s)",
                   o.security.certificate, v2x::sec::Hex(cred.at_id), cred.trust.size());
      v2x::sec::SecuredReceiverConfig vc;
      vc.require_signed = c.v2x_require_signed;
      verifier = std::make_unique<v2x::sec::SecuredReceiver>(cred.trust, vc);
      signal_verifier = std::make_unique<v2x::sec::SecuredReceiver>(cred.trust, vc);
      o.security.certificate_request = std::make_shared<std::atomic<bool>>(false);
    } else {
      spdlog::info("serve: v2x: unsigned (no v2x.security)");
    }
    v2x.emplace(o, *site->reference);
    if (!c.v2x_clock_synchronised)
      spdlog::warn("serve: v2x: the clock is not marked synchronised: no DENM/CPM is sent");
    if (c.cam_listen_port > 0)
      cams = std::make_unique<CamInput>(
          c.cam_bind, c.cam_listen_port, *site->reference, &reports, std::move(verifier),
          [request = o.security.certificate_request] {
            if (request) *request = true;  // a newcomer: our next CPM carries the certificate
          });
    if (c.mapem_listen_port > 0 || c.spatem_listen_port > 0) {
      SignalInputConfig sc;
      sc.intersection_id = c.intersection_id;
      signals = std::make_shared<SignalInput>(c.cam_bind, c.mapem_listen_port, c.spatem_listen_port,
                                              std::move(signal_verifier), sc);
      rc.pipeline.warn.signals = signals;  // the engine reads the fresh states at each frame
    }
  }
  std::unique_ptr<MqttLink> link;
  if (c.mqtt_enabled) {
    // OBU reports carry UNIX time (GNSS); the receiver clock is the system clock.
    link = MqttLink::Start(c.mqtt, &reports,
                           [] { return static_cast<double>(core::UnixMillis()) / 1000.0; });
  }
  std::atomic<runner::Runner*> rt_ptr{nullptr};
  std::unique_ptr<Dashboard> dash;
  LiveSink* live_ptr = nullptr;
  auto health = [&]() -> json {
    runner::Runner* r = rt_ptr.load();
    if (r == nullptr) return {{"healthy", false}, {"reasons", {"starting"}}};
    return HealthJson(c, *r, link.get());
  };
  auto metrics = [&]() -> std::string {
    runner::Runner* r = rt_ptr.load();
    if (r == nullptr) return "p2cws_up 1\n";
    const MqttStats ms = link ? link->Stats() : MqttStats{};
    std::string text =
        MetricsText(r->Stats(), r->SourceStats(), link ? &ms : nullptr,
                    link ? link->State() : BrokerState::kDisconnected, reports.Stats(),
                    reports.NumVehicles(), live_ptr ? live_ptr->Emitted() : 0);
    if (r->Pipeline()) text += PipelineMetricsText(r->PipelineStatsNow());
    if (cams) text += cams->MetricsText();
    if (signals) text += signals->MetricsText();
    return text;
  };
  if (c.http_enabled) {
    DashboardConfig http = c.http;
    // The history pages read the conflict store; the report is written under the state dir.
    if (c.analytics_enabled) http.analytics_db = c.analytics_db;
    http.state_dir = c.state_dir;
    if (site) http.map = SiteMapJson(*site);  // the bird's-eye map (GET /api/map)
    http.validate_site = [&rt_ptr](const site::Site& s) {
      runner::Runner* r = rt_ptr.load();
      return CheckSiteForCamera(s, r ? r->CameraSize() : std::nullopt);
    };
    dash = Dashboard::Start(http, health, metrics);
  }
  LiveSink live(std::move(lo), link.get(), dash.get(), &reports, site);
  live_ptr = &live;
  sinks.push_back(&live);
  if (v2x) sinks.push_back(&*v2x);
  std::optional<RecordSinks> record;
  if (!c.record_dir.empty()) record.emplace(c).Add(c, &sinks);
  // The conflict record: opened before the runner so that the engine's conflict ids continue
  // the store's (unique per unit across restarts).
  std::optional<runner::ConflictSink> conflicts;
  if (c.analytics_enabled) {
    runner::ConflictSinkOptions co;
    co.store.path = c.analytics_db;
    co.store.retention_days = c.analytics_retention_days;
    co.store.max_megabytes = c.analytics_max_megabytes;
    co.rsu_id = c.rsu_id;
    co.camera = c.camera_id;
    co.clips.enabled = c.analytics_clips;
    co.clips.name_prefix = ClipPrefix(c.rsu_id);
    co.clips.max_total_megabytes = c.analytics_max_clip_megabytes;
    co.clips.block_when_full = !c.runtime.live;  // a file replayed: nothing dropped
    if (link)
      co.on_conflict = [l = link.get()](const analytics::ConflictRecord& r) {
        l->PublishConflict(analytics::ToJson(r));
      };
    conflicts.emplace(std::move(co));
    conflicts->OpenStore();
    rc.pipeline.warn.engine.first_conflict_id = conflicts->MaxStoredConflictId() + 1;
    sinks.push_back(&*conflicts);
  }

  spdlog::info("serve: opening source {}", c.source.uri);
  std::unique_ptr<runner::Runner> runner = runner::Runner::Start(rc, &reports, sinks);
  rt_ptr = runner.get();
  spdlog::info("serve: running ({} mode){}", c.runtime.live ? "live" : "offline",
               c.run_for_s > 0 ? fmt::format(", for {} s", c.run_for_s) : "");
  const std::string reason = ControlLoop(c, *runner, link.get(), site, stop, t0);
  sd_notify(0, "STOPPING=1");
  spdlog::info("serve: stopping ({})", reason);
  runner->Stop();  // closes the sinks: V2X terminates what is still broadcast
  MqttStats mqtt_stats;
  if (link) {
    link->Stop(2.0);  // cancels the active warnings, offline status, flush
    mqtt_stats = link->Stats();
  }
  rt_ptr = nullptr;
  if (dash) dash->Stop();
  if (cams) {
    cams->Stop();
    v2x->AddStats(cams->Stats());
  }
  json summary = runner->Summary();
  summary["stop_reason"] = reason;
  if (signals) {
    signals->Stop();
    const v2x::SignalReceiverStats ss = signals->Stats();
    summary["mapem_spatem"] = {{"received", ss.received},
                               {"mapem_accepted", ss.mapem_accepted},
                               {"spatem_accepted", ss.spatem_accepted},
                               {"rejected", ss.rejected_total()},
                               {"signal_groups", signals->Latest().size()}};
    if (signals->secured()) {
      const v2x::sec::SecurityStats s = signals->SecurityStats();
      int64_t refused = 0;
      for (int64_t n : s.rejected) refused += n;
      summary["mapem_spatem"]["signature_verified"] = s.verified;
      summary["mapem_spatem"]["security_rejected"] = refused;
    }
  }
  summary["wall_s"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  AddServiceSummary(*runner, mqtt_stats, reports.Stats(), live.Emitted(), &summary);
  if (v2x) spdlog::info("serve: v2x {}", summary["v2x"].dump());
  if (record) {
    summary["outputs"]["summary"] = c.record_dir + "/summary.json";
    std::ofstream(c.record_dir + "/summary.json") << summary.dump(2) << "\n";
  }
  return summary;
}

}  // namespace p2cws::service
