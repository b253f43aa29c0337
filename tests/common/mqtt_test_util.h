// Test helpers for MQTT integration tests: a real Debian `mosquitto` broker on a free loopback
// port (started, killed with SIGKILL, restarted on the same port), and a recording MQTT 5
// subscriber (libmosquitto, its own network thread, reconnects by itself).
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <mosquitto.h>
#include <mqtt_protocol.h>
#include <netinet/in.h>
#include <pwd.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace p2cws::testing {

inline int64_t NowUnixMs() {
  return std::chrono::duration_cast<std::chrono::milliseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// A TCP port on 127.0.0.1 that nothing listens on right now.
inline int FreeLoopbackPort() {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  (void)bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  socklen_t len = sizeof a;
  getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  close(fd);
  return ntohs(a.sin_port);
}

inline bool PortAccepts(int port) {
  int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = htons(static_cast<uint16_t>(port));
  const bool ok = connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  close(fd);
  return ok;
}

inline bool WaitFor(const std::function<bool()>& cond, double timeout_s) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end) {
    if (cond()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return cond();
}

// mosquitto on 127.0.0.1:<port>, anonymous, persistence in a temp folder (saved every second, so
// a session survives a SIGKILL once it is a second old).
class MosquittoBroker {
 public:
  explicit MosquittoBroker(const std::string& extra_config = "") {
    port_ = FreeLoopbackPort();
    dir_ = ::testing::TempDir() + "/mosq-" + std::to_string(port_) + "-" + std::to_string(getpid());
    std::string cmd = "mkdir -p '" + dir_ + "'";
    if (std::system(cmd.c_str()) != 0) ADD_FAILURE() << "cannot create " << dir_;
    conf_ = dir_ + "/mosquitto.conf";
    std::ofstream(conf_) << "listener " << port_ << " 127.0.0.1\n"
                         << (extra_config.find("allow_anonymous") == std::string::npos
                                 ? "allow_anonymous true\n"
                                 : "")
                         // As root, mosquitto would drop to user `mosquitto`, who cannot write
                         // the test's folder; stay the current user.
                         << "user " << getpwuid(geteuid())->pw_name << "\n"
                         << "persistence true\n"
                         << "persistence_location " << dir_ << "/\n"
                         << "autosave_interval 1\n"
                         << "log_dest file " << dir_ << "/broker.log\n"
                         << extra_config;
  }
  ~MosquittoBroker() { Kill(); }

  bool Start() {
    pid_ = fork();
    if (pid_ == 0) {
      execlp("mosquitto", "mosquitto", "-c", conf_.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    return WaitFor([&] { return PortAccepts(port_); }, 10);
  }
  void Kill() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  int port() const { return port_; }
  const std::string& dir() const { return dir_; }

 private:
  int port_ = 0;
  pid_t pid_ = -1;
  std::string dir_, conf_;
};

struct Received {
  std::string topic;
  std::string payload;
  bool retained = false;
  int qos = 0;
  int64_t unix_ms = 0;
  int expiry_s = -1;  // MQTT 5 message-expiry interval as delivered, -1 when absent
};

// Subscribes to `filter` (QoS 1) with a persistent session (clean start off, session expiry
// 1 h): messages published while it is disconnected are queued by the broker.
class RecordingSubscriber {
 public:
  RecordingSubscriber(int port, std::string filter, const std::string& client_id = "test-recorder")
      : filter_(std::move(filter)) {
    mosquitto_lib_init();
    m_ = mosquitto_new(client_id.c_str(), /*clean_session=*/false, this);
    mosquitto_int_option(m_, MOSQ_OPT_PROTOCOL_VERSION, MQTT_PROTOCOL_V5);
    mosquitto_connect_v5_callback_set(
        m_, [](mosquitto* m, void* self, int rc, int, const mosquitto_property*) {
          auto* s = static_cast<RecordingSubscriber*>(self);
          if (rc == 0) {
            mosquitto_subscribe_v5(m, nullptr, s->filter_.c_str(), 1, 0, nullptr);
            std::lock_guard<std::mutex> lock(s->mu_);
            ++s->connects_;
          }
        });
    mosquitto_subscribe_v5_callback_set(
        m_, [](mosquitto*, void* self, int, int, const int*, const mosquitto_property*) {
          auto* s = static_cast<RecordingSubscriber*>(self);
          std::lock_guard<std::mutex> lock(s->mu_);
          ++s->subscribed_;
        });
    mosquitto_message_v5_callback_set(
        m_, [](mosquitto*, void* self, const mosquitto_message* msg, const mosquitto_property* p) {
          auto* s = static_cast<RecordingSubscriber*>(self);
          Received r;
          r.topic = msg->topic;
          r.payload.assign(static_cast<const char*>(msg->payload), msg->payloadlen);
          r.retained = msg->retain;
          r.qos = msg->qos;
          r.unix_ms = NowUnixMs();
          uint32_t expiry = 0;
          if (mosquitto_property_read_int32(p, MQTT_PROP_MESSAGE_EXPIRY_INTERVAL, &expiry, false)) {
            r.expiry_s = static_cast<int>(expiry);
          }
          std::lock_guard<std::mutex> lock(s->mu_);
          s->messages_.push_back(std::move(r));
        });
    mosquitto_reconnect_delay_set(m_, 1, 1, false);
    mosquitto_property* props = nullptr;
    mosquitto_property_add_int32(&props, MQTT_PROP_SESSION_EXPIRY_INTERVAL, 3600);
    mosquitto_connect_bind_v5(m_, "127.0.0.1", port, 10, nullptr, props);
    mosquitto_property_free_all(&props);
    mosquitto_loop_start(m_);
  }
  ~RecordingSubscriber() {
    mosquitto_disconnect(m_);
    mosquitto_loop_stop(m_, true);
    mosquitto_destroy(m_);
  }
  std::vector<Received> Messages() {
    std::lock_guard<std::mutex> lock(mu_);
    return messages_;
  }
  int Subscribed() {
    std::lock_guard<std::mutex> lock(mu_);
    return subscribed_;
  }
  int Connects() {
    std::lock_guard<std::mutex> lock(mu_);
    return connects_;
  }
  // Publishes `payload` on `topic` (QoS 1) through this client.
  void Publish(const std::string& topic, const std::string& payload) {
    mosquitto_publish_v5(m_, nullptr, topic.c_str(), static_cast<int>(payload.size()),
                         payload.data(), 1, false, nullptr);
  }

 private:
  std::string filter_;
  mosquitto* m_ = nullptr;
  std::mutex mu_;
  std::vector<Received> messages_;
  int subscribed_ = 0, connects_ = 0;
};

}  // namespace p2cws::testing
