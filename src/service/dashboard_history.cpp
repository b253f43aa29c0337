// The dashboard's conflict history (docs/SERVICE.md "Conflict history"): /history,
// /api/conflicts, /clips/NAME and /report[/NAME], all read from the conflict store
// (docs/ANALYTICS.md) and the report written beside the state directory.
#include <fcntl.h>
#include <httplib.h>
#include <spdlog/spdlog.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <sstream>

#include "core/error.h"
#include "core/log_throttle.h"
#include "core/system.h"
#include "report/load.h"
#include "report/report.h"
#include "report/time_range.h"
#include "service/dashboard.h"
#include "service/dashboard_send.h"
#include "service/http_router.h"

namespace p2cws::service {
namespace {

using detail::SendJson;
using detail::SendPage;
using nlohmann::json;
namespace fs = std::filesystem;

constexpr size_t kMaxNameStem = 128;           // the longest file name stem served
constexpr size_t kReadChunkBytes = 64 << 10;   // a clip is sent this much at a time
constexpr int64_t kMaxFigureBytes = 64 << 20;  // a report page or figure read whole, at most

core::LogThrottle& Throttle() {
  static core::LogThrottle t(3, 60);
  return t;
}

// [A-Za-z0-9_-]{1,128} followed by one of `extensions` (each with its dot).
bool IsSafeName(const std::string& name, std::initializer_list<const char*> extensions) {
  for (const char* ext : extensions) {
    const size_t n = std::char_traits<char>::length(ext);
    if (name.size() <= n || name.compare(name.size() - n, n, ext) != 0) continue;
    const size_t stem = name.size() - n;
    if (stem > kMaxNameStem) return false;
    return std::all_of(name.begin(), name.begin() + static_cast<std::ptrdiff_t>(stem), [](char c) {
      return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
             c == '_' || c == '-';
    });
  }
  return false;
}

int LevelRank(const std::string& level) {
  if (level == "advisory") return 1;
  if (level == "warning") return 2;
  if (level == "imminent") return 3;
  return 0;  // not one of the three: below every filter
}

json Opt(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }
json Opt(const std::optional<std::string>& v) { return v ? json(*v) : json(nullptr); }

// The clip column ("clips/NAME", relative to the store's folder) as the /clips/ URL, or null
// when it names anything else.
json ClipUrl(const std::optional<std::string>& clip) {
  if (!clip || clip->rfind("clips/", 0) != 0) return nullptr;
  const std::string name = clip->substr(6);
  return IsClipName(name) ? json("/clips/" + name) : json(nullptr);
}

// Every column of the row (docs/ANALYTICS.md), plus its start in ISO form and the clip URL.
// The row's `source` (a local path) is left out.
json RowJson(const report::ConflictRow& c) {
  return {{"rsu_id", c.rsu_id},
          {"conflict_id", c.conflict_id},
          {"camera", c.camera},
          {"crosswalk_id", Opt(c.crosswalk_id)},
          {"lane_id", Opt(c.lane_id)},
          {"maneuver", c.maneuver},
          {"pedestrian_id", c.pedestrian_id},
          {"vehicle_id", c.vehicle_id},
          {"vehicle_source", c.vehicle_source},
          {"vehicle_class", c.vehicle_class},
          {"start_unix_ms", c.start_unix_ms},
          {"end_unix_ms", c.end_unix_ms},
          {"max_level", c.max_level},
          {"min_ttc_s", Opt(c.min_ttc_s)},
          {"pet_s", Opt(c.pet_s)},
          {"min_distance_m", Opt(c.min_distance_m)},
          {"vehicle_speed_mps", Opt(c.vehicle_speed_mps)},
          {"pedestrian_speed_mps", Opt(c.pedestrian_speed_mps)},
          {"p_cross_max", Opt(c.p_cross_max)},
          {"point_x_m", Opt(c.point_x_m)},
          {"point_y_m", Opt(c.point_y_m)},
          {"clip", Opt(c.clip)},
          {"clip_url", ClipUrl(c.clip)}};
}

// An open file descriptor, closed with its last owner (the content provider's copies).
struct Fd {
  int fd = -1;
  explicit Fd(int f) : fd(f) {}
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
};

// `dir`/`name` as a regular file, never through a symlink at `name` (O_NOFOLLOW); nullptr when
// it does not exist or is anything else. `size` is set on success.
std::shared_ptr<Fd> OpenRegular(const std::string& dir, const std::string& name, int64_t* size) {
  const std::string path = dir + "/" + name;
  auto f = std::make_shared<Fd>(::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_CLOEXEC));
  if (f->fd < 0) return nullptr;
  struct stat st {};
  if (::fstat(f->fd, &st) != 0 || !S_ISREG(st.st_mode)) return nullptr;
  *size = static_cast<int64_t>(st.st_size);
  return f;
}

bool ReadWhole(int fd, int64_t size, std::string* out) {
  out->resize(static_cast<size_t>(size));
  size_t done = 0;
  while (done < out->size()) {
    const ssize_t n = ::pread(fd, out->data() + done, out->size() - done, static_cast<off_t>(done));
    if (n <= 0) return false;
    done += static_cast<size_t>(n);
  }
  return true;
}

void NotFound(httplib::Response& res) { SendJson(res, {{"error", "not found"}}, 404); }

// The one byte range of a request, made explicit for httplib ([first, last], last clamped to the
// file). False: unsatisfiable (RFC 9110 §14.1.2: every range starts past the end, or is empty)
// or several ranges (browsers ask for one; a list of overlapping ranges multiplies the
// response).
bool NormaliseRange(httplib::Ranges& ranges, int64_t size) {
  if (ranges.size() != 1 || size <= 0) return false;
  auto& [first, last] = ranges.front();
  if (first < 0) {  // suffix: the last `last` bytes
    if (last <= 0) return false;
    first = std::max<int64_t>(0, size - last);
    last = size - 1;
    return true;
  }
  if (first >= size) return false;
  if (last < 0 || last >= size) last = size - 1;
  return first <= last;
}

// Injected into the served report so that its figure names resolve under /report/.
std::string ForDashboard(std::string html) {
  const size_t head = html.find("<head>");
  if (head != std::string::npos) html.insert(head + 6, "<base href=\"/report/\">");
  // The report links each clip relative to its own folder; here they are /clips/NAME.
  static const std::regex clip_link(R"re(href="[^"]*clips/([A-Za-z0-9_-]{1,128}\.(mp4|webm))")re");
  return std::regex_replace(html, clip_link, "href=\"/clips/$1\"");
}

}  // namespace

bool IsClipName(const std::string& name) { return IsSafeName(name, {".mp4", ".webm"}); }
bool IsFigureName(const std::string& name) { return IsSafeName(name, {".svg", ".png"}); }

void Dashboard::AddHistoryRoutes() {
  Dashboard* self = this;
  httplib::Server& srv = *router_;
  srv.Get("/history", [](const httplib::Request&, httplib::Response& res) {
    SendPage(res, HistoryPageHtml());
  });
  srv.Get("/api/conflicts", [self](const httplib::Request& req, httplib::Response& res) {
    self->HandleConflicts(req, res);
  });
  // Every /clips/ path reaches this handler, so anything but a plain name gets the same 404.
  srv.Get(R"(/clips/(.*))", [self](const httplib::Request& req, httplib::Response& res) {
    // httplib (its own parser) fills `ranges`; the handler makes them explicit for the
    // response (a const_cast of the request httplib owns for this call, not of a constant).
    auto& ranges = const_cast<httplib::Request&>(req).ranges;
    const httplib::Ranges asked = ranges;
    ranges.clear();  // an error response is sent whole
    const std::string name = req.matches[1];
    if (self->config_.analytics_db.empty() || !IsClipName(name)) return NotFound(res);
    const std::string dir = fs::path(self->config_.analytics_db).parent_path().string();
    int64_t size = 0;
    const auto file = OpenRegular((dir.empty() ? "." : dir) + "/clips", name, &size);
    if (!file) return NotFound(res);
    res.set_header("Accept-Ranges", "bytes");
    res.set_header("Cache-Control", "no-cache");
    if (!asked.empty()) {
      httplib::Ranges one = asked;
      if (!NormaliseRange(one, size)) {
        res.set_header("Content-Range", "bytes */" + std::to_string(size));
        SendJson(res, {{"error", "range not satisfiable"}}, 416);
        return;
      }
      ranges = one;  // httplib writes 206, Content-Range and these bytes from the provider
      res.status = 206;
    }
    const char* type = name.size() > 5 && name.compare(name.size() - 5, 5, ".webm") == 0
                           ? "video/webm"
                           : "video/mp4";
    // Read at the offsets httplib asks for, a chunk at a time: no whole-file load.
    res.set_content_provider(static_cast<size_t>(size), type,
                             [file](size_t offset, size_t length, httplib::DataSink& sink) {
                               std::string buf(std::min(length, kReadChunkBytes), '\0');
                               const ssize_t n = ::pread(file->fd, buf.data(), buf.size(),
                                                         static_cast<off_t>(offset));
                               if (n <= 0)
                                 return false;  // the file shrank: the connection is closed
                               return sink.write(buf.data(), static_cast<size_t>(n));
                             });
  });
  srv.Get("/report",
          [self](const httplib::Request&, httplib::Response& res) { self->HandleReport(res); });
  srv.Get(R"(/report/(.*))", [self](const httplib::Request& req, httplib::Response& res) {
    const std::string name = req.matches[1];
    if (self->config_.state_dir.empty() || !IsFigureName(name)) return NotFound(res);
    int64_t size = 0;
    const auto file = OpenRegular(self->config_.state_dir + "/report", name, &size);
    std::string body;
    if (!file || size > kMaxFigureBytes || !ReadWhole(file->fd, size, &body)) return NotFound(res);
    const bool svg = name.compare(name.size() - 4, 4, ".svg") == 0;
    // An SVG is a document: nothing in it may run or load.
    if (svg)
      res.set_header("Content-Security-Policy", "default-src 'none'; style-src 'unsafe-inline'");
    res.set_header("Cache-Control", "no-cache");
    res.set_content(body, svg ? "image/svg+xml" : "image/png");
  });
}

// GET /api/conflicts: the parameters checked one by one (a 400 names the first bad one), the
// store read read-only through the report's loader, then filtered, newest first.
void Dashboard::HandleConflicts(const httplib::Request& req, httplib::Response& res) const {
  auto bad = [&](const std::string& param, const std::string& why) {
    SendJson(res, {{"error", "parameter '" + param + "': " + why}, {"parameter", param}}, 400);
  };
  for (const auto& [key, value] : req.params) {
    if (key != "from" && key != "to" && key != "min_level" && key != "crosswalk" &&
        key != "limit") {
      return bad(key, "unknown (from, to, min_level, crosswalk, limit)");
    }
    if (req.get_param_value_count(key) != 1) return bad(key, "given more than once");
  }
  report::TimeRange range;
  for (const char* key : {"from", "to"}) {
    if (!req.has_param(key)) continue;
    try {
      const int64_t t = report::ParseIso8601Utc(req.get_param_value(key), key);
      (std::string(key) == "from" ? range.from_unix_ms : range.to_unix_ms) = t;
    } catch (const core::Error&) {
      return bad(key, "not an ISO 8601 UTC time (2026-01-01, 2026-01-01T08:00[:00][Z])");
    }
  }
  if (range.from_unix_ms >= range.to_unix_ms) return bad("to", "must be later than 'from'");
  int min_rank = 0;
  if (req.has_param("min_level")) {
    min_rank = LevelRank(req.get_param_value("min_level"));
    if (min_rank == 0) return bad("min_level", "must be advisory, warning or imminent");
  }
  const bool by_crosswalk = req.has_param("crosswalk");
  const std::string crosswalk = req.get_param_value("crosswalk");
  if (by_crosswalk && crosswalk.empty()) return bad("crosswalk", "must not be empty");
  size_t limit = config_.default_conflicts_limit;
  if (req.has_param("limit")) {
    const std::string text = req.get_param_value("limit");
    const bool digits =
        !text.empty() && text.size() <= 7 &&
        std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; });
    limit = digits ? std::stoul(text) : 0;
    if (limit < 1 || limit > config_.max_conflicts_limit) {
      return bad("limit",
                 "must be a whole number from 1 to " + std::to_string(config_.max_conflicts_limit));
    }
  }
  if (config_.analytics_db.empty()) {
    SendJson(res, {{"error", "no conflict store configured (analytics)"}}, 503);
    return;
  }
  report::ConflictData data;
  try {
    data = report::LoadSqlite(config_.analytics_db, range);
  } catch (const core::Error& e) {  // logged, not shown: it names the local path
    if (auto n = Throttle().Allow("history-load"); n >= 0) {
      spdlog::warn("dashboard: /api/conflicts: {}{}", e.what(), core::Suppressed(n));
    }
    SendJson(res, {{"error", "the conflict store cannot be read (see the unit's log)"}}, 503);
    return;
  }
  json rows = json::array();
  size_t total = 0;
  // The loader gives start_unix_ms order; newest first here.
  for (auto it = data.conflicts.rbegin(); it != data.conflicts.rend(); ++it) {
    if (LevelRank(it->max_level) < min_rank) continue;
    if (by_crosswalk && it->crosswalk_id.value_or("") != crosswalk) continue;
    if (++total <= limit) rows.push_back(RowJson(*it));
  }
  SendJson(res, {{"conflicts", rows}, {"total", total}, {"limit", limit}});
}

// GET /report: the report of the whole store, rewritten when the last one is older than
// report_min_interval_s (one writer at a time; a request meanwhile waits and reuses it).
void Dashboard::HandleReport(httplib::Response& res) {
  if (config_.analytics_db.empty() || config_.state_dir.empty()) {
    SendJson(res, {{"error", "no conflict store configured (analytics)"}}, 503);
    return;
  }
  const std::string out = config_.state_dir + "/report";
  std::lock_guard<std::mutex> lock(report_mu_);
  const int64_t now = core::SteadyMicros();
  const bool fresh =
      report_steady_us_ >= 0 &&
      now - report_steady_us_ < static_cast<int64_t>(config_.report_min_interval_s * 1e6) &&
      fs::exists(out + "/report.html");
  if (!fresh) {
    try {
      std::error_code ec;
      fs::create_directories(out, ec);
      report::ReportOptions o;
      o.sqlite_paths = {config_.analytics_db};
      o.out_dir = out;
      report::WriteReport(o);
      report_steady_us_ = now;
    } catch (const std::exception& e) {  // logged, not shown: it names local paths
      if (auto n = Throttle().Allow("history-report"); n >= 0) {
        spdlog::warn("dashboard: /report: {}{}", e.what(), core::Suppressed(n));
      }
      SendJson(res, {{"error", "the report cannot be written (see the unit's log)"}}, 503);
      return;
    }
  }
  int64_t size = 0;
  const auto file = OpenRegular(out, "report.html", &size);
  std::string html;
  if (!file || size > kMaxFigureBytes || !ReadWhole(file->fd, size, &html)) {
    SendJson(res, {{"error", "the report cannot be read"}}, 503);
    return;
  }
  res.set_header("Cache-Control", "no-store");
  SendPage(res, ForDashboard(std::move(html)));
}

}  // namespace p2cws::service
