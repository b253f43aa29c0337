#include "io/vehicle_report.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/geometry2d.h"

namespace p2cws::io {
namespace {

using nlohmann::json;

constexpr const char* kKnownKeys[] = {"id",       "t_s",     "x_m",       "y_m",
                                      "lat",      "lon",     "speed_mps", "heading_deg",
                                      "length_m", "width_m", "indicator"};

ReportOutcome Accepted() {
  ReportOutcome o;
  o.accepted = true;
  return o;
}

ReportOutcome Fail(ReportReject why, std::string detail) {
  ReportOutcome o;
  o.accepted = false;
  o.reason = why;
  o.detail = std::move(detail);
  return o;
}

// Reads a required (or optional, when `required` is false) number. Returns false with `*fail`
// set when the message must be rejected; true with `*present` telling whether the key was there.
bool GetNumber(const json& obj, const char* key, bool required, double* value, bool* present,
               ReportOutcome* fail) {
  const auto it = obj.find(key);
  *present = it != obj.end();
  if (!*present) {
    if (required) *fail = Fail(ReportReject::kMissingKey, std::string("missing key '") + key + "'");
    return !required;
  }
  if (!it->is_number()) {
    *fail = Fail(ReportReject::kWrongType,
                 std::string("'") + key + "' must be a number, got " + it->type_name());
    return false;
  }
  *value = it->get<double>();
  if (!std::isfinite(*value)) {
    *fail = Fail(ReportReject::kNotFinite, std::string("'") + key + "' is not finite");
    return false;
  }
  return true;
}

bool PrintableAscii(const std::string& s) {
  return std::all_of(s.begin(), s.end(), [](char c) { return c >= 0x20 && c <= 0x7e; });
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

}  // namespace

const char* ReportRejectName(ReportReject r) {
  switch (r) {
    case ReportReject::kTooLarge:
      return "too_large";
    case ReportReject::kNotJson:
      return "not_json";
    case ReportReject::kNotObject:
      return "not_object";
    case ReportReject::kMissingKey:
      return "missing_key";
    case ReportReject::kWrongType:
      return "wrong_type";
    case ReportReject::kBadValue:
      return "bad_value";
    case ReportReject::kNotFinite:
      return "not_finite";
    case ReportReject::kNoReference:
      return "no_reference";
    case ReportReject::kSpeedImplausible:
      return "speed_implausible";
    case ReportReject::kOutsideArea:
      return "outside_area";
    case ReportReject::kStale:
      return "stale";
    case ReportReject::kFuture:
      return "future";
    case ReportReject::kOutOfOrder:
      return "out_of_order";
    case ReportReject::kAccelImplausible:
      return "accel_implausible";
    case ReportReject::kJumpImplausible:
      return "jump_implausible";
    case ReportReject::kRateLimited:
      return "rate_limited";
    case ReportReject::kTableFull:
      return "table_full";
  }
  return "unknown";
}

int64_t VehicleReportStats::Rejected() const {
  int64_t n = 0;
  for (int64_t v : rejected) n += v;
  return n;
}

ReportOutcome ParseVehicleReport(std::string_view message, const VehicleReportConfig& config,
                                 VehicleReport* out) {
  if (message.size() > config.max_message_bytes) {
    return Fail(ReportReject::kTooLarge, std::to_string(message.size()) + " bytes, limit " +
                                             std::to_string(config.max_message_bytes));
  }
  const json j = json::parse(message.begin(), message.end(), nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Fail(ReportReject::kNotJson, "not valid JSON");
  if (!j.is_object()) {
    return Fail(ReportReject::kNotObject, std::string("expected an object, got ") + j.type_name());
  }
  VehicleReport r;
  ReportOutcome fail;

  // id: string or integer.
  const auto id = j.find("id");
  if (id == j.end()) return Fail(ReportReject::kMissingKey, "missing key 'id'");
  if (id->is_string()) {
    r.id = id->get<std::string>();
  } else if (id->is_number_unsigned()) {
    r.id = std::to_string(id->get<uint64_t>());
  } else if (id->is_number_integer()) {
    r.id = std::to_string(id->get<int64_t>());
  } else {
    return Fail(ReportReject::kWrongType,
                std::string("'id' must be a string or an integer, got ") + id->type_name());
  }
  if (r.id.empty() || r.id.size() > config.max_id_chars || !PrintableAscii(r.id)) {
    return Fail(ReportReject::kBadValue, "'id' must be 1-" + std::to_string(config.max_id_chars) +
                                             " printable ASCII characters");
  }

  bool present = false;
  if (!GetNumber(j, "t_s", true, &r.t_s, &present, &fail)) return fail;

  // Position: site metres or WGS84, exactly one of the two.
  const bool has_xy = j.contains("x_m") || j.contains("y_m");
  const bool has_geo = j.contains("lat") || j.contains("lon");
  if (has_xy && has_geo) {
    return Fail(ReportReject::kBadValue, "both x_m/y_m and lat/lon given; send one position");
  }
  if (!has_xy && !has_geo) {
    return Fail(ReportReject::kMissingKey, "missing position: 'x_m' and 'y_m', or 'lat' and 'lon'");
  }
  if (has_xy) {
    if (!GetNumber(j, "x_m", true, &r.position_m.x, &present, &fail)) return fail;
    if (!GetNumber(j, "y_m", true, &r.position_m.y, &present, &fail)) return fail;
  } else {
    core::GeoPosition g;
    if (!GetNumber(j, "lat", true, &g.lat_deg, &present, &fail)) return fail;
    if (!GetNumber(j, "lon", true, &g.lon_deg, &present, &fail)) return fail;
    if (!core::ValidGeoPosition(g)) {
      return Fail(ReportReject::kBadValue,
                  "lat/lon out of range (" + Fmt(g.lat_deg) + ", " + Fmt(g.lon_deg) + ")");
    }
    if (!config.reference) {
      return Fail(ReportReject::kNoReference,
                  "lat/lon given but the site has no reference_position; send x_m/y_m");
    }
    r.position_m = core::LocalTangentPlane(*config.reference).ToLocalM(g);
    r.from_geo = true;
  }

  if (!GetNumber(j, "speed_mps", true, &r.speed_mps, &present, &fail)) return fail;
  if (r.speed_mps < 0) return Fail(ReportReject::kBadValue, "'speed_mps' is negative");
  if (!GetNumber(j, "heading_deg", true, &r.heading_compass_deg, &present, &fail)) return fail;
  if (r.heading_compass_deg < 0 || r.heading_compass_deg > 360) {
    return Fail(ReportReject::kBadValue, "'heading_deg' " + Fmt(r.heading_compass_deg) +
                                             " outside [0, 360] (compass, clockwise from north)");
  }
  if (r.heading_compass_deg == 360) r.heading_compass_deg = 0;

  bool has_len = false, has_wid = false;
  if (!GetNumber(j, "length_m", false, &r.length_m, &has_len, &fail)) return fail;
  if (!GetNumber(j, "width_m", false, &r.width_m, &has_wid, &fail)) return fail;
  if (has_len && !(r.length_m > 0 && r.length_m <= config.max_length_m)) {
    return Fail(ReportReject::kBadValue,
                "'length_m' " + Fmt(r.length_m) + " outside (0, " + Fmt(config.max_length_m) + "]");
  }
  if (has_wid && !(r.width_m > 0 && r.width_m <= config.max_width_m)) {
    return Fail(ReportReject::kBadValue,
                "'width_m' " + Fmt(r.width_m) + " outside (0, " + Fmt(config.max_width_m) + "]");
  }
  r.has_size = has_len || has_wid;

  if (const auto ind = j.find("indicator"); ind != j.end()) {
    if (!ind->is_string()) {
      return Fail(ReportReject::kWrongType,
                  std::string("'indicator' must be a string (\"left\", \"right\" or \"none\"), "
                              "got ") +
                      ind->type_name());
    }
    const std::string text = ind->get<std::string>();
    r.indicator = core::ParseIndicator(text);
    if (!r.indicator) {
      const bool show = text.size() <= 16 && PrintableAscii(text);
      return Fail(ReportReject::kBadValue, "'indicator' " + (show ? "'" + text + "' " : "") +
                                               "is not \"left\", \"right\" or \"none\"");
    }
  }

  // Stateless plausibility.
  if (r.speed_mps > config.max_speed_mps) {
    return Fail(ReportReject::kSpeedImplausible,
                "speed " + Fmt(r.speed_mps) + " m/s over " + Fmt(config.max_speed_mps));
  }
  const double dist =
      core::Hypot(r.position_m.x - config.area_center_m.x, r.position_m.y - config.area_center_m.y);
  if (!(dist <= config.max_distance_m)) {
    return Fail(ReportReject::kOutsideArea,
                "position " + Fmt(dist) + " m from the site, over " + Fmt(config.max_distance_m));
  }
  r.velocity_mps = r.speed_mps * core::DirectionFromHeadingDeg(r.heading_compass_deg);

  // Unknown keys are tolerated (see the header) and flagged for counting.
  bool unknown = false;
  for (auto it = j.begin(); it != j.end() && !unknown; ++it) {
    unknown = std::none_of(std::begin(kKnownKeys), std::end(kKnownKeys),
                           [&](const char* k) { return it.key() == k; });
  }
  *out = std::move(r);
  ReportOutcome ok;
  ok.accepted = true;
  ok.unknown_keys = unknown;
  return ok;
}

VehicleReportValidator::VehicleReportValidator(const VehicleReportConfig& c) : config_(c) {
  auto positive = [](double v, const char* key) {
    if (!(v > 0) || !std::isfinite(v)) {
      throw core::Error(std::string("vehicle reports: '") + key + "' must be > 0, got " + Fmt(v));
    }
  };
  positive(static_cast<double>(c.max_message_bytes), "max_message_bytes");
  positive(static_cast<double>(c.max_id_chars), "max_id_chars");
  positive(c.max_distance_m, "max_distance_m");
  positive(c.max_speed_mps, "max_speed_mps");
  positive(c.max_accel_mps2, "max_accel_mps2");
  positive(c.max_age_s, "max_age_s");
  positive(c.max_rate_hz, "max_rate_hz");
  positive(c.rate_burst, "rate_burst");
  positive(c.expiry_s, "expiry_s");
  positive(static_cast<double>(c.max_vehicles), "max_vehicles");
  positive(c.max_length_m, "max_length_m");
  positive(c.max_width_m, "max_width_m");
  if (!(c.max_future_s >= 0)) throw core::Error("vehicle reports: 'max_future_s' must be >= 0");
  if (!(c.speed_tolerance_mps >= 0) || !(c.jump_tolerance_m >= 0)) {
    throw core::Error("vehicle reports: tolerances must be >= 0");
  }
  if (c.reference && !core::ValidGeoPosition(*c.reference)) {
    throw core::Error("vehicle reports: reference position out of range");
  }
}

ReportOutcome VehicleReportValidator::Reject(ReportReject why, std::string detail) {
  ++stats_.rejected[static_cast<int>(why)];
  return Fail(why, std::move(detail));
}

ReportOutcome VehicleReportValidator::Submit(std::string_view message, double now_s) {
  VehicleReport r;
  ReportOutcome o = ParseVehicleReport(message, config_, &r);
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.received;
  if (o.unknown_keys) ++stats_.with_unknown_keys;
  if (!o.accepted) return Reject(o.reason, std::move(o.detail));
  return CheckAndStore(r, now_s);
}

ReportOutcome VehicleReportValidator::Submit(const VehicleReport& report, double now_s) {
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.received;
  return CheckAndStore(report, now_s);
}

ReportOutcome VehicleReportValidator::CheckAndStore(const VehicleReport& r_in, double now_s) {
  VehicleReport r = r_in;
  if (!std::isfinite(now_s) || !std::isfinite(r.t_s) || !std::isfinite(r.position_m.x) ||
      !std::isfinite(r.position_m.y) || !std::isfinite(r.speed_mps) ||
      !std::isfinite(r.velocity_mps.x) || !std::isfinite(r.velocity_mps.y)) {
    return Reject(ReportReject::kNotFinite, "time, position or speed not finite");
  }
  if (r.t_s < now_s - config_.max_age_s) {
    return Reject(ReportReject::kStale, "t_s " + Fmt(r.t_s) + " is " + Fmt(now_s - r.t_s) +
                                            " s old, limit " + Fmt(config_.max_age_s));
  }
  if (r.t_s > now_s + config_.max_future_s) {
    return Reject(ReportReject::kFuture, "t_s " + Fmt(r.t_s) + " is " + Fmt(r.t_s - now_s) +
                                             " s in the future, limit " +
                                             Fmt(config_.max_future_s));
  }
  ExpireLocked(now_s);
  auto it = vehicles_.find(r.id);
  if (it == vehicles_.end()) {
    if (vehicles_.size() >= config_.max_vehicles) {
      return Reject(ReportReject::kTableFull,
                    std::to_string(config_.max_vehicles) + " vehicles already tracked");
    }
    Entry e;
    r.received_s = now_s;
    e.last = r;
    e.tokens = config_.rate_burst - 1;
    e.tokens_at_s = now_s;
    vehicles_.emplace(r.id, std::move(e));
    ++stats_.accepted;
    return Accepted();
  }
  Entry& e = it->second;
  const VehicleReport& p = e.last;
  const double dt = r.t_s - p.t_s;
  if (!(dt > 0)) {
    return Reject(ReportReject::kOutOfOrder,
                  "t_s " + Fmt(r.t_s) + " not after the last report's " + Fmt(p.t_s));
  }
  const double dv = std::abs(r.speed_mps - p.speed_mps);
  if (dv > config_.max_accel_mps2 * dt + config_.speed_tolerance_mps) {
    return Reject(
        ReportReject::kAccelImplausible,
        "speed " + Fmt(p.speed_mps) + " -> " + Fmt(r.speed_mps) + " m/s in " + Fmt(dt) + " s");
  }
  // Distance the vehicle can have covered: the faster of the two speeds for dt, plus what the
  // acceleration bound adds, plus GNSS noise.
  const double moved =
      core::Hypot(r.position_m.x - p.position_m.x, r.position_m.y - p.position_m.y);
  const double reach = std::max(r.speed_mps, p.speed_mps) * dt +
                       0.5 * config_.max_accel_mps2 * dt * dt + config_.jump_tolerance_m;
  if (moved > reach) {
    return Reject(ReportReject::kJumpImplausible,
                  "moved " + Fmt(moved) + " m in " + Fmt(dt) + " s, at most " + Fmt(reach));
  }
  // Token bucket on the receiver clock (a sender cannot buy rate by lying about t_s), charged
  // only for otherwise plausible reports, so a spoofer's implausible messages cannot starve the
  // real vehicle of its rate.
  e.tokens = std::min(config_.rate_burst,
                      e.tokens + std::max(0.0, now_s - e.tokens_at_s) * config_.max_rate_hz);
  e.tokens_at_s = std::max(e.tokens_at_s, now_s);
  if (e.tokens < 1) {
    return Reject(ReportReject::kRateLimited,
                  "vehicle '" + r.id + "' over " + Fmt(config_.max_rate_hz) + " Hz");
  }
  e.tokens -= 1;
  r.received_s = now_s;
  e.last = r;
  ++stats_.accepted;
  return Accepted();
}

int VehicleReportValidator::ExpireLocked(double now_s) {
  int n = 0;
  for (auto it = vehicles_.begin(); it != vehicles_.end();) {
    if (now_s - it->second.last.received_s > config_.expiry_s) {
      it = vehicles_.erase(it);
      ++n;
    } else {
      ++it;
    }
  }
  stats_.expired += n;
  return n;
}

int VehicleReportValidator::Expire(double now_s) {
  std::lock_guard<std::mutex> lock(mu_);
  return ExpireLocked(now_s);
}

std::vector<VehicleReport> VehicleReportValidator::Vehicles(double now_s) {
  std::lock_guard<std::mutex> lock(mu_);
  ExpireLocked(now_s);
  std::vector<VehicleReport> out;
  out.reserve(vehicles_.size());
  for (const auto& [id, e] : vehicles_) out.push_back(e.last);
  return out;
}

size_t VehicleReportValidator::NumVehicles() const {
  std::lock_guard<std::mutex> lock(mu_);
  return vehicles_.size();
}

VehicleReportStats VehicleReportValidator::Stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

VehicleReportLog ReadVehicleReportFile(const std::string& path, const VehicleReportConfig& config) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw core::Error("vehicle reports '" + path + "': cannot open");
  VehicleReportLog log;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    VehicleReport r;
    const ReportOutcome o = ParseVehicleReport(line, config, &r);
    if (!o.accepted) {
      ++log.rejected[static_cast<int>(o.reason)];
      log.errors.push_back(path + ":" + std::to_string(n) + ": " + ReportRejectName(o.reason) +
                           ": " + o.detail);
      continue;
    }
    log.reports.push_back(std::move(r));
    log.lines.push_back(n);
  }
  if (in.bad()) throw core::Error("vehicle reports '" + path + "': read error");
  return log;
}

VehicleReportReplay::VehicleReportReplay(VehicleReportLog log) : log_(std::move(log)) {
  std::vector<size_t> order(log_.reports.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return log_.reports[a].t_s < log_.reports[b].t_s; });
  VehicleReportLog sorted;
  sorted.errors = std::move(log_.errors);
  sorted.rejected = log_.rejected;
  for (size_t i : order) {
    sorted.reports.push_back(std::move(log_.reports[i]));
    sorted.lines.push_back(log_.lines[i]);
  }
  log_ = std::move(sorted);
}

size_t VehicleReportReplay::FeedUntil(double now_s, VehicleReportValidator* validator,
                                      double shift_s) {
  size_t n = 0;
  while (next_ < log_.reports.size() && log_.reports[next_].t_s <= now_s) {
    if (shift_s == 0) {
      validator->Submit(log_.reports[next_++], now_s);
    } else {
      VehicleReport r = log_.reports[next_++];
      r.t_s += shift_s;
      validator->Submit(r, now_s + shift_s);
    }
    ++n;
  }
  return n;
}

}  // namespace p2cws::io
