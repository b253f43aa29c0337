#include "service/mqtt.h"

#include <mosquitto.h>
#include <mqtt_protocol.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <random>
#include <vector>

#include "core/error.h"
#include "core/log_throttle.h"
#include "core/system.h"
#include "io/vehicle_report.h"

namespace p2cws::service {
namespace {

constexpr int kQosWarning = 1, kQosObjects = 0, kQosStatus = 1, kQosReports = 0;
constexpr int kLoopTimeoutMs = 5;       // socket wait per loop turn: bounds the added latency
constexpr double kConnectTimeoutS = 5;  // CONNECT sent, no CONNACK: give up and back off

core::LogThrottle& Throttle() {
  static core::LogThrottle t(5, 60);
  return t;
}

std::once_flag g_lib_init;

}  // namespace

const char* BrokerStateName(BrokerState s) {
  switch (s) {
    case BrokerState::kDisconnected:
      return "disconnected";
    case BrokerState::kConnecting:
      return "connecting";
    case BrokerState::kConnected:
      return "connected";
  }
  return "disconnected";
}

std::unique_ptr<MqttLink> MqttLink::Start(const MqttConfig& config_in,
                                          io::VehicleReportValidator* reports,
                                          std::function<double()> report_clock_s) {
  MqttConfig c = config_in;
  if (c.host.empty()) throw core::Error("mqtt: 'host' is empty");
  if (c.port <= 0 || c.port > 65535) {
    throw core::Error("mqtt: 'port' " + std::to_string(c.port) + " outside 1-65535");
  }
  if (c.rsu_id.empty()) throw core::Error("mqtt: 'rsu_id' is empty");
  if (c.topic_prefix.empty()) c.topic_prefix = "p2cws/" + c.rsu_id;
  if (c.client_id.empty()) c.client_id = "p2cws-" + c.rsu_id;
  if (c.vehicle_reports_topic.empty())
    c.vehicle_reports_topic = c.topic_prefix + "/vehicle_reports";
  if (c.topic_prefix.find_first_of("+#") != std::string::npos) {
    throw core::Error("mqtt: 'topic_prefix' must not contain wildcards (+ #)");
  }
  if (!(c.warning_validity_s >= 1)) {
    throw core::Error("mqtt: 'warning_validity_s' must be >= 1 (MQTT expiry is whole seconds)");
  }
  if (!(c.objects_rate_hz > 0)) throw core::Error("mqtt: 'objects_rate_hz' must be > 0");
  if (!(c.reconnect_min_s > 0) || !(c.reconnect_max_s >= c.reconnect_min_s)) {
    throw core::Error("mqtt: need 0 < reconnect_min_s <= reconnect_max_s");
  }
  if (c.keepalive_s < 5) throw core::Error("mqtt: 'keepalive_s' must be >= 5 (libmosquitto)");
  if (c.tls.enabled) {
    for (const auto& [key, path] :
         {std::pair<const char*, std::string>{"tls.ca_file", c.tls.ca_file},
          {"tls.cert_file", c.tls.cert_file},
          {"tls.key_file", c.tls.key_file}}) {
      if (std::string(key) == "tls.ca_file" && path.empty()) {
        throw core::Error("mqtt: 'tls.ca_file' is required when TLS is enabled");
      }
      if (!path.empty() && !std::filesystem::exists(path)) {
        throw core::Error("mqtt: '" + std::string(key) + "' " + path + ": no such file");
      }
    }
    if (c.tls.cert_file.empty() != c.tls.key_file.empty()) {
      throw core::Error("mqtt: 'tls.cert_file' and 'tls.key_file' go together");
    }
  }
  std::call_once(g_lib_init, [] { mosquitto_lib_init(); });
  std::unique_ptr<MqttLink> link(new MqttLink(c));
  link->reports_ = reports;
  link->report_clock_s_ = std::move(report_clock_s);
  if (link->reports_ && !link->report_clock_s_) {
    link->report_clock_s_ = [] { return static_cast<double>(core::UnixMillis()) / 1000.0; };
  }
  link->thread_ = std::thread([l = link.get()] { l->Run(); });
  return link;
}

MqttLink::MqttLink(const MqttConfig& config) : config_(config) {}

MqttLink::~MqttLink() { Stop(0.5); }

// --- producer side (any thread) -------------------------------------------------------------

void MqttLink::PublishWarning(WarningMessage w) {
  const int64_t now_us = core::SteadyMicros();
  const int64_t glass_us = w.capture_steady_us > 0 ? std::min(w.capture_steady_us, now_us) : now_us;
  Pending p;
  p.deadline_steady_us = glass_us + static_cast<int64_t>(config_.warning_validity_s * 1e6);
  w.issued_unix_ms = core::UnixMillis();
  w.expires_unix_ms = w.issued_unix_ms + (p.deadline_steady_us - now_us) / 1000;
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.warnings_in;
  Conflict& c = conflicts_[w.conflict_id];
  if (c.cancelled && w.kind == WarningKind::kNew) {  // an id reused after its cancel
    c.announced = c.cancelled = false;
  }
  w.seq = c.next_seq++;
  c.last_us = now_us;
  p.msg = std::move(w);
  Buffer(std::move(p));
  cv_.notify_all();
}

void MqttLink::Buffer(Pending p) {
  const std::string id = p.msg.conflict_id;
  auto it = waiting_.find(id);
  if (it != waiting_.end()) {
    ++stats_.warnings_coalesced;
    const bool unsent_new = !conflicts_[id].announced;
    if (unsent_new && p.msg.kind == WarningKind::kCancel) {
      // Started and ended while nobody could hear it: nothing to announce or cancel.
      waiting_.erase(it);
      waiting_order_.erase(std::remove(waiting_order_.begin(), waiting_order_.end(), id),
                           waiting_order_.end());
      return;
    }
    if (p.deadline_steady_us < it->second.deadline_steady_us) return;  // older in-flight copy
    it->second = std::move(p);
    return;
  }
  if (waiting_.size() >= config_.max_buffered_conflicts) {
    ++stats_.warnings_dropped_full;
    return;
  }
  waiting_order_.push_back(id);
  waiting_.emplace(id, std::move(p));
}

void MqttLink::PublishConflict(const nlohmann::json& record) {
  std::string payload = record.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.records_in;
    while (records_.size() >= std::max<size_t>(1, config_.max_buffered_records)) {
      records_.pop_front();
      ++stats_.records_dropped_full;
    }
    records_.push_back(std::move(payload));
  }
  cv_.notify_all();
}

void MqttLink::PublishObjects(const ObjectList& objects) {
  std::lock_guard<std::mutex> lock(mu_);
  if (objects_) ++stats_.objects_skipped;
  objects_ = objects;
}

void MqttLink::SetStatus(const nlohmann::json& status) {
  std::lock_guard<std::mutex> lock(mu_);
  if (status != status_) {
    status_ = status;
    status_dirty_ = true;
  }
}

MqttStats MqttLink::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  MqttStats s = stats_;
  if (!glass_ms_.empty()) {
    std::vector<double> v(glass_ms_.begin(), glass_ms_.end());
    std::sort(v.begin(), v.end());
    s.glass_to_mqtt_p50_ms = v[v.size() / 2];
    s.glass_to_mqtt_p99_ms = v[std::min(v.size() - 1, static_cast<size_t>(0.99 * v.size()))];
    s.glass_to_mqtt_max_ms = v.back();
  }
  return s;
}

size_t MqttLink::PendingWarnings() const {
  std::lock_guard<std::mutex> lock(mu_);
  return waiting_.size() + in_flight_.size();
}

void MqttLink::Stop(double flush_s) {
  if (!thread_.joinable()) return;
  {
    std::lock_guard<std::mutex> lock(mu_);
    flush_deadline_us_ = core::SteadyMicros() + static_cast<int64_t>(std::max(0.0, flush_s) * 1e6);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

// --- link thread ----------------------------------------------------------------------------

bool MqttLink::Connect() {
  state_ = BrokerState::kConnecting;
  mosq_ = mosquitto_new(config_.client_id.c_str(), /*clean_start=*/true, this);
  if (mosq_ == nullptr) return false;
  mosquitto_int_option(mosq_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
  mosquitto_connect_v5_callback_set(mosq_, &MqttLink::OnConnect);
  mosquitto_disconnect_v5_callback_set(mosq_, &MqttLink::OnDisconnect);
  mosquitto_publish_v5_callback_set(mosq_, &MqttLink::OnPublish);
  mosquitto_message_v5_callback_set(mosq_, &MqttLink::OnMessage);
  const std::string will = nlohmann::json{
      {"type", "status"},
      {"rsu_id", config_.rsu_id},
      {"state", "offline"},
      {"reason",
       "connection lost"}}.dump();
  const std::string status_topic = Topic("status");
  int rc = mosquitto_will_set_v5(mosq_, status_topic.c_str(), static_cast<int>(will.size()),
                                 will.data(), kQosStatus, /*retain=*/true, nullptr);
  if (rc == MOSQ_ERR_SUCCESS && !config_.username.empty()) {
    rc = mosquitto_username_pw_set(mosq_, config_.username.c_str(),
                                   config_.password.empty() ? nullptr : config_.password.c_str());
  }
  if (rc == MOSQ_ERR_SUCCESS && config_.tls.enabled) {
    const auto opt = [](const std::string& s) { return s.empty() ? nullptr : s.c_str(); };
    rc = mosquitto_tls_set(mosq_, opt(config_.tls.ca_file), nullptr, opt(config_.tls.cert_file),
                           opt(config_.tls.key_file), nullptr);
    if (rc == MOSQ_ERR_SUCCESS) rc = mosquitto_tls_insecure_set(mosq_, config_.tls.insecure);
  }
  if (rc == MOSQ_ERR_SUCCESS) {
    rc = mosquitto_connect_bind_async(mosq_, config_.host.c_str(), config_.port,
                                      config_.keepalive_s, nullptr);
  }
  if (rc != MOSQ_ERR_SUCCESS) {
    if (auto n = Throttle().Allow("mqtt-connect"); n >= 0) {
      spdlog::warn("mqtt: cannot connect to {}:{}: {}{}", config_.host, config_.port,
                   rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc),
                   core::Suppressed(n));
    }
    mosquitto_destroy(mosq_);
    mosq_ = nullptr;
    state_ = BrokerState::kDisconnected;
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.connect_failures;
    return false;
  }
  connack_ = false;
  connect_started_us_ = core::SteadyMicros();
  return true;
}

void MqttLink::DropConnection(const char* why) {
  if (mosq_ == nullptr) return;
  const bool was_connected = state_ == BrokerState::kConnected;
  mosquitto_destroy(mosq_);  // drops libmosquitto's own queue: nothing stale is re-sent by it
  mosq_ = nullptr;
  connack_ = false;
  state_ = BrokerState::kDisconnected;
  std::lock_guard<std::mutex> lock(mu_);
  if (was_connected) {
    ++stats_.disconnects;
    if (auto n = Throttle().Allow("mqtt-lost"); n >= 0) {
      spdlog::warn("mqtt: connection to {}:{} lost ({}), reconnecting{}", config_.host,
                   config_.port, why, core::Suppressed(n));
    }
  } else {
    ++stats_.connect_failures;
  }
  // Unacknowledged warnings go back to the buffer (a newer message of the conflict wins).
  for (auto& [mid, p] : in_flight_) {
    ++stats_.warnings_resent;
    Buffer(std::move(p));
  }
  in_flight_.clear();
  // Unacknowledged conflict records go first again, in their order.
  for (auto it = records_in_flight_.rbegin(); it != records_in_flight_.rend(); ++it) {
    ++stats_.records_resent;
    records_.push_front(std::move(it->second));
  }
  records_in_flight_.clear();
}

void MqttLink::OnConnect(mosquitto* m, void* self_v, int rc, int, const mqtt5__property*) {
  auto* self = static_cast<MqttLink*>(self_v);
  if (rc != 0) {
    spdlog::warn("mqtt: broker {}:{} refused the connection: {}", self->config_.host,
                 self->config_.port, mosquitto_reason_string(rc));
    return;  // the loop sees no CONNACK and backs off
  }
  self->connack_ = true;
  self->backoff_step_ = 0;
  self->state_ = BrokerState::kConnected;
  if (self->config_.subscribe_vehicle_reports && self->reports_ != nullptr) {
    mosquitto_subscribe_v5(m, nullptr, self->config_.vehicle_reports_topic.c_str(), kQosReports, 0,
                           nullptr);
  }
  std::lock_guard<std::mutex> lock(self->mu_);
  ++self->stats_.connects;
  self->status_dirty_ = true;
  spdlog::info("mqtt: connected to {}:{} as {}", self->config_.host, self->config_.port,
               self->config_.client_id);
}

void MqttLink::OnDisconnect(mosquitto*, void*, int, const mqtt5__property*) {
  // The failing mosquitto_loop() call that follows drops the connection (DropConnection).
}

void MqttLink::OnPublish(mosquitto*, void* self_v, int mid, int, const mqtt5__property*) {
  auto* self = static_cast<MqttLink*>(self_v);
  std::lock_guard<std::mutex> lock(self->mu_);
  if (self->records_in_flight_.erase(mid) > 0) {
    ++self->stats_.records_acked;
    return;
  }
  auto it = self->in_flight_.find(mid);
  if (it == self->in_flight_.end()) return;  // QoS 0 / status
  ++self->stats_.warnings_acked;
  if (it->second.msg.kind == WarningKind::kCancel) {
    self->conflicts_[it->second.msg.conflict_id].cancelled = true;
  }
  self->in_flight_.erase(it);
}

void MqttLink::OnMessage(mosquitto*, void* self_v, const mosquitto_message* msg,
                         const mqtt5__property*) {
  auto* self = static_cast<MqttLink*>(self_v);
  if (self->reports_ == nullptr || msg == nullptr) return;
  const std::string_view payload(static_cast<const char*>(msg->payload),
                                 msg->payload ? static_cast<size_t>(msg->payloadlen) : 0);
  const io::ReportOutcome o = self->reports_->Submit(payload, self->report_clock_s_());
  if (!o.accepted) {
    if (auto n = Throttle().Allow(std::string("report-") + io::ReportRejectName(o.reason));
        n >= 0) {
      spdlog::warn("mqtt: vehicle report rejected: {}: {}{}", io::ReportRejectName(o.reason),
                   o.detail, core::Suppressed(n));
    }
  }
  std::lock_guard<std::mutex> lock(self->mu_);
  ++self->stats_.reports_received;
}

bool MqttLink::SendWarning(Pending p) {
  const int64_t now_us = core::SteadyMicros();
  const double remaining_s = static_cast<double>(p.deadline_steady_us - now_us) / 1e6;
  // MQTT 5 expiry is whole seconds: round down so the broker never holds it past its validity.
  const int expiry_s = static_cast<int>(std::floor(remaining_s));
  std::unique_lock<std::mutex> lock(mu_);
  Conflict& c = conflicts_[p.msg.conflict_id];
  if (expiry_s < 1) {
    ++stats_.warnings_expired;
    return false;
  }
  // The wire kind: the first message of a conflict is `new`, whatever was coalesced into it; a
  // cancel of a conflict never announced is not sent.
  if (!c.announced) {
    if (p.msg.kind == WarningKind::kCancel) return false;
    p.msg.kind = WarningKind::kNew;
  } else if (p.msg.kind == WarningKind::kNew) {
    p.msg.kind = WarningKind::kUpdate;
  }
  lock.unlock();
  const std::string payload =
      ToJson(p.msg).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  mosquitto_property* props = nullptr;
  mosquitto_property_add_int32(&props, MQTT_PROP_MESSAGE_EXPIRY_INTERVAL,
                               static_cast<uint32_t>(expiry_s));
  mosquitto_property_add_string(&props, MQTT_PROP_CONTENT_TYPE, "application/json");
  int mid = 0;
  const std::string topic = Topic("warnings");
  const int rc = mosquitto_publish_v5(mosq_, &mid, topic.c_str(), static_cast<int>(payload.size()),
                                      payload.data(), kQosWarning, false, props);
  mosquitto_property_free_all(&props);
  lock.lock();
  if (rc != MOSQ_ERR_SUCCESS) {
    Buffer(std::move(p));  // keep it for the next connection (if still valid then)
    return false;
  }
  ++stats_.warnings_sent;
  if (p.msg.capture_steady_us > 0 && !p.resent) {
    glass_ms_.push_back(static_cast<double>(core::SteadyMicros() - p.msg.capture_steady_us) / 1e3);
    if (glass_ms_.size() > 1000) glass_ms_.pop_front();
  }
  p.resent = true;  // a later send of this copy is a re-send
  Conflict& c2 = conflicts_[p.msg.conflict_id];
  c2.announced = true;
  c2.last_sent = p.msg;
  in_flight_.emplace(mid, std::move(p));
  return true;
}

void MqttLink::SendStatus(bool force) {
  const int64_t now_us = core::SteadyMicros();
  nlohmann::json doc;
  {
    std::lock_guard<std::mutex> lock(mu_);
    const bool due =
        now_us - last_status_us_ >= static_cast<int64_t>(config_.status_period_s * 1e6);
    if (!force && !status_dirty_ && !due) return;
    status_dirty_ = false;
    doc = status_;
    ++stats_.status_sent;
  }
  last_status_us_ = now_us;
  doc["type"] = "status";
  doc["rsu_id"] = config_.rsu_id;
  if (!doc.contains("state")) doc["state"] = "online";
  doc["unix_ms"] = core::UnixMillis();
  const std::string payload = doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  const std::string topic = Topic("status");
  mosquitto_publish_v5(mosq_, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                       payload.data(), kQosStatus, /*retain=*/true, nullptr);
}

void MqttLink::Service() {
  const int64_t now_us = core::SteadyMicros();
  SendStatus(false);
  // Warnings: everything waiting, oldest conflict first.
  std::vector<Pending> due;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (const std::string& id : waiting_order_) {
      auto it = waiting_.find(id);
      if (it != waiting_.end()) due.push_back(std::move(it->second));
    }
    waiting_.clear();
    waiting_order_.clear();
  }
  for (Pending& p : due) SendWarning(std::move(p));
  // Conflict records: all waiting, in order. The PUBACK is handled on this thread (in
  // mosquitto_loop), so a record is in flight before its OnPublish can run.
  std::deque<std::string> records;
  {
    std::lock_guard<std::mutex> lock(mu_);
    records.swap(records_);
  }
  const std::string records_topic = Topic("conflicts");
  while (!records.empty()) {
    int mid = 0;
    const std::string& payload = records.front();
    const int rc =
        mosquitto_publish_v5(mosq_, &mid, records_topic.c_str(), static_cast<int>(payload.size()),
                             payload.data(), kQosWarning, false, nullptr);
    if (rc != MOSQ_ERR_SUCCESS) break;  // the connection is failing: the rest is kept
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.records_sent;
    records_in_flight_.emplace(mid, std::move(records.front()));
    records.pop_front();
  }
  if (!records.empty()) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = records.rbegin(); it != records.rend(); ++it)
      records_.push_front(std::move(*it));
  }
  // Objects: newest only, at most objects_rate_hz.
  std::optional<ObjectList> objects;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (objects_ &&
        now_us - last_objects_us_ >= static_cast<int64_t>(1e6 / config_.objects_rate_hz)) {
      objects = std::move(objects_);
      objects_.reset();
      ++stats_.objects_sent;
    }
  }
  if (objects) {
    last_objects_us_ = now_us;
    const std::string payload =
        ToJson(*objects).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    const std::string topic = Topic("objects");
    mosquitto_publish_v5(mosq_, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                         payload.data(), kQosObjects, false, nullptr);
  }
}

void MqttLink::Housekeeping() {
  const int64_t now_us = core::SteadyMicros();
  std::lock_guard<std::mutex> lock(mu_);
  // Waiting warnings whose validity ran out are dropped (never delivered late).
  for (auto it = waiting_.begin(); it != waiting_.end();) {
    if (it->second.deadline_steady_us - now_us < 1000000) {
      ++stats_.warnings_expired;
      it = waiting_.erase(it);
    } else {
      ++it;
    }
  }
  waiting_order_.erase(std::remove_if(waiting_order_.begin(), waiting_order_.end(),
                                      [&](const std::string& id) { return !waiting_.count(id); }),
                       waiting_order_.end());
  if (!mosq_ && objects_) {
    ++stats_.objects_skipped;
    objects_.reset();
  }
  // Conflict bookkeeping is bounded: ended conflicts, and ones silent for 10 validities (an
  // engine that never cancelled), are forgotten.
  const int64_t idle_us = static_cast<int64_t>(10 * config_.warning_validity_s * 1e6);
  for (auto it = conflicts_.begin(); it != conflicts_.end();) {
    const bool done = it->second.cancelled && !waiting_.count(it->first);
    if (done || now_us - it->second.last_us > idle_us) {
      it = conflicts_.erase(it);
    } else {
      ++it;
    }
  }
}

void MqttLink::CancelActiveForShutdown() {
  std::vector<WarningMessage> cancels;
  {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto& [id, c] : conflicts_) {
      if (!c.announced || c.cancelled || c.last_sent.kind == WarningKind::kCancel) continue;
      WarningMessage w = c.last_sent;
      w.kind = WarningKind::kCancel;
      w.capture_steady_us = 0;
      cancels.push_back(std::move(w));
    }
  }
  for (auto& w : cancels) PublishWarning(std::move(w));
}

void MqttLink::Run() {
  std::mt19937 rng(std::random_device{}());
  std::uniform_real_distribution<double> jitter(-1.0, 1.0);
  int64_t next_attempt_us = 0;
  bool offline_sent = false;
  auto schedule_retry = [&] {
    const double base =
        std::min(config_.reconnect_max_s, config_.reconnect_min_s * std::pow(2.0, backoff_step_));
    backoff_step_ = std::min(backoff_step_ + 1, 30);
    const double delay = std::max(0.01, base * (1 + config_.reconnect_jitter * jitter(rng)));
    next_attempt_us = core::SteadyMicros() + static_cast<int64_t>(delay * 1e6);
  };
  while (true) {
    Housekeeping();
    const int64_t now_us = core::SteadyMicros();
    bool stopping;
    int64_t flush_deadline;
    {
      std::lock_guard<std::mutex> lock(mu_);
      stopping = stop_;
      flush_deadline = flush_deadline_us_;
    }
    if (stopping) {
      if (!connack_ || now_us >= flush_deadline) break;
      if (!offline_sent) {
        CancelActiveForShutdown();
        SetStatus(nlohmann::json{{"state", "offline"}, {"reason", "shutdown"}});
        offline_sent = true;
      }
      bool idle;
      {
        std::lock_guard<std::mutex> lock(mu_);
        idle = waiting_.empty() && in_flight_.empty() && records_.empty() &&
               records_in_flight_.empty() && !status_dirty_;
      }
      if (idle && offline_sent) break;
    }
    if (mosq_ == nullptr) {
      if (stopping) break;
      if (now_us < next_attempt_us) {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait_for(
            lock, std::chrono::microseconds(std::min<int64_t>(next_attempt_us - now_us, 100000)));
        continue;
      }
      if (!Connect()) schedule_retry();
      continue;
    }
    const int rc = mosquitto_loop(mosq_, kLoopTimeoutMs, 1);
    if (rc != MOSQ_ERR_SUCCESS) {
      DropConnection(rc == MOSQ_ERR_ERRNO ? std::strerror(errno) : mosquitto_strerror(rc));
      schedule_retry();
      continue;
    }
    if (connack_) {
      Service();
    } else if (core::SteadyMicros() - connect_started_us_ >
               static_cast<int64_t>(kConnectTimeoutS * 1e6)) {
      DropConnection("no CONNACK");
      schedule_retry();
    }
  }
  if (mosq_ != nullptr) {
    if (connack_) {
      mosquitto_disconnect_v5(mosq_, MQTT_RC_NORMAL_DISCONNECTION, nullptr);
      for (int i = 0; i < 10 && mosquitto_loop(mosq_, 10, 1) == MOSQ_ERR_SUCCESS; ++i) {
      }
    }
    mosquitto_destroy(mosq_);
    mosq_ = nullptr;
  }
  state_ = BrokerState::kDisconnected;
}

}  // namespace p2cws::service
