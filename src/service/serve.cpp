#include "service/serve.h"

#include <spdlog/spdlog.h>
#include <systemd/sd-daemon.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "core/error.h"
#include "core/geo.h"
#include "core/paths.h"
#include "io/annotate.h"
#include "service/detect_ahead.h"
#include "service/fusion.h"
#include "service/log_throttle.h"
#include "service/pipeline.h"
#include "service/run.h"
#include "site/site.h"
#include "v2x/cam_receiver.h"
#include "v2x/udp.h"

namespace p2cws::service {
namespace {

using nlohmann::json;

// --- config parsing -------------------------------------------------------------------------

struct Section {
  std::string file;
  std::string prefix;  // "mqtt." etc.
  YAML::Node node;

  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw core::Error(file + ": " + prefix + key + ": " + what);
  }
  // An absent section (or `key:` with nothing after it) keeps every default.
  bool Absent() const { return !node || node.IsNull(); }
  void CheckKeys(const std::set<std::string>& allowed) const {
    if (Absent()) return;
    if (!node.IsMap()) throw core::Error(file + ": " + prefix + ": expected a map");
    for (const auto& kv : node) {
      const std::string k = kv.first.as<std::string>();
      if (!allowed.count(k)) Fail(k, "unknown key");
    }
  }
  template <class T>
  void Get(const std::string& key, T* out) const {
    if (Absent() || !node.IsMap() || !node[key]) return;
    try {
      *out = node[key].as<T>();
    } catch (const YAML::Exception&) {
      Fail(key, "has the wrong type (line " + std::to_string(node[key].Mark().line + 1) + ")");
    }
  }
  void Positive(const std::string& key, double* out) const {
    Get(key, out);
    if (!(*out > 0) || !std::isfinite(*out)) Fail(key, "must be > 0");
  }
  Section Sub(const std::string& key) const {
    return {file, prefix + key + ".", Absent() || !node.IsMap() ? YAML::Node() : node[key]};
  }
};

std::string Resolve(const std::string& base_file, const std::string& p) {
  // Relative paths in the config are relative to the working directory (as on the command line),
  // except when the file exists next to the config.
  if (p.empty() || p[0] == '/' || p.find("://") != std::string::npos || p.rfind("cam:", 0) == 0) {
    return p;
  }
  const std::string dir = base_file.substr(0, base_file.find_last_of('/') + 1);
  if (!dir.empty() && !core::FileExists(p) && core::FileExists(dir + p)) return dir + p;
  return p;
}

// --- helpers ---------------------------------------------------------------------------------

std::atomic<bool> g_signal_stop{false};
extern "C" void OnStopSignal(int) { g_signal_stop = true; }

LogThrottle& Throttle() {
  static LogThrottle t(3, 60);
  return t;
}

// Glass-to-warning accounting and fan-out: stamps the frame's glass time and the validity, then
// hands the message to MQTT and the dashboard.
class WarningFanout {
 public:
  WarningFanout(MqttLink* link, Dashboard* dash, double validity_s)
      : link_(link), dash_(dash), validity_s_(validity_s) {}
  void Emit(WarningMessage w, const ProcessedFrame& p) {
    w.capture_steady_us = p.frame.arrival_steady_us;
    if (w.observation_t_us == 0) w.observation_t_us = p.frame.t_us;
    const int64_t now_us = SteadyMicros();
    w.issued_unix_ms = UnixMillis();
    w.expires_unix_ms =
        w.issued_unix_ms +
        (w.capture_steady_us + static_cast<int64_t>(validity_s_ * 1e6) - now_us) / 1000;
    if (dash_) dash_->OnWarning(w);
    if (link_) link_->PublishWarning(std::move(w));
    ++emitted_;
  }
  int64_t Emitted() const { return emitted_; }

 private:
  MqttLink* link_;
  Dashboard* dash_;
  double validity_s_;
  std::atomic<int64_t> emitted_{0};
};

// Vehicle fusion gate: GNSS (~1-3 m) plus the foot-point error of a box on the ground plane.
constexpr double kFusionGateM = 3.0;

// Ground position of a box's foot point (bottom centre) through the site homography; unknown
// without one. The scene stage's estimate replaces this once the pipeline provides it.
cv::Point2d GroundOf(const std::optional<site::Site>& site, const core::BoxTlwhPx& b) {
  if (!site || !site->ground) return {kUnknown, kUnknown};
  return site->ground->ToM({b.CenterX(), b.Bottom()});
}

// P(crossing) of a pedestrian at the horizon nearest 1.5 s (the paper's prediction horizon).
double PCrossing(const core::PedestrianResult& p, const std::vector<double>& horizons_s) {
  if (p.p_cross.empty()) return kUnknown;
  size_t best = 0;
  for (size_t i = 1; i < p.p_cross.size() && i < horizons_s.size(); ++i) {
    if (std::abs(horizons_s[i] - 1.5) < std::abs(horizons_s[best] - 1.5)) best = i;
  }
  return p.p_cross[best];
}

std::vector<PedestrianObject> Pedestrians(const core::FrameResult& r,
                                          const std::optional<site::Site>& site) {
  std::vector<PedestrianObject> out;
  if (!r.pedestrians.empty()) {  // the scene / intention stages ran: their values
    for (const auto& pr : r.pedestrians) {
      PedestrianObject p;
      p.id = pr.track_id;
      p.box_px = pr.box;
      p.position_m = pr.ground_m ? *pr.ground_m : GroundOf(site, pr.box);
      if (pr.ground_m) p.speed_mps = std::hypot(pr.velocity_mps.x, pr.velocity_mps.y);
      p.p_crossing = PCrossing(pr, r.horizons_s);
      out.push_back(p);
    }
    return out;
  }
  for (const auto& t : r.tracks) {
    if (t.cls != core::ObjectClass::kPerson || t.state != core::TrackState::kConfirmed) continue;
    PedestrianObject p;
    p.id = t.id;
    p.box_px = t.box;
    p.position_m = GroundOf(site, t.box);
    out.push_back(p);
  }
  return out;
}

// The warning engine's event (core/warning.h, decided inside the pipeline) as the wire message.
// Conflict ids are the engine's, prefixed with this run's start time so that ids stay unique
// across restarts of the unit.
WarningMessage FromEvent(const core::WarningEvent& e, const std::string& run_tag) {
  WarningMessage w;
  w.conflict_id = run_tag + "-" + std::to_string(e.conflict_id);
  w.kind = e.kind == core::EventKind::kNew      ? WarningKind::kNew
           : e.kind == core::EventKind::kCancel ? WarningKind::kCancel
                                                : WarningKind::kUpdate;
  w.level = e.level == core::Level::kImminent  ? WarningLevel::kImminent
            : e.level == core::Level::kWarning ? WarningLevel::kWarning
                                               : WarningLevel::kAdvisory;
  w.crosswalk_id = e.crosswalk_id;
  w.pedestrian_id = static_cast<int>(e.pedestrian_id);
  w.pedestrian_m = e.pedestrian_position_m;
  w.vehicle_id =
      e.vehicle_label.empty() ? "cam-" + std::to_string(e.vehicle_id) : "obu-" + e.vehicle_label;
  w.vehicle_m = e.vehicle_position_m;
  w.conflict_in_s = static_cast<double>(e.conflict_t_us - e.t_us) / 1e6;
  w.conflict_point_m = e.conflict_point_m;
  w.time_to_conflict_s = e.time_to_conflict_s;
  w.p_crossing = e.p_cross.value_or(kUnknown);
  w.observation_t_us = e.t_us;
  return w;
}

json HealthJson(const ServeConfig& c, const RuntimeStats& rt, const MqttLink* link,
                bool progressing) {
  json reasons = json::array();
  if (rt.source_state != io::SourceState::kOk) {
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
          {"frames_processed", rt.frames_processed}};
}

}  // namespace

ServeConfig LoadServeConfig(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw core::Error("service config '" + path + "': cannot read file");
  } catch (const YAML::ParserException& e) {
    throw core::Error("service config '" + path + "': YAML error at line " +
                      std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw core::Error("service config '" + path + "': top level must be a map");
  ServeConfig c;
  c.path = path;
  const Section top{path, "", root};
  top.CheckKeys({"rsu_id", "source", "site", "pipeline", "mqtt", "http", "vehicle_reports",
                 "runtime", "scripted_warnings", "vehicle_reports_file", "watchdog_progress_s",
                 "status_period_s", "run_for_s", "description", "v2x"});
  top.Get("rsu_id", &c.rsu_id);
  if (c.rsu_id.empty() || c.rsu_id.find_first_of("/+# ") != std::string::npos) {
    top.Fail("rsu_id", "must be non-empty without '/', '+', '#' or spaces (it names MQTT topics)");
  }
  top.Get("site", &c.site_path);
  c.site_path = Resolve(path, c.site_path);
  top.Get("scripted_warnings", &c.scripted_warnings);
  c.scripted_warnings = Resolve(path, c.scripted_warnings);
  top.Get("vehicle_reports_file", &c.vehicle_reports_file);
  c.vehicle_reports_file = Resolve(path, c.vehicle_reports_file);
  top.Positive("watchdog_progress_s", &c.watchdog_progress_s);
  top.Positive("status_period_s", &c.status_period_s);
  top.Get("run_for_s", &c.run_for_s);

  const Section src = top.Sub("source");
  if (!root["source"]) top.Fail("source", "is required (a camera URL, cam:N, a file or a folder)");
  src.CheckKeys({"uri", "loop", "realtime", "reconnect_delay_s", "reconnect_max_delay_s",
                 "reconnect_jitter", "open_timeout_s", "read_timeout_s", "frozen_after_s",
                 "frozen_reconnect_s", "max_consecutive_failures", "fallback_fps"});
  c.source.reconnect_attempts = -1;  // a service reconnects forever
  c.source.wait_for_first_frame = true;
  src.Get("uri", &c.source.uri);
  if (c.source.uri.empty()) src.Fail("uri", "is required");
  if (c.source.uri == "demo") c.source.uri = core::DemoVideo();
  c.source.uri = Resolve(path, c.source.uri);
  src.Get("loop", &c.source.loop);
  src.Get("realtime", &c.source.realtime);
  src.Positive("reconnect_delay_s", &c.source.reconnect_delay_s);
  src.Positive("reconnect_max_delay_s", &c.source.reconnect_max_delay_s);
  src.Get("reconnect_jitter", &c.source.reconnect_jitter);
  src.Positive("open_timeout_s", &c.source.open_timeout_s);
  src.Positive("read_timeout_s", &c.source.read_timeout_s);
  src.Positive("frozen_after_s", &c.source.frozen_after_s);
  src.Positive("frozen_reconnect_s", &c.source.frozen_reconnect_s);
  src.Get("max_consecutive_failures", &c.source.max_consecutive_failures);
  src.Positive("fallback_fps", &c.source.fallback_fps);

  const Section pipe = top.Sub("pipeline");
  pipe.CheckKeys({"enabled", "config", "pose_variant", "threads"});
  pipe.Get("enabled", &c.pipeline_enabled);
  pipe.Get("config", &c.pipeline_config);
  c.pipeline_config = Resolve(path, c.pipeline_config);
  pipe.Get("pose_variant", &c.pose_variant);
  pipe.Get("threads", &c.threads);

  const Section mq = top.Sub("mqtt");
  mq.CheckKeys({"enabled", "host", "port", "topic_prefix", "client_id", "username", "password",
                "password_file", "tls", "keepalive_s", "warning_validity_s", "objects_rate_hz",
                "status_period_s", "reconnect_min_s", "reconnect_max_s", "max_buffered_conflicts",
                "subscribe_vehicle_reports", "vehicle_reports_topic"});
  c.mqtt_enabled = static_cast<bool>(root["mqtt"]);
  mq.Get("enabled", &c.mqtt_enabled);
  c.mqtt.rsu_id = c.rsu_id;
  mq.Get("host", &c.mqtt.host);
  mq.Get("port", &c.mqtt.port);
  mq.Get("topic_prefix", &c.mqtt.topic_prefix);
  mq.Get("client_id", &c.mqtt.client_id);
  mq.Get("username", &c.mqtt.username);
  mq.Get("password", &c.mqtt.password);
  std::string password_file;
  mq.Get("password_file", &password_file);
  if (!password_file.empty()) {
    std::ifstream f(Resolve(path, password_file));
    if (!f) mq.Fail("password_file", "cannot read '" + password_file + "'");
    std::getline(f, c.mqtt.password);
  }
  const Section tls = mq.Sub("tls");
  tls.CheckKeys({"enabled", "ca_file", "cert_file", "key_file", "insecure"});
  c.mqtt.tls.enabled = static_cast<bool>(mq.node && mq.node["tls"]);
  tls.Get("enabled", &c.mqtt.tls.enabled);
  tls.Get("ca_file", &c.mqtt.tls.ca_file);
  tls.Get("cert_file", &c.mqtt.tls.cert_file);
  tls.Get("key_file", &c.mqtt.tls.key_file);
  tls.Get("insecure", &c.mqtt.tls.insecure);
  mq.Get("keepalive_s", &c.mqtt.keepalive_s);
  mq.Positive("warning_validity_s", &c.mqtt.warning_validity_s);
  mq.Positive("objects_rate_hz", &c.mqtt.objects_rate_hz);
  mq.Positive("status_period_s", &c.mqtt.status_period_s);
  mq.Positive("reconnect_min_s", &c.mqtt.reconnect_min_s);
  mq.Positive("reconnect_max_s", &c.mqtt.reconnect_max_s);
  mq.Get("max_buffered_conflicts", &c.mqtt.max_buffered_conflicts);
  mq.Get("subscribe_vehicle_reports", &c.mqtt.subscribe_vehicle_reports);
  mq.Get("vehicle_reports_topic", &c.mqtt.vehicle_reports_topic);

  const Section http = top.Sub("http");
  http.CheckKeys({"enabled", "bind", "port", "jpeg_rate_hz", "jpeg_quality"});
  http.Get("enabled", &c.http_enabled);
  http.Get("bind", &c.http.bind_address);
  http.Get("port", &c.http.port);
  http.Positive("jpeg_rate_hz", &c.http.jpeg_rate_hz);
  http.Get("jpeg_quality", &c.http.jpeg_quality);
  c.http.site_path = c.site_path;

  const Section vr = top.Sub("vehicle_reports");
  vr.CheckKeys({"max_message_bytes", "max_distance_m", "max_speed_mps", "max_accel_mps2",
                "max_age_s", "max_future_s", "max_rate_hz", "expiry_s", "max_vehicles"});
  vr.Get("max_message_bytes", &c.vehicle_reports.max_message_bytes);
  vr.Positive("max_distance_m", &c.vehicle_reports.max_distance_m);
  vr.Positive("max_speed_mps", &c.vehicle_reports.max_speed_mps);
  vr.Positive("max_accel_mps2", &c.vehicle_reports.max_accel_mps2);
  vr.Positive("max_age_s", &c.vehicle_reports.max_age_s);
  vr.Get("max_future_s", &c.vehicle_reports.max_future_s);
  vr.Positive("max_rate_hz", &c.vehicle_reports.max_rate_hz);
  vr.Positive("expiry_s", &c.vehicle_reports.expiry_s);
  vr.Get("max_vehicles", &c.vehicle_reports.max_vehicles);

  const Section v2 = top.Sub("v2x");
  v2.CheckKeys({"enabled", "forward_host", "forward_port", "station_id", "clock", "pcap",
                "cam_listen_port", "cam_bind"});
  c.v2x_enabled = static_cast<bool>(root["v2x"]);
  v2.Get("enabled", &c.v2x_enabled);
  v2.Get("forward_host", &c.v2x.udp_host);
  int fport = 0;
  v2.Get("forward_port", &fport);
  if (fport < 0 || fport > 65535) v2.Fail("forward_port", "must be in [0, 65535]");
  c.v2x.udp_port = static_cast<uint16_t>(fport);
  v2.Get("station_id", &c.v2x.station_id);
  std::string clock = "unsynchronised";
  v2.Get("clock", &clock);
  if (clock != "synchronised" && clock != "unsynchronised")
    v2.Fail("clock", "must be synchronised or unsynchronised");
  c.v2x_clock_synchronised = clock == "synchronised";
  v2.Get("pcap", &c.v2x.pcap);
  c.v2x.pcap = Resolve(path, c.v2x.pcap);
  v2.Get("cam_listen_port", &c.cam_listen_port);
  if (c.cam_listen_port < 0 || c.cam_listen_port > 65535)
    v2.Fail("cam_listen_port", "must be in [0, 65535]");
  v2.Get("cam_bind", &c.cam_bind);
  if (c.v2x_enabled && c.v2x.udp_host.empty() && c.v2x.pcap.empty())
    v2.Fail("forward_host", "give forward_host/forward_port or pcap (where the messages go)");

  const Section rt = top.Sub("runtime");
  rt.CheckKeys({"live", "publish_queue", "max_frames", "pipeline_threads"});
  // A file that is not paced in real time is an offline run: drop nothing.
  const bool is_stream =
      c.source.uri.find("://") != std::string::npos || c.source.uri.rfind("cam:", 0) == 0;
  c.runtime.live = is_stream || c.source.realtime;
  rt.Get("live", &c.runtime.live);
  rt.Get("publish_queue", &c.runtime.publish_queue);
  rt.Get("max_frames", &c.runtime.max_frames);
  rt.Get("pipeline_threads", &c.pipeline_threads);
  if (c.pipeline_threads != 1 && c.pipeline_threads != 2)
    rt.Fail("pipeline_threads", "must be 1 or 2");
  return c;
}

std::vector<ScriptedWarning> LoadScriptedWarnings(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error("scripted warnings '" + path + "': cannot open");
  std::vector<ScriptedWarning> out;
  std::string line;
  int n = 0;
  auto point = [](const json& j) {
    return j.is_array() && j.size() == 2 ? cv::Point2d(j[0].get<double>(), j[1].get<double>())
                                         : cv::Point2d(kUnknown, kUnknown);
  };
  while (std::getline(in, line)) {
    ++n;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path + ":" + std::to_string(n);
    const json j = json::parse(line, nullptr, false);
    if (j.is_discarded() || !j.is_object()) throw core::Error(where + ": not a JSON object");
    try {
      ScriptedWarning s;
      s.t_s = j.at("t_s").get<double>();
      WarningMessage& w = s.msg;
      w.conflict_id = j.at("conflict_id").get<std::string>();
      const std::string kind = j.value("kind", "update");
      w.kind = kind == "new"      ? WarningKind::kNew
               : kind == "cancel" ? WarningKind::kCancel
                                  : WarningKind::kUpdate;
      const std::string level = j.value("level", "warning");
      w.level = level == "imminent"   ? WarningLevel::kImminent
                : level == "advisory" ? WarningLevel::kAdvisory
                                      : WarningLevel::kWarning;
      w.crosswalk_id = j.value("crosswalk_id", "");
      w.pedestrian_id = j.value("pedestrian_id", -1);
      w.pedestrian_m = point(j.value("pedestrian_m", json()));
      w.vehicle_id = j.value("vehicle_id", "");
      w.vehicle_m = point(j.value("vehicle_m", json()));
      w.conflict_in_s = j.value("conflict_in_s", kUnknown);
      w.conflict_point_m = point(j.value("conflict_point_m", json()));
      w.time_to_conflict_s = j.value("time_to_conflict_s", kUnknown);
      w.p_crossing = j.value("p_crossing", kUnknown);
      out.push_back(std::move(s));
    } catch (const json::exception& e) {
      throw core::Error(where + ": " + e.what());
    }
  }
  std::stable_sort(out.begin(), out.end(), [](const ScriptedWarning& a, const ScriptedWarning& b) {
    return a.t_s < b.t_s;
  });
  return out;
}

std::string PipelineMetricsText(const PipelineStats& p) {
  std::ostringstream o;
  o << "# HELP p2cws_stage_ms_total Wall time per pipeline stage, milliseconds\n"
       "# TYPE p2cws_stage_ms_total counter\n";
  for (int s = 0; s < kNumStages; ++s) {
    o << "p2cws_stage_ms_total{stage=\"" << StageName(s) << "\"} " << p.total_ms[s] << "\n";
  }
  o << "# HELP p2cws_stage_failures_total Frames / crops on which a stage threw\n"
       "# TYPE p2cws_stage_failures_total counter\n";
  for (int s = 0; s < kNumStages; ++s) {
    o << "p2cws_stage_failures_total{stage=\"" << StageName(s) << "\"} " << p.failures[s] << "\n";
  }
  o << "# HELP p2cws_pedestrians_skipped_total Pose estimates skipped (budget, rate)\n"
       "# TYPE p2cws_pedestrians_skipped_total counter\n"
    << "p2cws_pedestrians_skipped_total{why=\"budget\"} " << p.poses_skipped_budget << "\n"
    << "p2cws_pedestrians_skipped_total{why=\"rate\"} " << p.poses_skipped_rate << "\n";
  return o.str();
}

int64_t ResidentBytes() {
  std::ifstream f("/proc/self/statm");
  int64_t pages_total = 0, pages_resident = 0;
  if (!(f >> pages_total >> pages_resident)) return 0;
  return pages_resident * static_cast<int64_t>(sysconf(_SC_PAGESIZE));
}

std::string MetricsText(const RuntimeStats& rt, const io::VideoSourceStats& src,
                        const MqttStats* mqtt, BrokerState broker,
                        const io::VehicleReportStats& reports, size_t vehicles,
                        int64_t warnings_emitted) {
  std::ostringstream o;
  auto metric = [&](const char* name, const char* type, const char* help) {
    o << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n";
  };
  metric("p2cws_up", "gauge", "1 while the service runs");
  o << "p2cws_up 1\n";
  metric("p2cws_frames_total", "counter", "Frames by fate");
  o << "p2cws_frames_total{fate=\"captured\"} " << rt.frames_in << "\n"
    << "p2cws_frames_total{fate=\"processed\"} " << rt.frames_processed << "\n"
    << "p2cws_frames_total{fate=\"dropped_capture\"} " << rt.dropped_capture << "\n"
    << "p2cws_frames_total{fate=\"dropped_publish\"} " << rt.dropped_publish << "\n"
    << "p2cws_frames_total{fate=\"failed\"} " << rt.process_failures << "\n";
  metric("p2cws_fps", "gauge", "Frames per second over the last window");
  o << "p2cws_fps{kind=\"in\"} " << rt.fps_in << "\np2cws_fps{kind=\"processed\"} "
    << rt.fps_processed << "\n";
  metric("p2cws_latency_ms", "gauge", "Arrival-to-processed latency, milliseconds");
  o << "p2cws_latency_ms{quantile=\"0.5\"} " << rt.latency_p50_ms << "\n"
    << "p2cws_latency_ms{quantile=\"0.99\"} " << rt.latency_p99_ms << "\n";
  metric("p2cws_camera_state", "gauge", "1 for the current camera state");
  for (auto s : {io::SourceState::kOk, io::SourceState::kReconnecting, io::SourceState::kFrozen,
                 io::SourceState::kEnded}) {
    o << "p2cws_camera_state{state=\"" << io::SourceStateName(s) << "\"} "
      << (rt.source_state == s ? 1 : 0) << "\n";
  }
  metric("p2cws_camera_events_total", "counter", "Camera faults");
  o << "p2cws_camera_events_total{event=\"decode_failure\"} " << src.decode_failures << "\n"
    << "p2cws_camera_events_total{event=\"reconnect\"} " << src.reconnects << "\n"
    << "p2cws_camera_events_total{event=\"reconnect_failure\"} " << src.reconnect_failures << "\n"
    << "p2cws_camera_events_total{event=\"stale_frame\"} " << src.stale_frames << "\n"
    << "p2cws_camera_events_total{event=\"frozen\"} " << src.frozen_events << "\n"
    << "p2cws_camera_events_total{event=\"loop\"} " << src.loops << "\n";
  metric("p2cws_mqtt_connected", "gauge", "1 while connected to the broker");
  o << "p2cws_mqtt_connected " << (broker == BrokerState::kConnected ? 1 : 0) << "\n";
  if (mqtt) {
    metric("p2cws_mqtt_warnings_total", "counter", "Warning messages by outcome");
    o << "p2cws_mqtt_warnings_total{outcome=\"in\"} " << mqtt->warnings_in << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"sent\"} " << mqtt->warnings_sent << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"acked\"} " << mqtt->warnings_acked << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"expired\"} " << mqtt->warnings_expired << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"coalesced\"} " << mqtt->warnings_coalesced << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"dropped_full\"} " << mqtt->warnings_dropped_full
      << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"resent\"} " << mqtt->warnings_resent << "\n";
    metric("p2cws_mqtt_objects_total", "counter", "Object lists");
    o << "p2cws_mqtt_objects_total{outcome=\"sent\"} " << mqtt->objects_sent << "\n"
      << "p2cws_mqtt_objects_total{outcome=\"skipped\"} " << mqtt->objects_skipped << "\n";
    metric("p2cws_mqtt_connections_total", "counter", "Broker connection events");
    o << "p2cws_mqtt_connections_total{event=\"connect\"} " << mqtt->connects << "\n"
      << "p2cws_mqtt_connections_total{event=\"failure\"} " << mqtt->connect_failures << "\n"
      << "p2cws_mqtt_connections_total{event=\"disconnect\"} " << mqtt->disconnects << "\n";
    metric("p2cws_glass_to_mqtt_ms", "gauge", "Camera arrival to warning publish, milliseconds");
    o << "p2cws_glass_to_mqtt_ms{quantile=\"0.5\"} " << mqtt->glass_to_mqtt_p50_ms << "\n"
      << "p2cws_glass_to_mqtt_ms{quantile=\"0.99\"} " << mqtt->glass_to_mqtt_p99_ms << "\n";
  }
  metric("p2cws_warnings_emitted_total", "counter", "Warnings handed to the publishers");
  o << "p2cws_warnings_emitted_total " << warnings_emitted << "\n";
  metric("p2cws_vehicle_reports_total", "counter", "OBU vehicle reports");
  o << "p2cws_vehicle_reports_total{outcome=\"accepted\"} " << reports.accepted << "\n";
  metric("p2cws_vehicle_reports_rejected_total", "counter", "Rejected reports by reason");
  for (int i = 0; i < io::kNumReportRejects; ++i) {
    o << "p2cws_vehicle_reports_rejected_total{reason=\""
      << io::ReportRejectName(static_cast<io::ReportReject>(i)) << "\"} " << reports.rejected[i]
      << "\n";
  }
  metric("p2cws_vehicles_tracked", "gauge", "OBU vehicles currently tracked");
  o << "p2cws_vehicles_tracked " << vehicles << "\n";
  metric("p2cws_resident_bytes", "gauge", "Resident set size");
  o << "p2cws_resident_bytes " << ResidentBytes() << "\n";
  return o.str();
}

ServeSummary RunService(const ServeConfig& c, std::atomic<bool>* stop, WarningProducer producer) {
  const auto t0 = std::chrono::steady_clock::now();
  // Site: its reference position lets OBUs send lat/lon.
  std::optional<site::Site> site;
  if (!c.site_path.empty()) site = site::LoadSite(c.site_path);
  io::VehicleReportConfig vr_cfg = c.vehicle_reports;
  if (site && site->reference) vr_cfg.reference = site->reference;
  io::VehicleReportValidator reports(vr_cfg);

  // A recorded OBU file (e.g. sites/vtest-obu.jsonl) replayed by the video's own time, shifted
  // onto the live time base, into the same validator the MQTT link feeds.
  std::vector<io::VehicleReport> replay;
  if (!c.vehicle_reports_file.empty()) {
    io::VehicleReportLog log = io::ReadVehicleReportFile(c.vehicle_reports_file, vr_cfg);
    for (const auto& e : log.errors) spdlog::warn("serve: {}", e);
    replay = std::move(log.reports);
    std::stable_sort(
        replay.begin(), replay.end(),
        [](const io::VehicleReport& a, const io::VehicleReport& b) { return a.t_s < b.t_s; });
  }
  size_t next_replay = 0;
  std::vector<ScriptedWarning> scripted;
  if (!c.scripted_warnings.empty()) scripted = LoadScriptedWarnings(c.scripted_warnings);

  spdlog::info("serve: opening source {}", c.source.uri);
  auto source = io::VideoSource::Open(c.source);
  if (site) site::CheckImageSize(*site, source->Width(), source->Height(), c.source.uri);

  std::unique_ptr<Pipeline> pipeline;
  if (c.pipeline_enabled) {
    PipelineConfig pc = LoadPipelineConfig(c.pipeline_config);
    if (!c.pose_variant.empty()) pc.pose.variant = c.pose_variant;
    if (c.threads > 0) pc.detector.num_threads = pc.pose.num_threads = c.threads;
    pc.source_fps = source->Fps();
    pc.live = c.runtime.live;  // the adaptive detect interval acts only on a live source
    pipeline = Pipeline::Create(pc);
    pipeline->SetVehicleReports(&reports);
  }

  // V2X out (DENM per conflict, CPM of the camera's objects) and CAMs in.
  std::unique_ptr<V2xPublisher> v2x_out;
  int64_t last_v2x_t_us = 0;  // written on the publisher thread, read after it has stopped
  std::unique_ptr<v2x::UdpReceiver> cam_socket;
  std::unique_ptr<v2x::CamReceiver> cam_receiver;
  std::atomic<bool> cam_stop{false};
  std::thread cam_thread;
  std::atomic<int64_t> cams_submitted{0};
  // Stops and joins the CAM thread on every way out, an exception included (a joinable
  // std::thread destroyed would terminate the process).
  struct JoinOnExit {
    std::atomic<bool>* stop;
    std::thread* thread;
    JoinOnExit(std::atomic<bool>* s, std::thread* t) : stop(s), thread(t) {}
    JoinOnExit(const JoinOnExit&) = delete;
    JoinOnExit& operator=(const JoinOnExit&) = delete;
    ~JoinOnExit() {
      if (thread->joinable()) {
        *stop = true;
        thread->join();
      }
    }
  } cam_join{&cam_stop, &cam_thread};
  if (c.v2x_enabled) {
    if (!site || !site->reference)
      throw core::Error(c.path + ": v2x: needs `site:` with a reference_position (docs/SITE.md)");
    V2xOutOptions o = c.v2x;
    o.origin = *site->reference;
    // Live frames carry UNIX time; offline ones the file's time from 0, started at "now".
    o.utc_start_us = c.runtime.live ? 0 : UnixMillis() * 1000;
    o.clock_synchronised = c.v2x_clock_synchronised;
    v2x_out = std::make_unique<V2xPublisher>(o);
    if (!c.v2x_clock_synchronised)
      spdlog::warn("serve: v2x: the clock is not marked synchronised: no DENM/CPM is sent");
    if (c.cam_listen_port > 0) {
      cam_socket = std::make_unique<v2x::UdpReceiver>(c.cam_bind, c.cam_listen_port);
      v2x::CamReceiverConfig cc;
      cam_receiver = std::make_unique<v2x::CamReceiver>(cc, *site->reference);
      // CAMs are GNSS-timed (UNIX time): the validator's clock in live mode.
      cam_thread = std::thread([&] {
        while (!cam_stop.load()) {
          const auto d = cam_socket->Receive(100);
          if (!d) continue;
          const int64_t now_us = UnixMillis() * 1000;
          const auto res = cam_receiver->Receive(d->bytes.data(), d->bytes.size(), now_us);
          if (!res.report) continue;
          const v2x::VehicleReport& v = *res.report;
          io::VehicleReport r;
          r.id = "its-" + std::to_string(v.station_id);
          r.t_s = static_cast<double>(v.t_us) / 1e6;
          r.position_m = v.position_m;
          r.speed_mps = std::isfinite(v.speed_mps) ? v.speed_mps : 0.0;
          r.heading_deg = std::isfinite(v.heading_deg) ? v.heading_deg : 0.0;
          r.velocity_mps = core::DirectionFromHeadingDeg(r.heading_deg) * r.speed_mps;
          if (std::isfinite(v.length_m) && std::isfinite(v.width_m) && v.length_m > 0 &&
              v.width_m > 0) {
            r.length_m = v.length_m;
            r.width_m = v.width_m;
            r.has_size = true;
          }
          if (reports.Submit(r, static_cast<double>(now_us) / 1e6).accepted) ++cams_submitted;
        }
      });
    }
  }

  std::unique_ptr<MqttLink> link;
  if (c.mqtt_enabled) {
    // OBU reports carry UNIX time (GNSS); the receiver clock is the system clock.
    link = MqttLink::Start(c.mqtt, &reports,
                           [] { return static_cast<double>(UnixMillis()) / 1000.0; });
  }

  // The pipeline's own counters, copied after each frame on the worker thread (Pipeline is
  // single-threaded) for /metrics.
  std::mutex pstats_mu;
  PipelineStats pstats;
  std::unique_ptr<Runtime> runtime;  // declared before the dashboard callbacks use it
  std::atomic<Runtime*> rt_ptr{nullptr};
  std::unique_ptr<Dashboard> dash;
  WarningFanout* fanout_ptr = nullptr;
  auto health = [&]() -> json {
    Runtime* rt = rt_ptr.load();
    if (rt == nullptr) return {{"healthy", false}, {"reasons", {"starting"}}};
    return HealthJson(c, rt->Stats(), link.get(), rt->Progressing(c.watchdog_progress_s));
  };
  auto metrics = [&]() -> std::string {
    Runtime* rt = rt_ptr.load();
    if (rt == nullptr) return "p2cws_up 1\n";
    const MqttStats ms = link ? link->Stats() : MqttStats{};
    std::string text =
        MetricsText(rt->Stats(), rt->Source().Stats(), link ? &ms : nullptr,
                    link ? link->State() : BrokerState::kDisconnected, reports.Stats(),
                    reports.NumVehicles(), fanout_ptr ? fanout_ptr->Emitted() : 0);
    if (pipeline) {
      std::lock_guard<std::mutex> lock(pstats_mu);
      text += PipelineMetricsText(pstats);
    }
    return text;
  };
  if (c.http_enabled) dash = Dashboard::Start(c.http, health, metrics);
  WarningFanout fanout(link.get(), dash.get(), c.mqtt.warning_validity_s);
  fanout_ptr = &fanout;

  io::Annotator annotator;
  size_t next_scripted = 0;
  int64_t last_dash_us = 0;
  // Live, the site's time base is UNIX time (what GNSS-timed OBU reports carry): frames are
  // re-stamped with their arrival on the wall clock, mapped once at start from the monotonic
  // clock so that they stay monotonic. Offline runs keep the file's clock.
  const int64_t wall_origin_us = UnixMillis() * 1000;
  const int64_t steady_origin_us = SteadyMicros();
  const std::string run_tag = std::to_string(UnixMillis());
  // Frames reach the pipeline in the site's time base; OBU reports recorded in file time are
  // fed up to each frame's file time just before the frame is finished.
  auto restamp = [&](core::Frame f) {  // a copy shares the image
    if (c.runtime.live) f.t_us = wall_origin_us + (f.arrival_steady_us - steady_origin_us);
    return f;
  };
  auto feed = [&](int64_t file_t_us, int64_t site_t_us) {
    const double shift_s = static_cast<double>(site_t_us - file_t_us) / 1e6;
    while (next_replay < replay.size() && replay[next_replay].t_s <= file_t_us / 1e6) {
      io::VehicleReport r = replay[next_replay++];
      r.t_s += shift_s;
      reports.Submit(r, r.t_s);  // received when it was sent: the file was recorded at 10 Hz
    }
  };
  auto process = [&](const core::Frame& f_in) -> core::FrameResult {
    const core::Frame f = restamp(f_in);
    feed(f_in.t_us, f.t_us);
    if (pipeline) {
      core::FrameResult r = pipeline->Process(f);
      std::lock_guard<std::mutex> lock(pstats_mu);
      pstats = pipeline->Stats();
      return r;
    }
    core::FrameResult r;
    r.frame_index = f.index;
    r.t_us = f.t_us;
    return r;
  };
  // Two pipeline threads (runtime.pipeline_threads: 2): the worker starts a frame's detection
  // on DetectAhead's thread and finishes the frame before it meanwhile.
  std::unique_ptr<DetectAhead> ahead;
  std::map<int64_t, int64_t> file_t_us;  // frame index -> its file time, while in the pipeline
  StagedProcess staged;
  if (pipeline && c.pipeline_threads == 2) {
    ahead = std::make_unique<DetectAhead>(pipeline.get());
    staged.start = [&](core::Frame f_in) {
      file_t_us[f_in.index] = f_in.t_us;
      ahead->Push(restamp(std::move(f_in)));
    };
    staged.pending = [&] { return ahead->Pending(); };
    staged.ready = [&] { return ahead->FrontReady(); };
    staged.set_notify = [&](std::function<void()> notify) {
      ahead->SetOnDetected(std::move(notify));
    };
    staged.finish = [&] {
      int64_t file_t = 0;
      DetectAhead::Result out = ahead->Next([&](const core::Frame& f) {
        const auto it = file_t_us.find(f.index);
        file_t = it != file_t_us.end() ? it->second : f.t_us;
        if (it != file_t_us.end()) file_t_us.erase(it);
        feed(file_t, f.t_us);
      });
      // The sinks see the frame as it came (file time), as with Process() above.
      out.frame.t_us = file_t;
      {
        std::lock_guard<std::mutex> lock(pstats_mu);
        pstats = pipeline->Stats();
      }
      ProcessedFrame p;
      p.frame = std::move(out.frame);
      p.result = std::move(out.result);
      return p;
    };
  }
  // The runtime's threads call into `ahead`: stop them before `ahead` goes, on every way out.
  struct StopRuntimeFirst {
    std::unique_ptr<Runtime>* rt;
    ~StopRuntimeFirst() {
      if (*rt) (*rt)->Stop();
    }
  } stop_runtime_first{&runtime};
  auto outputs = [&](const ProcessedFrame& p) {
    const double t_s = static_cast<double>(p.frame.t_us) / 1e6;
    while (next_scripted < scripted.size() && scripted[next_scripted].t_s <= t_s) {
      fanout.Emit(scripted[next_scripted++].msg, p);
    }
    for (const core::WarningEvent& e : p.result.warnings) fanout.Emit(FromEvent(e, run_tag), p);
    if (v2x_out) {
      v2x_out->Tick(p.result.t_us, p.result.warnings, p.result.pedestrians, p.result.vehicles);
      last_v2x_t_us = p.result.t_us;
    }
    if (producer) {
      for (auto& w : producer(p)) fanout.Emit(std::move(w), p);
    }
    std::vector<PedestrianObject> peds = Pedestrians(p.result, site);
    if (link) {
      ObjectList o;
      o.frame_index = p.frame.index;
      o.observation_t_us = p.frame.t_us;
      o.unix_ms = UnixMillis();
      o.pedestrians = peds;
      std::vector<VehicleObject> camera;
      for (const auto& t : p.result.tracks) {
        if (!core::IsVehicle(t.cls) || t.state != core::TrackState::kConfirmed) continue;
        VehicleObject v;
        v.id = "cam-" + std::to_string(t.id);
        v.source = "camera";
        v.cls = t.cls;
        v.camera_track_id = t.id;
        v.position_m = GroundOf(site, t.box);
        camera.push_back(v);
      }
      // With a ground plane the pipeline's warning stage already fused the vehicles it decided
      // on: publish exactly those (one rule, one answer); otherwise fuse here.
      o.vehicles =
          !p.result.vehicles.empty()
              ? VehicleObjects(p.result)
              : FuseVehicles(camera, reports.Vehicles(static_cast<double>(UnixMillis()) / 1000.0),
                             kFusionGateM);
      link->PublishObjects(o);
    }
    if (dash &&
        p.done_steady_us - last_dash_us >= static_cast<int64_t>(1e6 / c.http.jpeg_rate_hz)) {
      last_dash_us = p.done_steady_us;
      cv::Mat canvas = p.frame.image_bgr.clone();
      annotator.Draw(p.result, "frame " + std::to_string(p.frame.index), &canvas);
      dash->UpdateFrame(p.frame.image_bgr, canvas, std::move(peds), p.frame.index);
    }
  };

  g_signal_stop = false;
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  struct sigaction old_term {
  }, old_int{};
  sigaction(SIGTERM, &sa, &old_term);
  sigaction(SIGINT, &sa, &old_int);

  runtime = ahead ? Runtime::Start(c.runtime, std::move(source), std::move(staged), {outputs})
                  : Runtime::Start(c.runtime, std::move(source), process, {outputs});
  rt_ptr = runtime.get();
  spdlog::info("serve: running ({} mode){}", c.runtime.live ? "live" : "offline",
               c.run_for_s > 0 ? fmt::format(", for {} s", c.run_for_s) : "");

  uint64_t watchdog_usec = 0;
  const bool watchdog = sd_watchdog_enabled(0, &watchdog_usec) > 0;
  bool ready_sent = false;
  ServeSummary summary;
  auto last_status = std::chrono::steady_clock::now() - std::chrono::hours(1);
  auto last_watchdog = last_status;
  while (true) {
    if (runtime->WaitFor(0.1)) {
      summary.stop_reason = "source ended";
      break;
    }
    const auto now = std::chrono::steady_clock::now();
    if (g_signal_stop || (stop && *stop)) {
      summary.stop_reason = "signal";
      break;
    }
    if (c.run_for_s > 0 && std::chrono::duration<double>(now - t0).count() >= c.run_for_s) {
      summary.stop_reason = "run_for_s";
      break;
    }
    const bool progressing = runtime->Progressing(c.watchdog_progress_s);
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
    if (now - last_status >= std::chrono::duration<double>(c.status_period_s)) {
      last_status = now;
      const RuntimeStats rs = runtime->Stats();
      json h = HealthJson(c, rs, link.get(), progressing);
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
          spdlog::warn("serve: degraded: {}{}", h["reasons"].dump(), Suppressed(n));
        }
      }
    }
  }
  sd_notify(0, "STOPPING=1");
  spdlog::info("serve: stopping ({})", summary.stop_reason);
  runtime->Stop();
  summary.runtime = runtime->Stats();
  summary.source = runtime->Source().Stats();
  if (link) {
    link->Stop(2.0);  // cancels the active warnings, offline status, flush
    summary.mqtt = link->Stats();
  }
  rt_ptr = nullptr;
  if (dash) dash->Stop();
  sigaction(SIGTERM, &old_term, nullptr);
  sigaction(SIGINT, &old_int, nullptr);
  if (cam_thread.joinable()) {
    cam_stop = true;
    cam_thread.join();
  }
  if (v2x_out) {
    // The publisher thread has stopped: terminate what is still announced (like the MQTT
    // cancels above), at the time base's "now" (live) or the last frame's time (offline).
    const int64_t t_end = c.runtime.live ? UnixMillis() * 1000 : last_v2x_t_us;
    const int n = v2x_out->TerminateActive(t_end);
    if (n > 0) spdlog::info("serve: v2x: {} conflict(s) terminated at shutdown", n);
    summary.v2x = v2x_out->Stats();
    if (cam_receiver) {
      summary.v2x["cam_received"] = cam_receiver->stats().received;
      summary.v2x["cam_accepted"] = cam_receiver->stats().accepted;
      summary.v2x["cam_rejected"] = cam_receiver->stats().rejected_total();
      summary.v2x["cam_reports_accepted"] = cams_submitted.load();
    }
    spdlog::info("serve: v2x {}", summary.v2x.dump());
  }
  summary.reports = reports.Stats();
  summary.warnings_emitted = fanout.Emitted();
  summary.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  summary.peak_rss_mb = PeakRssMb();
  if (pipeline) {
    const PipelineStats& ps = pipeline->Stats();  // the runtime has stopped: no writer left
    const double frames = std::max<double>(1.0, static_cast<double>(ps.frames));
    nlohmann::json stages = nlohmann::json::object();
    for (int k = 0; k < kNumStages; ++k) stages[StageName(k)] = ps.total_ms[k] / frames;
    summary.pipeline = {
        {"threads", c.pipeline_threads},
        {"frames", ps.frames},
        {"pedestrian_rows", ps.pedestrian_rows},
        {"pedestrians_per_s", static_cast<double>(ps.pedestrian_rows) / summary.wall_s},
        {"poses", ps.calls[kStagePose]},
        {"poses_by_helper_thread", ps.poses_by_helper},
        {"poses_far_from_crosswalks", ps.poses_far},
        {"poses_skipped_rate", ps.poses_skipped_rate},
        {"frames_tracker_predicted", ps.detector_frames_predicted},
        {"detect_interval", ps.detect_interval},
        {"detect_interval_max_seen", ps.detect_interval_max_seen},
        {"stage_ms_per_frame", stages}};
  }
  return summary;
}

}  // namespace p2cws::service
