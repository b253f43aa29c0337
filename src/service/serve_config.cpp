#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>

#include "core/error.h"
#include "core/paths.h"
#include "core/yaml_file.h"
#include "service/http_policy.h"
#include "service/serve.h"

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
      const std::string k = core::KeyText(
          kv.first, prefix.empty() ? file : file + ": " + prefix.substr(0, prefix.size() - 1));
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

void LoadSource(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
  const Section src = top.Sub("source");
  if (!top.node["source"])
    top.Fail("source", "is required (a camera URL, cam:N, a file or a folder)");
  src.CheckKeys({"uri", "loop", "realtime", "reconnect_delay_s", "reconnect_max_delay_s",
                 "reconnect_jitter", "open_timeout_s", "read_timeout_s", "frozen_after_s",
                 "frozen_reconnect_s", "max_consecutive_failures", "fallback_fps"});
  c.source.reconnect_attempts = -1;  // a service reconnects forever
  c.source.wait_for_first_frame = true;
  src.Get("uri", &c.source.uri);
  if (c.source.uri.empty()) src.Fail("uri", "is required");
  if (c.source.uri != "demo") c.source.uri = Resolve(path, c.source.uri);  // io maps "demo"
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
}

void LoadPipeline(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
  const Section pipe = top.Sub("pipeline");
  pipe.CheckKeys({"enabled", "config", "pose_variant", "threads"});
  pipe.Get("enabled", &c.pipeline_enabled);
  pipe.Get("config", &c.pipeline_config);
  c.pipeline_config = Resolve(path, c.pipeline_config);
  pipe.Get("pose_variant", &c.pose_variant);
  pipe.Get("threads", &c.threads);
}

void LoadMqtt(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
  const Section mq = top.Sub("mqtt");
  mq.CheckKeys({"enabled", "host", "port", "topic_prefix", "client_id", "username", "password",
                "password_file", "tls", "keepalive_s", "warning_validity_s", "objects_rate_hz",
                "status_period_s", "reconnect_min_s", "reconnect_max_s", "max_buffered_conflicts",
                "subscribe_vehicle_reports", "vehicle_reports_topic"});
  c.mqtt_enabled = static_cast<bool>(top.node["mqtt"]);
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
}

// The default state folder: /var/lib/p2cws when it is a writable folder, else ./var (created
// when something is first written there).
std::string DefaultStateDir() {
  struct stat st {};
  if (::stat("/var/lib/p2cws", &st) == 0 && S_ISDIR(st.st_mode) &&
      ::access("/var/lib/p2cws", W_OK) == 0) {
    return "/var/lib/p2cws";
  }
  return "./var";
}

void LoadHttpLimits(const Section& http, HttpLimits* l) {
  http.Get("threads", &l->threads);
  if (l->threads < 1 || l->threads > 1024) http.Fail("threads", "must be in [1, 1024]");
  http.Positive("header_timeout_s", &l->header_timeout_s);
  http.Positive("request_timeout_s", &l->request_timeout_s);
  if (l->request_timeout_s < l->header_timeout_s)
    http.Fail("request_timeout_s", "must be >= header_timeout_s");
  http.Get("max_connections", &l->max_connections);
  if (l->max_connections < 1) http.Fail("max_connections", "must be >= 1");
  http.Get("max_connections_per_client", &l->max_connections_per_client);
  if (l->max_connections_per_client < 1) http.Fail("max_connections_per_client", "must be >= 1");
}

void LoadHttp(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
  const Section http = top.Sub("http");
  http.CheckKeys({"enabled", "bind", "port", "jpeg_rate_hz", "jpeg_quality", "allowed_hosts",
                  "auth", "threads", "header_timeout_s", "request_timeout_s", "max_connections",
                  "max_connections_per_client"});
  http.Get("enabled", &c.http_enabled);
  http.Get("bind", &c.http.bind_address);
  http.Get("port", &c.http.port);
  http.Positive("jpeg_rate_hz", &c.http.jpeg_rate_hz);
  http.Get("jpeg_quality", &c.http.jpeg_quality);
  http.Get("allowed_hosts", &c.http.allowed_hosts);
  for (size_t i = 0; i < c.http.allowed_hosts.size(); ++i) {
    const std::string& h = c.http.allowed_hosts[i];
    if (!HostAllowed(h, {h}, 0))  // an entry must itself be a valid Host value
      http.Fail("allowed_hosts[" + std::to_string(i) + "]",
                "'" + h + "' is not a host name, address or name:port");
  }
  LoadHttpLimits(http, &c.http.limits);
  const Section auth = http.Sub("auth");
  auth.CheckKeys({"enabled", "token_file"});
  auth.Get("enabled", &c.http.auth_enabled);
  c.http.token_file = c.state_dir + "/dashboard.token";
  auth.Get("token_file", &c.http.token_file);
  if (c.http.token_file.empty()) auth.Fail("token_file", "must not be empty");
  c.http.token_file = Resolve(path, c.http.token_file);
  c.http.site_path = c.site_path;
  c.http.config_file = path;
}

void LoadVehicleReports(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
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
}

void LoadV2x(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
  const Section v2 = top.Sub("v2x");
  v2.CheckKeys({"enabled", "forward_host", "forward_port", "station_id", "clock", "pcap",
                "cam_listen_port", "cam_bind", "security", "require_signed", "mapem_listen_port",
                "spatem_listen_port", "intersection_id"});
  c.v2x_enabled = static_cast<bool>(top.node["v2x"]);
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
  v2.Get("mapem_listen_port", &c.mapem_listen_port);
  if (c.mapem_listen_port < 0 || c.mapem_listen_port > 65535)
    v2.Fail("mapem_listen_port", "must be in [0, 65535]");
  v2.Get("spatem_listen_port", &c.spatem_listen_port);
  if (c.spatem_listen_port < 0 || c.spatem_listen_port > 65535)
    v2.Fail("spatem_listen_port", "must be in [0, 65535]");
  constexpr int kUnset = std::numeric_limits<int>::min();
  int intersection_id = kUnset;
  v2.Get("intersection_id", &intersection_id);
  if (intersection_id != kUnset) {
    if (intersection_id < 0 || intersection_id > 65535)
      v2.Fail("intersection_id", "must be in [0, 65535]");
    c.intersection_id = intersection_id;
  }
  if (c.v2x_enabled && c.v2x.udp_host.empty() && c.v2x.pcap.empty())
    v2.Fail("forward_host", "give forward_host/forward_port or pcap (where the messages go)");
  // Signing and verification (docs/V2X.md, "Security"): {certificate, key, trust: [...]} or
  // {dir}; the files themselves are checked when the service starts.
  const Section sec = v2.Sub("security");
  sec.CheckKeys({"certificate", "key", "trust", "dir"});
  if (!sec.Absent()) {
    if (!sec.node.IsMap()) v2.Fail("security", "expected a map");
    std::string dir;
    sec.Get("dir", &dir);
    runner::V2xSecurityOptions& so = c.v2x.security;
    sec.Get("certificate", &so.certificate);
    sec.Get("key", &so.key);
    sec.Get("trust", &so.trust);
    if (!dir.empty()) {
      if (so.enabled()) sec.Fail("dir", "give dir or certificate/key/trust, not both");
      so = runner::SecurityFromDir(Resolve(path, dir));
    } else {
      if (so.certificate.empty()) sec.Fail("certificate", "is required (or give dir)");
      if (so.key.empty()) sec.Fail("key", "is required (or give dir)");
      if (so.trust.empty()) sec.Fail("trust", "is required: the root and AA certificates");
      so.certificate = Resolve(path, so.certificate);
      so.key = Resolve(path, so.key);
      for (std::string& t : so.trust) t = Resolve(path, t);
    }
  }
  c.v2x_require_signed = c.v2x.security.enabled();
  v2.Get("require_signed", &c.v2x_require_signed);
  if (c.v2x_require_signed && !c.v2x.security.enabled())
    v2.Fail("require_signed", "needs v2x.security (the trust list to verify against)");
}

void LoadRuntime(const Section& top, const std::string& path, ServeConfig* cp) {
  ServeConfig& c = *cp;
  const Section rt = top.Sub("runtime");
  rt.CheckKeys({"live", "publish_queue", "max_frames", "pipeline_threads"});
  // A file that is not paced in real time is an offline run: drop nothing.
  const bool is_stream =
      c.source.uri.find("://") != std::string::npos || c.source.uri.rfind("cam:", 0) == 0;
  c.runtime.live = is_stream || c.source.realtime;
  rt.Get("live", &c.runtime.live);
  rt.Get("publish_queue", &c.runtime.publish_queue);
  rt.Get("max_frames", &c.runtime.max_frames);
  if (c.runtime.max_frames < -1) rt.Fail("max_frames", "must be >= 0 (or -1: no limit)");
  rt.Get("pipeline_threads", &c.pipeline_threads);
  if (c.pipeline_threads != 1 && c.pipeline_threads != 2)
    rt.Fail("pipeline_threads", "must be 1 or 2");
}

void LoadAnalytics(const Section& top, const std::string& path, ServeConfig* cp) {
  const Section an = top.Sub("analytics");
  an.CheckKeys({"enabled", "db", "retention_days", "max_megabytes", "camera", "clips",
                "max_clip_megabytes"});
  an.Get("clips", &cp->analytics_clips);
  an.Get("max_clip_megabytes", &cp->analytics_max_clip_megabytes);
  if (!(cp->analytics_max_clip_megabytes >= 0) || !std::isfinite(cp->analytics_max_clip_megabytes))
    an.Fail("max_clip_megabytes", "must be >= 0 (0: no cap)");
  an.Get("enabled", &cp->analytics_enabled);
  an.Get("db", &cp->analytics_db);
  cp->analytics_db = Resolve(path, cp->analytics_db);
  if (cp->analytics_db.empty()) cp->analytics_db = cp->state_dir + "/conflicts.sqlite";
  an.Get("retention_days", &cp->analytics_retention_days);
  if (cp->analytics_retention_days < 0) an.Fail("retention_days", "must be >= 0 (0: keep all)");
  an.Get("max_megabytes", &cp->analytics_max_megabytes);
  if (!(cp->analytics_max_megabytes >= 0) || !std::isfinite(cp->analytics_max_megabytes)) {
    an.Fail("max_megabytes", "must be >= 0 (0: no cap)");
  }
  an.Get("camera", &cp->camera_id);
  if (cp->camera_id.empty() || cp->camera_id.size() > 64 ||
      cp->camera_id.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                      "0123456789_-") != std::string::npos) {
    an.Fail("camera", "must be 1-64 of [A-Za-z0-9_-]");
  }
}

void LoadPrivacy(const Section& top, ServeConfig* cp) {
  const Section pr = top.Sub("privacy");
  if (pr.Absent()) return;
  pr.CheckKeys({"faces"});
  std::string faces;
  pr.Get("faces", &faces);
  if (faces == "blur") {
    cp->privacy_faces = io::FacePrivacy::kBlur;
  } else if (faces == "off") {
    cp->privacy_faces = io::FacePrivacy::kOff;
  } else if (!faces.empty()) {
    pr.Fail("faces", "must be blur or off");
  }
}

void LoadRecord(const Section& top, const std::string& path, ServeConfig* cp) {
  const Section rec = top.Sub("record");
  rec.CheckKeys({"dir", "video"});
  rec.Get("dir", &cp->record_dir);
  cp->record_dir = Resolve(path, cp->record_dir);
  rec.Get("video", &cp->record_video);
  if (!rec.Absent() && cp->record_dir.empty()) rec.Fail("dir", "is required");
}

}  // namespace

ServeConfig LoadServeConfig(const std::string& path) {
  const YAML::Node root = core::LoadYamlFile(path, "service config");
  if (!root.IsMap()) throw core::Error("service config '" + path + "': top level must be a map");
  ServeConfig c;
  c.path = path;
  const Section top{path, "", root};
  top.CheckKeys({"rsu_id", "source", "site", "pipeline", "mqtt", "http", "vehicle_reports",
                 "runtime", "scripted_warnings", "vehicle_reports_file", "watchdog_progress_s",
                 "status_period_s", "run_for_s", "description", "v2x", "record", "state_dir",
                 "analytics", "privacy"});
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
  if (!(c.run_for_s >= 0) || !std::isfinite(c.run_for_s)) top.Fail("run_for_s", "must be >= 0");
  c.state_dir = DefaultStateDir();
  top.Get("state_dir", &c.state_dir);
  if (c.state_dir.empty()) top.Fail("state_dir", "must not be empty");

  LoadSource(top, path, &c);
  LoadPipeline(top, path, &c);
  LoadMqtt(top, path, &c);
  LoadHttp(top, path, &c);
  LoadVehicleReports(top, path, &c);
  LoadV2x(top, path, &c);
  LoadRuntime(top, path, &c);
  LoadRecord(top, path, &c);
  LoadAnalytics(top, path, &c);
  LoadPrivacy(top, &c);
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

}  // namespace p2cws::service
