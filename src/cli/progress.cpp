#include "cli/progress.h"

#include <unistd.h>

#include <cstdio>

namespace p2cws::cli {

ProgressBar::ProgressBar(std::string label, int64_t total)
    : label_(std::move(label)), total_(total), tty_(isatty(fileno(stderr))) {
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

void ProgressBar::Update(int64_t done, const std::string& suffix) {
  const auto now = std::chrono::steady_clock::now();
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  if (tty_) {
    if (now - last_draw_ < std::chrono::milliseconds(100) && done != total_) return;
    last_draw_ = now;
    if (total_ > 0) {
      constexpr int kWidth = 30;
      const double f = std::min(1.0, static_cast<double>(done) / total_);
      const int fill = static_cast<int>(f * kWidth);
      const double eta = f > 0 ? elapsed * (1 - f) / f : 0;
      std::fprintf(stderr, "\r%s [%.*s%*s] %3d%% %lld/%lld  %.0fs left  %s\033[K", label_.c_str(),
                   fill, "##############################", kWidth - fill, "",
                   static_cast<int>(f * 100), static_cast<long long>(done),
                   static_cast<long long>(total_), eta, suffix.c_str());
    } else {
      std::fprintf(stderr, "\r%s %lld  %.0fs  %s\033[K", label_.c_str(),
                   static_cast<long long>(done), elapsed, suffix.c_str());
    }
    std::fflush(stderr);
    return;
  }
  if (total_ <= 0) return;
  const int decile = static_cast<int>(10 * done / total_);
  if (decile == last_decile_) return;
  last_decile_ = decile;
  std::fprintf(stderr, "%s %3d%% (%lld/%lld, %.1fs) %s\n", label_.c_str(), decile * 10,
               static_cast<long long>(done), static_cast<long long>(total_), elapsed,
               suffix.c_str());
}

void ProgressBar::Finish(const std::string& suffix) {
  if (tty_) {
    Update(total_ > 0 ? total_ : 0, suffix);
    std::fprintf(stderr, "\n");
  }
}

}  // namespace p2cws::cli
