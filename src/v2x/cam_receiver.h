// CamReceiver — turns received datagrams into vehicle reports for the warning engine, and drops
// everything a careful C-ITS receiver drops, counting each drop by reason.
//
// Inputs: one datagram (GeoNetworking packet, or an Ethernet II frame when configured) and the
//   receiver's UTC clock `now_utc_us` (see its_time.h); Expire(now) once in a while.
// Outputs: Result with either a VehicleReport (station id, type, generation time, position in
//   site metres and WGS84, speed, heading, velocity, size) or the reject reason and a message.
// Checks, in order (docs/V2X.md):
//   1. size cap (max_datagram_bytes);
//   2. GeoNetworking version 1, unsecured, SHB, BTP-B, every length consistent; BTP port 2001;
//   3. ItsPduHeader messageID 2 and protocolVersion 2 (EN 302 637-2 V1.4.1);
//   4. full UPER decode: every constraint, all bits consumed up to the zero padding;
//   5. a vehicle high-frequency container (an RSU's CAM is no vehicle report);
//   6. freshness: generation time at most max_future_ms ahead / max_age_ms behind `now`;
//   7. plausibility: position available and within max_distance_m of the RSU, speed <=
//      max_speed_mps, |reported longitudinal acceleration| <= max_acceleration_mps2;
//   8. per station: newer than the last accepted CAM, token-bucket rate limit, position jump and
//      speed change consistent with the elapsed time (TS 103 759-style checks).
// A station is forgotten after expiry_ms without an accepted CAM (pseudonym changes simply make
// a new station; the old one expires). Never throws from Receive().
//
//   CamReceiver rx(CamReceiverConfig{}, site_origin);
//   CamReceiver::Result r = rx.Receive(buf, n, now_utc_us);
//   if (r.report) engine.AddVehicle(*r.report); else log(CamRejectReasonName(r.reason));
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <opencv2/core/types.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/geo.h"

namespace p2cws::v2x {

enum class CamRejectReason {
  kNone = 0,
  kOversized,                // datagram above max_datagram_bytes
  kGnTruncated,              // GeoNetworking / BTP header or payload length inconsistent (short)
  kGnTrailing,               // bytes after the GN payload length
  kGnWrongVersion,           // GN basic header version != 1
  kGnSecured,                // secured GN packet (signatures not verified: refused)
  kGnUnsupported,            // not SHB + BTP-B, or not an Ethernet GeoNetworking frame
  kNotCamPort,               // BTP-B destination port != 2001 (a DENM, CPM, ... from elsewhere)
  kWrongMessageId,           // ItsPduHeader messageID != 2
  kWrongVersion,             // ItsPduHeader protocolVersion != 2 (e.g. a V1.3 CAM)
  kTruncated,                // UPER: input ended inside a field
  kConstraint,               // UPER: a value outside its constraint
  kTrailing,                 // UPER: bytes after the CAM or non-zero padding
  kUnsupportedEncoding,      // UPER: fragmented lengths, unknown high-frequency alternative, ...
  kNotVehicle,               // a CAM with the RSU high-frequency container
  kFuture,                   // generation time more than max_future_ms ahead of now
  kStale,                    // generation time more than max_age_ms before now
  kPositionUnavailable,      // latitude / longitude "unavailable"
  kTooFar,                   // farther than max_distance_m from the RSU
  kImplausibleSpeed,         // speed above max_speed_mps
  kImplausibleAcceleration,  // reported or implied acceleration above max_acceleration_mps2
  kImplausibleJump,          // moved farther than its speed allows since its last CAM
  kOutOfOrder,               // not newer than the station's last accepted CAM (duplicate, replay)
  kRateLimited,              // more CAMs than the per-station token bucket allows
  kTooManyStations,          // station table full (max_stations)
  kReceiverClock,            // the receiver's own `now` is not a valid ITS time (before 2004)
  kCount
};
const char* CamRejectReasonName(CamRejectReason r);

enum class Framing { kGeoNetworking, kEthernet };

struct CamReceiverConfig {
  Framing framing = Framing::kGeoNetworking;
  size_t max_datagram_bytes = 1400;  // GN MTU of ITS-G5 is 1398 octets + margin
  int64_t max_future_ms = 40;        // V2X.md: receivers drop > ~40 ms in the future
  int64_t max_age_ms = 2000;         //   ... and > ~2 s in the past
  double max_speed_mps = 70.0;       // 252 km/h
  double max_acceleration_mps2 = 10.0;
  double max_distance_m = 1000.0;     // from the RSU: far outside ITS-G5 urban range
  double position_tolerance_m = 5.0;  // GNSS error allowed in the jump check
  double speed_tolerance_mps = 1.0;   // speed noise allowed in the speed-change check
  double rate_limit_hz = 12.0;        // CAMs are generated at <= 10 Hz (EN 302 637-2)
  double rate_limit_burst = 3.0;      // token bucket depth
  int64_t expiry_ms = 1500;           // forget a station after this much silence
  size_t max_stations = 256;
  cv::Point2d rsu_position_m{0, 0};  // the RSU in site metres (distance check)
  // A CAM carries the low-frequency container (exteriorLights) at most every 500 ms (EN 302
  // 637-2, 6.1.3): a CAM without one reports the station's last exteriorLights generated at most
  // this long before it.
  int64_t exterior_lights_hold_ms = 1000;
};

struct VehicleReport {
  uint32_t station_id = 0;
  int station_type = 0;     // DE StationType (5 passenger car, 6 bus, ...)
  int64_t t_us = 0;         // UTC of generation (TimestampIts resolved from generationDeltaTime)
  int64_t received_us = 0;  // UTC of reception
  cv::Point2d position_m;   // site metres, x east, y north
  core::GeoPosition geo;    // WGS84 (alt 0 when unavailable)
  double speed_mps = 0;     // NaN when unavailable
  double heading_compass_deg = 0;  // compass degrees [0, 360); NaN when unavailable
  cv::Point2d velocity_mps;        // from speed and heading (NaN components when either is missing)
  double length_m = 0;             // NaN when unavailable
  double width_m = 0;              // NaN when unavailable
  double longitudinal_acceleration_mps2 = 0;  // NaN when unavailable
  double position_confidence_m = 0;  // semi-major axis of the 95 % ellipse; NaN unavailable
  // ExteriorLights (cam.h's bits) of this CAM's low-frequency container or, when it has none, of
  // the station's last one generated at most exterior_lights_hold_ms before; nullopt otherwise.
  std::optional<uint8_t> exterior_lights;
};

struct CamReceiverStats {
  int64_t received = 0;
  int64_t accepted = 0;
  int64_t expired = 0;
  std::array<int64_t, static_cast<size_t>(CamRejectReason::kCount)> rejected{};
  int64_t rejected_total() const;
};

class CamReceiver {
 public:
  struct Result {
    std::optional<VehicleReport> report;
    CamRejectReason reason = CamRejectReason::kNone;
    std::string detail;  // the decoder's message for a reject
  };

  // `site_origin`: WGS84 position of the site's metre origin. Throws core::Error for an invalid
  // origin or a non-positive limit.
  CamReceiver(const CamReceiverConfig& config, const core::GeoPosition& site_origin);

  Result Receive(const uint8_t* datagram, size_t size, int64_t now_utc_us);
  // Removes stations silent for more than expiry_ms; returns their ids.
  std::vector<uint32_t> Expire(int64_t now_utc_us);
  // The latest accepted report of every station not yet expired.
  std::vector<VehicleReport> Active() const;

  const CamReceiverStats& stats() const { return stats_; }

 private:
  struct Station {
    VehicleReport last;
    int64_t last_its_ms = 0;
    int64_t last_accepted_us = 0;
    double tokens = 0;
    int64_t tokens_us = 0;
    std::optional<uint8_t> lights;  // the last low-frequency container's exteriorLights
    int64_t lights_its_ms = 0;      // ... and its generation time (TimestampIts)
  };
  // The station's exteriorLights kept (v has its own) or lent to a CAM without them.
  VehicleReport WithLights(Station* s, VehicleReport v, int64_t gen_its) const;
  Result Reject(CamRejectReason r, std::string detail);
  Result Process(const uint8_t* datagram, size_t size, int64_t now_utc_us);
  // Check 8 for a report that passed checks 1-7 (generated at gen_its, TimestampIts ms).
  Result CheckStation(const VehicleReport& v, int64_t gen_its, int64_t now_utc_us);
  // A station not tracked (or just expired): room in the table, then its first report.
  Result AddStation(const VehicleReport& v, int64_t gen_its, int64_t now_utc_us);
  // A tracked station: order, rate limit and motion against its last accepted CAM.
  Result UpdateStation(Station* s, const VehicleReport& v, int64_t gen_its, int64_t now_utc_us);
  Result Accept(const VehicleReport& v);

  CamReceiverConfig config_;
  core::LocalTangentPlane site_;
  std::map<uint32_t, Station> stations_;
  CamReceiverStats stats_;
};

}  // namespace p2cws::v2x
