// MqttLink — the RSU's MQTT 5 connection (libmosquitto) on its own thread: warnings out
// (QoS 1, message expiry, coalesced by conflict id), object lists out (QoS 0, rate-limited),
// a retained status with a last will, and OBU vehicle reports in (fed to a
// io::VehicleReportValidator). Topics and payloads: docs/MQTT.md.
//
// Contract
//   Inputs : MqttConfig; PublishWarning / PublishObjects / SetStatus from any thread (never
//            block, never throw: they only touch bounded in-memory queues).
//   Outputs: MQTT messages on `<prefix>/warnings`, `<prefix>/objects`, `<prefix>/status`
//            (retained); vehicle reports from `<prefix>/vehicle_reports` into the validator.
//   Errors : Start() throws core::Error for a bad config (empty host, port out of range, TLS
//            files missing). A broker that is down is not an error: the link reconnects forever
//            with exponential backoff and jitter and reports BrokerState::kDisconnected.
//
// Delivery rules (../shared/docs/V2X.md, "MQTT"):
//   * A warning is valid until expires_unix_ms = glass time + warning_validity_s. It is never
//     handed to the broker after that: each publish carries the MQTT 5 message-expiry interval
//     of its remaining validity (whole seconds, rounded down; under 1 s left it is dropped), so
//     the broker also never delivers it late to a slow subscriber.
//   * While the broker is down only the newest unexpired message per conflict id is kept
//     (at most max_buffered_conflicts); an unsent `new` that is superseded keeps kind `new`, a
//     conflict that started and ended while down is dropped whole. Messages in flight when the
//     connection drops (no PUBACK yet) go back to that buffer. libmosquitto's own resend queue
//     is never used (a fresh client per connection), so it cannot replay stale warnings.
//   * `seq` counts per conflict id; a subscriber de-duplicates QoS 1 re-deliveries by
//     (conflict_id, seq) and treats the first message of an id as its start.
//
// Example
//   MqttConfig c; c.host = "127.0.0.1"; c.port = 1883; c.rsu_id = "rsu-7";
//   auto link = MqttLink::Start(c, &validator, [] { return UnixSeconds(); });
//   link->PublishWarning(w);
//   link->Stop();   // offline status (retained), flush, disconnect
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <thread>

#include "service/messages.h"

struct mosquitto;
struct mosquitto_message;
struct mqtt5__property;  // NOLINT(bugprone-reserved-identifier): libmosquitto's own name

namespace p2cws::io {
class VehicleReportValidator;
}

namespace p2cws::service {

struct MqttTlsConfig {
  bool enabled = false;
  std::string ca_file;    // PEM; required when enabled
  std::string cert_file;  // client certificate (optional, with key_file)
  std::string key_file;
  bool insecure = false;  // skip the host-name check (test brokers only)
};

struct MqttConfig {
  std::string host = "127.0.0.1";
  int port = 1883;
  std::string rsu_id = "rsu-1";    // names this unit in topics and the client id
  std::string topic_prefix;        // default "p2cws/<rsu_id>"
  std::string client_id;           // default "p2cws-<rsu_id>"
  std::string username, password;  // empty: anonymous
  MqttTlsConfig tls;
  int keepalive_s = 10;             // the broker publishes the will after 1.5x this silent
  double warning_validity_s = 2.5;  // DENM-like validity of a pedestrian warning (2-3 s)
  double objects_rate_hz = 10;      // object lists (CPM rate)
  double status_period_s = 5;       // retained status refresh (counters)
  double reconnect_min_s = 0.25;    // backoff: min * 2^k, capped at max, +-jitter fraction
  double reconnect_max_s = 30;
  double reconnect_jitter = 0.3;
  size_t max_buffered_conflicts = 256;  // conflicts held while the broker is down
  size_t max_buffered_records = 1024;   // conflict records held while the broker is down
  bool subscribe_vehicle_reports = true;
  std::string vehicle_reports_topic;  // default "<prefix>/vehicle_reports"
};

enum class BrokerState : uint8_t { kDisconnected = 0, kConnecting, kConnected };
const char* BrokerStateName(BrokerState s);

struct MqttStats {
  int64_t warnings_in = 0;            // PublishWarning calls
  int64_t warnings_sent = 0;          // handed to the broker (including re-sends)
  int64_t warnings_acked = 0;         // PUBACK received
  int64_t warnings_expired = 0;       // dropped because their validity ran out before sending
  int64_t warnings_coalesced = 0;     // superseded by a newer message of the same conflict
  int64_t warnings_dropped_full = 0;  // buffer full (max_buffered_conflicts)
  int64_t warnings_resent = 0;        // in flight at a disconnect, sent again
  int64_t records_in = 0, records_sent = 0, records_acked = 0;  // <prefix>/conflicts
  int64_t records_dropped_full = 0, records_resent = 0;
  int64_t objects_sent = 0;
  int64_t objects_skipped = 0;  // over the rate or while disconnected (QoS 0: not buffered)
  int64_t status_sent = 0;
  int64_t reports_received = 0;  // vehicle-report messages handed to the validator
  int64_t connects = 0;          // successful CONNACKs
  int64_t connect_failures = 0;
  int64_t disconnects = 0;
  // Glass-to-MQTT: frame arrival (capture_steady_us) to the warning handed to the broker, over
  // the last 1000 warnings sent (first sends only), milliseconds.
  double glass_to_mqtt_p50_ms = 0, glass_to_mqtt_p99_ms = 0, glass_to_mqtt_max_ms = 0;
};

class MqttLink {
 public:
  // `reports` (may be null) receives every message on the vehicle-report topic, stamped with
  // `report_clock_s()` (the site's time base); it must outlive the link.
  static std::unique_ptr<MqttLink> Start(const MqttConfig& config,
                                         io::VehicleReportValidator* reports = nullptr,
                                         std::function<double()> report_clock_s = nullptr);
  ~MqttLink();

  // Non-blocking, thread-safe. Fills seq, issued_unix_ms and expires_unix_ms.
  void PublishWarning(WarningMessage w);
  // The final record of a conflict (docs/ANALYTICS.md) on `<prefix>/conflicts`, QoS 1, no
  // expiry (history, not a warning): kept while the broker is down (at most
  // max_buffered_records, the oldest dropped first), re-sent when a connection drops before the
  // PUBACK.
  void PublishConflict(const nlohmann::json& record);
  // Newest wins; sent at most objects_rate_hz, dropped while disconnected.
  void PublishObjects(const ObjectList& objects);
  // The status document (retained). The link adds "state" ("online"), "broker" and "unix_ms";
  // it is re-sent on every connect, on change, and every status_period_s.
  void SetStatus(const nlohmann::json& status);

  // Publishes a retained {"state":"offline","reason":"shutdown"}, waits up to `flush_s` for
  // outstanding warnings to be acknowledged, disconnects and joins the thread. Idempotent.
  void Stop(double flush_s = 2.0);

  BrokerState State() const { return state_.load(); }
  MqttStats Stats() const;
  const MqttConfig& Config() const { return config_; }
  std::string Topic(const std::string& leaf) const { return config_.topic_prefix + "/" + leaf; }
  // Warnings waiting for the broker (unexpired, coalesced) plus those in flight.
  size_t PendingWarnings() const;

 private:
  explicit MqttLink(const MqttConfig& config);
  struct Pending {
    WarningMessage msg;
    int64_t deadline_steady_us = 0;
    bool resent = false;  // sent before (in flight at a disconnect)
  };
  struct Conflict {
    int64_t next_seq = 0;
    bool announced = false;  // a message was handed to the broker: later ones are updates
    bool cancelled = false;  // its cancel was acknowledged
    int64_t last_us = 0;     // steady time of its last PublishWarning
    WarningMessage last_sent;
  };
  void Run();
  bool Connect();
  void DropConnection(const char* why);
  void Service();       // publishes what is due; link thread, while connected
  void Housekeeping();  // expiry of waiting warnings, bounded bookkeeping; link thread
  void CancelActiveForShutdown();
  bool SendWarning(Pending p);
  void Buffer(Pending p);  // coalesce into the waiting buffer (mu_ held by the caller)
  void SendStatus(bool force);
  static void OnConnect(mosquitto*, void*, int, int, const mqtt5__property*);
  static void OnDisconnect(mosquitto*, void*, int, const mqtt5__property*);
  static void OnPublish(mosquitto*, void*, int, int, const mqtt5__property*);
  static void OnMessage(mosquitto*, void*, const ::mosquitto_message*, const mqtt5__property*);

  MqttConfig config_;
  io::VehicleReportValidator* reports_ = nullptr;
  std::function<double()> report_clock_s_;

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::map<std::string, Pending> waiting_;  // conflict id -> newest unsent message
  std::deque<std::string> waiting_order_;   // conflict ids in arrival order (fairness)
  std::map<int, Pending> in_flight_;        // message id -> sent, no PUBACK yet
  std::deque<std::string> records_;         // conflict records to send (payloads)
  std::map<int, std::string> records_in_flight_;
  std::map<std::string, Conflict> conflicts_;
  std::optional<ObjectList> objects_;
  nlohmann::json status_ = nlohmann::json::object();
  bool status_dirty_ = true;
  MqttStats stats_;
  std::deque<double> glass_ms_;    // under mu_
  bool stop_ = false;              // under mu_
  int64_t flush_deadline_us_ = 0;  // under mu_

  std::atomic<BrokerState> state_{BrokerState::kDisconnected};
  std::thread thread_;
  // Link thread only:
  mosquitto* mosq_ = nullptr;
  bool connack_ = false;
  int64_t connect_started_us_ = 0;
  int64_t last_objects_us_ = 0, last_status_us_ = 0;
  int backoff_step_ = 0;
};

}  // namespace p2cws::service
