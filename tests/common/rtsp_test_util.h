// A local RTSP camera for tests: tools/rtsp_test_server.py (GStreamer's RTSP server library via
// Debian python3-gi) on a free loopback port, killed with SIGKILL and restarted on the same port.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "common/mqtt_test_util.h"  // FreeLoopbackPort, PortAccepts, WaitFor

namespace p2cws::testing {

class RtspServer {
 public:
  explicit RtspServer(std::vector<std::string> extra = {}) : extra_(std::move(extra)) {
    port_ = FreeLoopbackPort();
  }
  ~RtspServer() { Kill(); }
  bool Start() {
    const std::string script = std::string(P2CWS_SOURCE_DIR) + "/tools/rtsp_test_server.py";
    const std::string port = std::to_string(port_);
    pid_ = fork();
    if (pid_ == 0) {
      std::vector<const char*> argv = {"/usr/bin/python3", script.c_str(), "--port", port.c_str()};
      for (const auto& e : extra_) argv.push_back(e.c_str());
      argv.push_back(nullptr);
      freopen("/dev/null", "w", stdout);
      execv(argv[0], const_cast<char* const*>(argv.data()));
      _exit(127);
    }
    return WaitFor([&] { return PortAccepts(port_); }, 15);
  }
  void Kill() {
    if (pid_ <= 0) return;
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }
  std::string Uri() const { return "rtsp://127.0.0.1:" + std::to_string(port_) + "/cam"; }

 private:
  std::vector<std::string> extra_;
  int port_ = 0;
  pid_t pid_ = -1;
};

inline bool HaveRtspServerDeps() {
  return std::system(
             "/usr/bin/python3 -c 'import gi; gi.require_version(\"GstRtspServer\", "
             "\"1.0\")' 2>/dev/null") == 0;
}

}  // namespace p2cws::testing
