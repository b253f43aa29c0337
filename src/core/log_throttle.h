// Throttled logging for per-frame / per-message events: at most `burst` lines per key in each
// `period_s`; what was held back is summarised ("... 1234 more suppressed") with the next line
// that passes. A camera that is down for a week logs a few lines a minute, not a disk full.
//
//   static LogThrottle throttle(/*burst=*/5, /*period_s=*/60);
//   if (auto n = throttle.Allow("camera-down"); n >= 0) spdlog::warn("camera down{}",
//   Suppressed(n));
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>

namespace p2cws::core {

class LogThrottle {
 public:
  explicit LogThrottle(int burst = 5, double period_s = 60) : burst_(burst), period_s_(period_s) {}
  // -1: suppress this line. Otherwise log it; the value is how many lines of this key were
  // suppressed since the last one that passed.
  int64_t Allow(const std::string& key) {
    const double now =
        std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
    std::lock_guard<std::mutex> lock(mu_);
    Slot& s = slots_[key];
    if (now - s.window_start_s >= period_s_) {
      s.window_start_s = now;
      s.in_window = 0;
    }
    if (s.in_window >= burst_) {
      ++s.suppressed;
      return -1;
    }
    ++s.in_window;
    const int64_t n = s.suppressed;
    s.suppressed = 0;
    return n;
  }

 private:
  struct Slot {
    double window_start_s = -1e18;
    int in_window = 0;
    int64_t suppressed = 0;
  };
  int burst_;
  double period_s_;
  std::mutex mu_;
  std::map<std::string, Slot> slots_;
};

// " (N similar messages suppressed)" or "".
inline std::string Suppressed(int64_t n) {
  return n > 0 ? " (" + std::to_string(n) + " similar messages suppressed)" : "";
}

}  // namespace p2cws::core
