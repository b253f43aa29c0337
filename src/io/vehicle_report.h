// Vehicle reports from on-board units (OBUs): the JSON a vehicle (or a V2X back end relaying its
// CAM / BSM) sends to the RSU over MQTT, and the recorded report files `p2cws run
// --vehicle-reports FILE.jsonl` replays. docs/MQTT.md documents the format and
// docs/schemas/vehicle_report.schema.json is its JSON Schema.
//
// Contract
//   Inputs : one JSON object per message (one per line in a file):
//              {"id": "obu-17" | 17, "t_s": 12.3,            // sender clock = the site's time base
//               "x_m": 4.1, "y_m": -2.0,                     // site metres (x east, y north) OR
//               "lat": 48.1372, "lon": 11.5762,              // WGS84, needs the site's reference
//               "speed_mps": 8.3, "heading_deg": 92.5,       // compass: clockwise from north
//               "length_m": 4.5, "width_m": 1.8,             // optional
//               "indicator": "left" | "right" | "none"}      // optional: the turn indicator
//            Unknown keys are tolerated (vendors add fields; a newer OBU must not be dropped by
//            an older RSU) and counted in Stats().with_unknown_keys.
//   Outputs: VehicleReport in site metres with its velocity; VehicleReportValidator keeps the
//            latest plausible report per vehicle and expires vehicles after silence.
//   Errors : nothing on the per-message path throws: every message is either accepted or
//            rejected with a ReportReject reason (counted) and a one-line detail. Only the
//            validator's constructor (bad config) and ReadVehicleReportFile (cannot open the
//            file) throw core::Error.
//
// Plausibility follows ETSI TS 103 759's checks (../shared/docs/V2X.md): speed above 70 m/s,
// acceleration above 10 m/s², a position jump the reported speeds cannot explain, a position
// far outside radio range, stale (> 2 s) or future (> 0.1 s) timestamps, a per-vehicle rate
// limit, expiry after 1.5 s of silence; a changed id (pseudonym) simply starts a new vehicle.
//
// Example
//   io::VehicleReportConfig cfg;
//   cfg.reference = site.reference;                 // enables lat/lon
//   io::VehicleReportValidator v(cfg);
//   auto r = v.Submit(R"({"id":7,"t_s":3.0,"x_m":1,"y_m":2,"speed_mps":5,"heading_deg":90})", 3.0);
//   if (!r.accepted) log(ReportRejectName(r.reason), r.detail);
//   for (const io::VehicleReport& veh : v.Vehicles(now_s)) ...
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <mutex>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/geo.h"
#include "core/types.h"

namespace p2cws::io {

struct VehicleReport {
  std::string id;                  // station id as sent; an integer id becomes its decimal text
  double t_s = 0;                  // sender time, seconds, the site's time base
  cv::Point2d position_m;          // site ground plane, metres (x east, y north)
  double speed_mps = 0;            // >= 0
  double heading_compass_deg = 0;  // compass, clockwise from north, [0, 360)
  cv::Point2d velocity_mps;        // speed along the heading, site metres per second
  double length_m = 4.5;           // footprint (defaults: a passenger car)
  double width_m = 1.8;
  bool has_size = false;  // length_m / width_m were in the message
  // The turn indicator ("indicator", or a CAM's exteriorLights); nullopt when not reported.
  std::optional<core::Indicator> indicator;
  bool from_geo = false;  // position came as lat/lon
  double received_s = 0;  // receiver time (`now` of Submit) of the accepted report
};

// Why a message was rejected. Parse-stage reasons first, then the stateful checks.
enum class ReportReject : uint8_t {
  kTooLarge = 0,      // message over max_message_bytes
  kNotJson,           // not valid JSON
  kNotObject,         // valid JSON but not an object
  kMissingKey,        // a required key is absent
  kWrongType,         // a key has the wrong JSON type
  kBadValue,          // out of its domain: empty/long id, heading outside [0, 360], speed < 0,
                      // size <= 0 or too large, lat/lon out of range, both position forms
  kNotFinite,         // NaN / inf (e.g. 1e999)
  kNoReference,       // lat/lon but the site has no reference_position
  kSpeedImplausible,  // speed_mps > max_speed_mps
  kOutsideArea,       // farther than max_distance_m from the site origin
  kStale,             // t_s older than now - max_age_s
  kFuture,            // t_s newer than now + max_future_s
  kOutOfOrder,        // t_s not after this vehicle's last accepted report (replay / duplicate)
  kAccelImplausible,  // speed change needs more than max_accel_mps2
  kJumpImplausible,   // position moved farther than the reported speeds allow
  kRateLimited,       // over max_rate_hz for this vehicle (token bucket)
  kTableFull,         // a new vehicle while max_vehicles are tracked
};
constexpr int kNumReportRejects = static_cast<int>(ReportReject::kTableFull) + 1;
const char* ReportRejectName(ReportReject r);  // "too_large", "not_json", ... (metrics labels)

struct VehicleReportConfig {
  size_t max_message_bytes = 4096;  // a CAM-sized JSON is ~200 bytes; bigger is abuse
  size_t max_id_chars = 64;
  std::optional<core::GeoPosition> reference;  // the site's reference_position (for lat/lon)
  cv::Point2d area_center_m{0, 0};   // site metres; "far outside radio range" is measured from here
  double max_distance_m = 1000;      // ITS-G5 / C-V2X radio range order of magnitude
  double max_speed_mps = 70;         // TS 103 759 style bound (252 km/h)
  double max_accel_mps2 = 10;        // ~1 g; harder braking than any car manages
  double speed_tolerance_mps = 1.0;  // GNSS speed noise allowed on top of max_accel * dt
  double jump_tolerance_m = 3.0;     // GNSS position noise allowed on top of the travelled distance
  double max_age_s = 2.0;            // ETSI receivers drop messages ~2 s old
  double max_future_s = 0.1;         // ETSI uses ~40 ms; MQTT paths add clock tolerance
  double max_rate_hz = 20;           // per vehicle, sustained (CAMs are 1-10 Hz)
  double rate_burst = 5;             // token bucket depth, messages
  double expiry_s = 1.5;             // a vehicle silent this long is dropped (V2X.md: 1-2 s)
  size_t max_vehicles = 512;         // table cap: a flood of fresh ids cannot grow memory
  double max_length_m = 30;          // articulated bus / truck
  double max_width_m = 5;
};

struct ReportOutcome {
  bool accepted = false;
  ReportReject reason = ReportReject::kNotJson;  // meaningful when !accepted
  std::string detail;                            // e.g. "missing key 'speed_mps'"
  bool unknown_keys = false;                     // the message carried keys that are ignored
};

// Parses and checks one message without any per-vehicle state (schema, size, finiteness,
// domains, speed bound, area, lat/lon conversion). Never throws.
ReportOutcome ParseVehicleReport(std::string_view message, const VehicleReportConfig& config,
                                 VehicleReport* out);

struct VehicleReportStats {
  int64_t received = 0;
  int64_t accepted = 0;
  std::array<int64_t, kNumReportRejects> rejected{};
  int64_t with_unknown_keys = 0;  // accepted or not: messages that carried keys we ignore
  int64_t expired = 0;            // vehicles dropped after silence
  int64_t Rejected() const;
};

// Keeps the latest plausible report per vehicle. Thread-safe (an MQTT callback thread submits
// while the pipeline thread reads); memory is bounded by max_vehicles.
class VehicleReportValidator {
 public:
  // Throws core::Error naming the key when a config value is out of its domain.
  explicit VehicleReportValidator(const VehicleReportConfig& config);

  // One message received at `now_s` (the site's time base). Never throws.
  ReportOutcome Submit(std::string_view message, double now_s);
  // An already parsed report (ParseVehicleReport), e.g. from a replayed file.
  ReportOutcome Submit(const VehicleReport& report, double now_s);

  // Drops vehicles whose last accepted report was received more than expiry_s before now_s;
  // returns how many.
  int Expire(double now_s);
  // The live vehicles (after Expire(now_s)), ordered by id.
  std::vector<VehicleReport> Vehicles(double now_s);
  size_t NumVehicles() const;

  VehicleReportStats Stats() const;
  const VehicleReportConfig& Config() const { return config_; }

 private:
  struct Entry {
    VehicleReport last;
    double tokens = 0;
    double tokens_at_s = 0;
  };
  ReportOutcome Reject(ReportReject why, std::string detail);
  ReportOutcome CheckAndStore(const VehicleReport& r, double now_s);
  int ExpireLocked(double now_s);

  VehicleReportConfig config_;
  mutable std::mutex mu_;
  std::map<std::string, Entry> vehicles_;
  VehicleReportStats stats_;
};

// A recorded report file (JSON Lines). Lines that fail ParseVehicleReport are listed as
// "FILE:LINE: reason: detail" and the rest are kept; blank lines are skipped.
struct VehicleReportLog {
  std::vector<VehicleReport> reports;  // parse-valid reports in file order
  std::vector<int> lines;              // 1-based line of each report
  std::vector<std::string> errors;
  std::array<int64_t, kNumReportRejects> rejected{};
};
// Throws core::Error only when the file cannot be read.
VehicleReportLog ReadVehicleReportFile(const std::string& path, const VehicleReportConfig& config);

// Replays a log into a validator in sender time: FeedUntil(now_s) submits every report with
// t_s <= now_s not yet submitted (reports sorted by t_s, stable), received at `now_s`.
class VehicleReportReplay {
 public:
  explicit VehicleReportReplay(VehicleReportLog log);
  // Submits every report with t_s <= now_s (the file's clock), received at now_s; with
  // `shift_s`, report and receive times are moved by it onto the validator's clock (a file in
  // video time fed to a live validator on UNIX time). Returns the number submitted.
  size_t FeedUntil(double now_s, VehicleReportValidator* validator, double shift_s = 0);
  bool Done() const { return next_ >= log_.reports.size(); }

 private:
  VehicleReportLog log_;
  size_t next_ = 0;
};

}  // namespace p2cws::io
