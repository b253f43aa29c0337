#include "collect/collector.h"

#include <mosquitto.h>
#include <mqtt_protocol.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "collect/pg_store.h"
#include "core/error.h"
#include "core/log_throttle.h"

namespace p2cws::collect {

nlohmann::json ToJson(const CollectSummary& s) {
  nlohmann::json rejected = nlohmann::json::object();
  int64_t rejected_total = 0;
  for (const auto& [reason, n] : s.rejected) {
    rejected[reason] = n;
    rejected_total += n;
  }
  return {{"received", s.received},
          {"stored", s.stored},
          {"duplicates", s.duplicates},
          {"rejected", rejected},
          {"rejected_total", rejected_total},
          {"with_unknown_keys", s.with_unknown_keys},
          {"unstored_at_exit", s.unstored_at_exit},
          {"mqtt", {{"connects", s.mqtt_connects}, {"pauses", s.mqtt_pauses}}},
          {"postgres", {{"connects", s.db_connects}, {"failures", s.db_failures}}},
          {"queue_peak", s.queue_peak},
          {"elapsed_s", s.elapsed_s},
          {"stored_per_s", s.elapsed_s > 0 ? static_cast<double>(s.stored) / s.elapsed_s : 0.0},
          {"stop_reason", s.stop_reason}};
}

namespace {

std::atomic<bool> g_signal_stop{false};
extern "C" void OnCollectStopSignal(int) { g_signal_stop = true; }

double NowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::once_flag g_mosquitto_init;

class Collector {
 public:
  Collector(const CollectOptions& o, std::atomic<bool>* stop) : o_(o), stop_(stop) {}

  CollectSummary Run() {
    const double t0 = NowS();
    std::call_once(g_mosquitto_init, [] { mosquitto_lib_init(); });
    PgConflictStore store(o_.postgres_uri);
    try {
      store.Connect();
    } catch (const PgUnavailable& e) {
      // The first connection is a configuration check: a wrong URI or password fails at once.
      throw core::Error(std::string(e.what()) + " (--postgres)");
    }
    ++s_.db_connects;
    db_up_ = true;
    spdlog::info("collect: PostgreSQL {} ready; subscribing to {} on {}:{} as {}",
                 RedactUri(o_.postgres_uri), o_.topic, o_.mqtt_host, o_.mqtt_port, o_.client_id);

    std::thread writer([&] { WriterLoop(store); });
    std::thread mqtt([&] { MqttLoop(); });
    while (true) {
      if (g_signal_stop) {
        s_.stop_reason = "signal";
        break;
      }
      if (stop_ != nullptr && *stop_) {
        s_.stop_reason = "stop";
        break;
      }
      if (o_.run_for_s > 0 && NowS() - t0 >= o_.run_for_s) {
        s_.stop_reason = "run_for";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    // Stop taking messages (what the broker has not handed over stays in the session), then
    // store what is queued.
    mqtt_stop_ = true;
    mqtt.join();
    {
      std::unique_lock<std::mutex> lock(mu_);
      drained_.wait_for(lock, std::chrono::duration<double>(o_.drain_at_exit_s),
                        [&] { return queue_.empty(); });
      writer_stop_ = true;
    }
    cv_.notify_all();
    writer.join();
    std::lock_guard<std::mutex> lock(mu_);
    s_.unstored_at_exit = static_cast<int64_t>(queue_.size());
    if (s_.unstored_at_exit > 0) {
      spdlog::error(
          "collect: {} records could not be stored before the exit (PostgreSQL down); "
          "they were acknowledged to the broker and are lost",
          s_.unstored_at_exit);
    }
    s_.elapsed_s = NowS() - t0;
    return s_;
  }

 private:
  // --- MQTT thread ---------------------------------------------------------------------------

  bool WantMqtt(bool paused) {
    if (!db_up_) return false;
    std::lock_guard<std::mutex> lock(mu_);
    return queue_.size() < (paused ? o_.queue_resume + 1 : o_.queue_high_water);
  }

  void MqttLoop() {
    mosquitto* m = nullptr;
    double backoff = o_.retry_min_s, next_try = 0;
    bool paused = false;
    auto close = [&](bool polite) {
      if (m == nullptr) return;
      if (polite) {
        mosquitto_disconnect_v5(m, MQTT_RC_NORMAL_DISCONNECTION, nullptr);
        for (int i = 0; i < 10 && mosquitto_loop(m, 10, 1) == MOSQ_ERR_SUCCESS; ++i) {
        }
      }
      mosquitto_destroy(m);
      m = nullptr;
    };
    auto retry_later = [&](const std::string& why) {
      if (const auto n = throttle_.Allow("mqtt"); n >= 0) {
        spdlog::warn("collect: MQTT {}:{}: {}; retrying in {:.1f} s{}", o_.mqtt_host, o_.mqtt_port,
                     why, backoff, core::Suppressed(n));
      }
      close(false);
      next_try = NowS() + backoff;
      backoff = std::min(backoff * 2, o_.retry_max_s);
    };
    while (!mqtt_stop_) {
      if (!WantMqtt(paused)) {
        if (m != nullptr) {
          close(true);
          Count(&CollectSummary::mqtt_pauses);
          spdlog::warn("collect: MQTT paused ({}); the broker keeps the session's messages",
                       db_up_ ? "queue full" : "PostgreSQL down");
        }
        paused = true;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      if (paused) spdlog::info("collect: MQTT resumed");
      paused = false;
      if (m == nullptr) {
        if (NowS() < next_try) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          continue;
        }
        m = Connect();
        if (m == nullptr) {
          retry_later("cannot connect");
          continue;
        }
      }
      const int rc = mosquitto_loop(m, 100, 1);
      if (rc != MOSQ_ERR_SUCCESS || lost_ || refused_) {
        retry_later(refused_ ? "connection refused by the broker"
                             : std::string("connection lost (") + mosquitto_strerror(rc) + ")");
        continue;
      }
      if (connected_) backoff = o_.retry_min_s;
    }
    close(true);
  }

  // A fresh client per connection (persistent session on the broker: clean start off, session
  // expiry), so nothing of libmosquitto's own state outlives a connection.
  mosquitto* Connect() {
    mosquitto* m = mosquitto_new(o_.client_id.c_str(), /*clean_start=*/false, this);
    if (m == nullptr) return nullptr;
    mosquitto_int_option(m, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
    mosquitto_connect_v5_callback_set(m, &Collector::OnConnect);
    mosquitto_disconnect_v5_callback_set(m, &Collector::OnDisconnect);
    mosquitto_subscribe_v5_callback_set(m, &Collector::OnSubscribe);
    mosquitto_message_v5_callback_set(m, &Collector::OnMessage);
    connected_ = lost_ = refused_ = false;
    mosquitto_property* props = nullptr;
    mosquitto_property_add_int32(&props, MQTT_PROP_SESSION_EXPIRY_INTERVAL, o_.session_expiry_s);
    const int rc = mosquitto_connect_bind_v5(m, o_.mqtt_host.c_str(), o_.mqtt_port, o_.keepalive_s,
                                             nullptr, props);
    mosquitto_property_free_all(&props);
    if (rc != MOSQ_ERR_SUCCESS) {
      mosquitto_destroy(m);
      return nullptr;
    }
    return m;
  }

  static void OnConnect(mosquitto* m, void* self, int rc, int flags, const mosquitto_property*) {
    auto* c = static_cast<Collector*>(self);
    if (rc != 0) {
      c->refused_ = true;
      return;
    }
    c->connected_ = true;
    c->Count(&CollectSummary::mqtt_connects);
    spdlog::info("collect: MQTT connected (session {})", (flags & 1) != 0 ? "resumed" : "new");
    mosquitto_subscribe_v5(m, nullptr, c->o_.topic.c_str(), 1, 0, nullptr);
  }
  static void OnDisconnect(mosquitto*, void* self, int, const mosquitto_property*) {
    static_cast<Collector*>(self)->lost_ = true;
  }
  static void OnSubscribe(mosquitto*, void* self, int, int n, const int* granted,
                          const mosquitto_property*) {
    if (n >= 1 && granted[0] >= 0x80) {
      spdlog::error("collect: the broker refused the subscription to {} (reason {})",
                    static_cast<Collector*>(self)->o_.topic, granted[0]);
    }
  }
  static void OnMessage(mosquitto*, void* self, const mosquitto_message* msg,
                        const mosquitto_property*) {
    static_cast<Collector*>(self)->Take(
        msg->topic != nullptr ? msg->topic : "",
        std::string(static_cast<const char*>(msg->payload), static_cast<size_t>(msg->payloadlen)));
  }

  void Take(const std::string& topic, const std::string& payload) {
    CheckedRecord c = CheckConflictRecord(payload, o_.check);
    std::lock_guard<std::mutex> lock(mu_);
    ++s_.received;
    if (!c.record) {
      ++s_.rejected[c.reason];
      if (const auto n = throttle_.Allow("reject-" + c.reason); n >= 0) {
        spdlog::warn("collect: {}: record rejected ({}): {}{}", topic, c.reason, c.detail,
                     core::Suppressed(n));
      }
      return;
    }
    if (c.unknown_keys) ++s_.with_unknown_keys;
    queue_.push_back(std::move(*c.record));
    s_.queue_peak = std::max(s_.queue_peak, queue_.size());
    cv_.notify_one();
  }

  // --- writer thread -------------------------------------------------------------------------

  void WriterLoop(PgConflictStore& store) {
    double backoff = o_.retry_min_s, next_try = 0;
    std::vector<analytics::ConflictRecord> batch;
    while (true) {
      {
        std::unique_lock<std::mutex> lock(mu_);
        cv_.wait_for(lock, std::chrono::milliseconds(100),
                     [&] { return !queue_.empty() || writer_stop_; });
        if (writer_stop_) return;
        if (queue_.empty()) continue;
        const size_t n = std::min(queue_.size(), o_.batch_max);
        batch.assign(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(n));
      }
      if (!store.connected()) {
        if (NowS() < next_try) {
          std::this_thread::sleep_for(std::chrono::milliseconds(20));
          continue;
        }
        try {
          store.Connect();
          Count(&CollectSummary::db_connects);
          db_up_ = true;
          backoff = o_.retry_min_s;
          spdlog::info("collect: PostgreSQL reconnected; {} records queued", batch.size());
        } catch (const core::Error& e) {
          // PgUnavailable, or the schema changed under us: either way, keep the records.
          db_up_ = false;
          if (const auto n = throttle_.Allow("db"); n >= 0) {
            spdlog::warn("collect: {}; retrying in {:.1f} s{}", e.what(), backoff,
                         core::Suppressed(n));
          }
          next_try = NowS() + backoff;
          backoff = std::min(backoff * 2, o_.retry_max_s);
          continue;
        }
      }
      try {
        const InsertResult r = store.Insert(batch);
        std::lock_guard<std::mutex> lock(mu_);
        for (const auto& [index, message] : r.refused) {
          ++s_.rejected["db_refused"];
          if (const auto n = throttle_.Allow("db_refused"); n >= 0) {
            spdlog::warn("collect: PostgreSQL refused the record of {} conflict {}: {}{}",
                         batch[index].rsu_id, batch[index].conflict_id, message,
                         core::Suppressed(n));
          }
        }
        s_.stored += static_cast<int64_t>(r.stored);
        s_.duplicates += static_cast<int64_t>(r.duplicates);
        queue_.erase(queue_.begin(), queue_.begin() + static_cast<std::ptrdiff_t>(batch.size()));
        if (queue_.empty()) drained_.notify_all();
      } catch (const PgUnavailable& e) {
        db_up_ = false;
        Count(&CollectSummary::db_failures);
        if (const auto n = throttle_.Allow("db"); n >= 0) {
          spdlog::warn("collect: {}; {} records kept, retrying in {:.1f} s{}", e.what(),
                       batch.size(), backoff, core::Suppressed(n));
        }
        next_try = NowS() + backoff;
        backoff = std::min(backoff * 2, o_.retry_max_s);
      }
    }
  }

  // One counter of the summary, from any thread.
  void Count(int64_t CollectSummary::*field) {
    std::lock_guard<std::mutex> lock(mu_);
    ++(s_.*field);
  }

  const CollectOptions& o_;
  std::atomic<bool>* stop_;
  std::atomic<bool> mqtt_stop_{false}, db_up_{false};
  bool writer_stop_ = false;  // under mu_
  // MQTT connection state: set by the callbacks, which run inside mosquitto_loop on the MQTT
  // thread.
  bool connected_ = false, lost_ = false, refused_ = false;
  std::mutex mu_;
  std::condition_variable cv_, drained_;
  std::deque<analytics::ConflictRecord> queue_;
  CollectSummary s_;
  core::LogThrottle throttle_{5, 60};
};

}  // namespace

CollectSummary RunCollector(const CollectOptions& options, std::atomic<bool>* stop) {
  if (options.postgres_uri.empty()) throw core::Error("--postgres: a PostgreSQL URI is needed");
  if (options.topic.empty()) throw core::Error("--topic: a topic filter is needed");
  if (options.queue_resume >= options.queue_high_water || options.batch_max == 0) {
    throw core::Error("collect: queue_resume must be below queue_high_water, batch_max >= 1");
  }
  g_signal_stop = false;
  struct sigaction sa {};
  sa.sa_handler = OnCollectStopSignal;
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
  Collector c(options, stop);
  return c.Run();
}

}  // namespace p2cws::collect
