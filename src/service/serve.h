// `p2cws serve`: the road-side unit service — one config file (docs/SERVICE.md), the runner
// (runner/runner.h) on a live source, MQTT out and in, the dashboard, V2X, systemd readiness and
// watchdog, clean shutdown on SIGTERM / SIGINT.
//
// Contract
//   Inputs : ServeConfig (LoadServeConfig: YAML, every key documented in docs/SERVICE.md and
//            configs/service.yaml; unknown keys are errors naming FILE:KEY).
//   Outputs: runs until SIGTERM / SIGINT, `run_for_s`, or (offline / non-looped file) the end of
//            the source; returns the summary. While running: MQTT topics (docs/MQTT.md), the
//            dashboard, sd_notify READY / WATCHDOG (only while frames progress) / STATUS /
//            STOPPING.
//   Errors : core::Error for a bad config or a component that cannot start (source that cannot
//            be opened when not waiting for it, port in use, model files). Per-frame and
//            per-message failures are counted and logged with throttling, never fatal.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/privacy.h"
#include "io/vehicle_report.h"
#include "io/video_source.h"
#include "runner/runtime.h"
#include "runner/v2x_publisher.h"
#include "service/dashboard.h"
#include "service/live_sink.h"
#include "service/messages.h"
#include "service/mqtt.h"

namespace p2cws::service {

struct ServeConfig {
  std::string path;  // the config file, for messages
  std::string rsu_id = "rsu-1";
  io::VideoSourceConfig source;  // live sources reconnect forever in serve
  std::string site_path;         // site YAML ("" : none; the editor then is read-only)
  bool pipeline_enabled = true;  // false: camera, MQTT, dashboard only (site calibration)
  std::string pipeline_config;   // run config YAML (detector / pose / schedule / tracker)
  std::string pose_variant;      // override: lite | full | heavy
  int threads = 0;               // OpenCV DNN threads (0: OpenCV's default)
  bool mqtt_enabled = false;
  MqttConfig mqtt;
  bool http_enabled = true;
  DashboardConfig http;
  io::VehicleReportConfig vehicle_reports;
  runner::RuntimeConfig runtime;
  // 2: the next frame's detection (and a share of the pose crops) on a second thread
  // (pipeline/detect_ahead.h); 1: Pipeline::Process() on the worker alone. Same results.
  int pipeline_threads = 2;
  std::string scripted_warnings;     // JSON Lines of warnings replayed by source time (demo/test)
  std::string vehicle_reports_file;  // recorded OBU reports replayed by source time (demo/test)
  double watchdog_progress_s = 5;    // WATCHDOG=1 only if a frame was processed this recently
  double status_period_s = 1;        // health -> MQTT status / systemd STATUS
  double run_for_s = 0;              // > 0: stop after this long (tests, soak)
  // V2X (docs/V2X.md): the warning engine's conflicts as DENMs and the camera's objects as CPMs
  // to the RSU's forwarder (UDP) and/or a pcap; CAMs received on a UDP port become vehicle
  // reports in the same validator as the MQTT ones. Needs the site's reference_position.
  bool v2x_enabled = false;
  runner::V2xOutOptions v2x;            // forward host/port, station id, pcap (origin: the site's)
  bool v2x_clock_synchronised = false;  // `clock: synchronised` only on a disciplined clock
  // Received CAMs, MAPEMs and SPATEMs must be signed and verify against v2x.security's trust
  // list (default: true when v2x.security is given; false without it).
  bool v2x_require_signed = false;
  int cam_listen_port = 0;  // 0: no CAM input
  std::string cam_bind = "127.0.0.1";
  // MAPEM / SPATEM in (GN/BTP over UDP, bound on cam_bind): 0 = off; the same port for both is
  // one socket, the BTP destination port (2003 / 2004) tells them apart.
  int mapem_listen_port = 0;
  int spatem_listen_port = 0;
  // `v2x.intersection_id`: only this intersection's SPATEM states reach the warning engine
  // (unset: every intersection heard, the newest state of a group number winning).
  std::optional<int> intersection_id;
  // `record:` the files of `p2cws run` (runner/sinks.h: frames.jsonl, features.csv,
  // events.jsonl, summary.json; annotated.mp4 with video: true), written by the same sinks.
  std::string record_dir;  // "": none
  bool record_video = false;
  // `analytics:` the conflict record (docs/ANALYTICS.md): SQLite at `db` (default
  // <state_dir>/conflicts.sqlite), kept across restarts; each conflict that ends also goes to
  // MQTT `<prefix>/conflicts` (QoS 1).
  bool analytics_enabled = true;
  std::string analytics_db;  // "": <state_dir>/conflicts.sqlite
  int analytics_retention_days = 90;
  double analytics_max_megabytes = 1024;
  // Clips of the conflicts that reached `warning` (docs/ANALYTICS.md, "Clips and privacy"):
  // <dir of db>/clips/<rsu_id>-<conflict_id>.mp4, oldest deleted beyond max_clip_megabytes.
  bool analytics_clips = true;
  double analytics_max_clip_megabytes = 2048;  // 0: no cap
  // `privacy: {faces: blur | off}` (io/privacy.h): replaces the pipeline config's `privacy:`;
  // unset: that one's (blur unless it says off).
  std::optional<io::FacePrivacy> privacy_faces;
  std::string camera_id = "main";  // names the camera in the record
  // Files the unit keeps across restarts (the dashboard token): /var/lib/p2cws when writable,
  // else ./var.
  std::string state_dir;
};

// Throws core::Error "FILE: KEY: what is wrong".
ServeConfig LoadServeConfig(const std::string& path);

// Runs the service: the runner (runner/runner.h) in live or offline mode with the live sink
// (MQTT, dashboard), V2X and the `record:` files, the CAM input, and the control loop (status,
// systemd readiness / watchdog, signals). `stop` (may be null) is polled; SIGTERM / SIGINT also
// stop it (handlers are installed for the duration of the call). Returns the summary: the
// runner's (the keys of `p2cws run`'s summary.json) plus stop_reason ("signal" | "run_for_s" |
// "source ended"), runtime, camera, warnings_emitted, mqtt, vehicle_reports.
nlohmann::json RunService(const ServeConfig& config, std::atomic<bool>* stop = nullptr,
                          WarningProducer producer = nullptr);

// A scripted warning file: one JSON object per line, the warning payload's fields (docs/MQTT.md)
// plus "t_s", the source time at which it is issued. Throws core::Error naming FILE:LINE.
std::vector<ScriptedWarning> LoadScriptedWarnings(const std::string& path);

}  // namespace p2cws::service
