#include "v2x/cam_receiver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "core/error.h"
#include "v2x/cam.h"
#include "v2x/geonet.h"
#include "v2x/its_time.h"

namespace p2cws::v2x {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kWireDegPerUnit = 1e-7;  // Latitude / Longitude: 0.1 micro-degree

CamRejectReason FromGn(GnFailure f) {
  switch (f) {
    case GnFailure::kTruncated:
      return CamRejectReason::kGnTruncated;
    case GnFailure::kTrailing:
      return CamRejectReason::kGnTrailing;
    case GnFailure::kWrongVersion:
      return CamRejectReason::kGnWrongVersion;
    case GnFailure::kSecured:
      return CamRejectReason::kGnSecured;
    case GnFailure::kUnsupported:
    case GnFailure::kNotGeoNetworking:
      return CamRejectReason::kGnUnsupported;
  }
  return CamRejectReason::kGnUnsupported;
}

CamRejectReason FromUper(UperFailure f) {
  switch (f) {
    case UperFailure::kTruncated:
      return CamRejectReason::kTruncated;
    case UperFailure::kConstraint:
      return CamRejectReason::kConstraint;
    case UperFailure::kTrailing:
      return CamRejectReason::kTrailing;
    case UperFailure::kUnsupported:
      return CamRejectReason::kUnsupportedEncoding;
  }
  return CamRejectReason::kConstraint;
}

// A stateless check's verdict: the reason and message Receive reports (and counts).
struct Rejection {
  CamRejectReason reason;
  std::string detail;
};

// Checks 1-2: size cap, GeoNetworking / BTP framing (throws GnError), the CAM port.
std::optional<Rejection> CheckFraming(const CamReceiverConfig& config, const uint8_t* datagram,
                                      size_t size, GnBtpPacket* pkt) {
  if (size > config.max_datagram_bytes) {
    return Rejection{CamRejectReason::kOversized, std::to_string(size) + " bytes > " +
                                                      std::to_string(config.max_datagram_bytes)};
  }
  *pkt = config.framing == Framing::kEthernet ? ParseEthernetGnBtp(datagram, size)
                                              : ParseGnBtp(datagram, size);
  if (pkt->destination_port != kBtpPortCam) {
    return Rejection{CamRejectReason::kNotCamPort,
                     "BTP-B port " + std::to_string(pkt->destination_port)};
  }
  return std::nullopt;
}

// Check 3: the ItsPduHeader of a CAM of the version decoded here.
std::optional<Rejection> CheckItsPduHeader(const GnBtpPacket& pkt) {
  BitReader header(pkt.payload, pkt.payload_size);
  const ItsPduHeader h = DecodeItsPduHeader(header);
  if (h.message_id != kMessageIdCam) {
    return Rejection{CamRejectReason::kWrongMessageId,
                     "messageID " + std::to_string(h.message_id) + " on the CAM port"};
  }
  if (h.protocol_version != 2) {
    return Rejection{CamRejectReason::kWrongVersion,
                     "CAM protocolVersion " + std::to_string(h.protocol_version) +
                         " (only 2, EN 302 637-2 V1.4.1, is decoded)"};
  }
  return std::nullopt;
}

// Check 6: freshness against our clock; the generation time (TimestampIts, ms) in *gen_its.
std::optional<Rejection> CheckFreshness(const CamReceiverConfig& config, const Cam& cam,
                                        int64_t now_utc_us, int64_t* gen_its) {
  int64_t now_its = 0;
  try {
    now_its = TimestampItsFromUtcUs(now_utc_us);
  } catch (const core::Error& e) {
    return Rejection{CamRejectReason::kReceiverClock, e.what()};
  }
  *gen_its = ResolveGenerationDeltaTime(cam.generation_delta_time, now_its);
  if (*gen_its - now_its > config.max_future_ms) {
    return Rejection{CamRejectReason::kFuture,
                     std::to_string(*gen_its - now_its) + " ms ahead of the receiver clock"};
  }
  if (now_its - *gen_its > config.max_age_ms) {
    return Rejection{CamRejectReason::kStale, std::to_string(now_its - *gen_its) + " ms old"};
  }
  return std::nullopt;
}

// Check 7, static plausibility, while the report is filled in from the CAM (which has a vehicle
// high-frequency container).
std::optional<Rejection> MakeReport(const CamReceiverConfig& config,
                                    const core::LocalTangentPlane& site, const Cam& cam,
                                    int64_t gen_its, int64_t now_utc_us, VehicleReport* out) {
  const BasicVehicleContainerHighFrequency& hf = *cam.vehicle_hf;
  const ReferencePosition& rp = cam.reference_position;
  if (rp.latitude == kLatitudeUnavailable || rp.longitude == kLongitudeUnavailable) {
    return Rejection{CamRejectReason::kPositionUnavailable, "latitude/longitude unavailable"};
  }
  VehicleReport& v = *out;
  v.station_id = cam.header.station_id;
  v.station_type = cam.station_type;
  v.t_us = UtcUsFromTimestampIts(gen_its);
  v.received_us = now_utc_us;
  v.geo.lat_deg = rp.latitude * kWireDegPerUnit;
  v.geo.lon_deg = rp.longitude * kWireDegPerUnit;
  v.geo.alt_m = rp.altitude == kAltitudeUnavailable ? 0.0 : rp.altitude / 100.0;
  v.position_m = site.ToLocalM(v.geo);
  const double dist = cv::norm(v.position_m - config.rsu_position_m);
  if (!(dist <= config.max_distance_m)) {
    return Rejection{CamRejectReason::kTooFar, std::to_string(dist) + " m from the RSU"};
  }
  v.speed_mps = hf.speed.value == kSpeedValueUnavailable ? kNaN : hf.speed.value / 100.0;
  v.heading_compass_deg =
      hf.heading.value == kHeadingValueUnavailable ? kNaN : hf.heading.value / 10.0;
  if (v.heading_compass_deg >= 360.0) v.heading_compass_deg = 0.0;  // 3600 is north again
  if (std::isfinite(v.speed_mps) && v.speed_mps > config.max_speed_mps) {
    return Rejection{CamRejectReason::kImplausibleSpeed, std::to_string(v.speed_mps) + " m/s"};
  }
  const Acceleration& acc = hf.longitudinal_acceleration;
  v.longitudinal_acceleration_mps2 =
      acc.value == kAccelerationUnavailable ? kNaN : acc.value / 10.0;
  if (std::isfinite(v.longitudinal_acceleration_mps2) &&
      std::abs(v.longitudinal_acceleration_mps2) > config.max_acceleration_mps2) {
    return Rejection{CamRejectReason::kImplausibleAcceleration,
                     std::to_string(v.longitudinal_acceleration_mps2) + " m/s2 reported"};
  }
  if (std::isfinite(v.speed_mps) && std::isfinite(v.heading_compass_deg)) {
    v.velocity_mps = core::DirectionFromHeadingDeg(v.heading_compass_deg) * v.speed_mps;
  } else {
    v.velocity_mps = {kNaN, kNaN};
  }
  v.length_m = hf.vehicle_length.value >= 1022 ? kNaN : hf.vehicle_length.value / 10.0;
  v.width_m = hf.vehicle_width >= 61 ? kNaN : hf.vehicle_width / 10.0;
  v.position_confidence_m =
      rp.semi_major_confidence >= 4094 ? kNaN : rp.semi_major_confidence / 100.0;
  if (cam.low_frequency) v.exterior_lights = cam.low_frequency->exterior_lights;
  return std::nullopt;
}

// Check 8, dynamic plausibility against the station's last accepted CAM (`last`, generated at
// last_its_ms): position jump and speed change consistent with the elapsed time.
std::optional<Rejection> CheckMotion(const CamReceiverConfig& config, const VehicleReport& last,
                                     int64_t last_its_ms, const VehicleReport& v, int64_t gen_its) {
  const double dt = (gen_its - last_its_ms) / 1000.0;
  const double v_prev = std::isfinite(last.speed_mps) ? last.speed_mps : config.max_speed_mps;
  const double v_now = std::isfinite(v.speed_mps) ? v.speed_mps : config.max_speed_mps;
  const double moved = cv::norm(v.position_m - last.position_m);
  const double allowed = std::max(v_prev, v_now) * dt +
                         0.5 * config.max_acceleration_mps2 * dt * dt + config.position_tolerance_m;
  if (moved > allowed) {
    return Rejection{CamRejectReason::kImplausibleJump, std::to_string(moved) + " m in " +
                                                            std::to_string(dt) + " s (allowed " +
                                                            std::to_string(allowed) + " m)"};
  }
  if (std::isfinite(v.speed_mps) && std::isfinite(last.speed_mps)) {
    const double dv = std::abs(v.speed_mps - last.speed_mps);
    if (dv > config.max_acceleration_mps2 * dt + config.speed_tolerance_mps) {
      return Rejection{CamRejectReason::kImplausibleAcceleration,
                       std::to_string(dv) + " m/s speed change in " + std::to_string(dt) + " s"};
    }
  }
  return std::nullopt;
}

}  // namespace

const char* CamRejectReasonName(CamRejectReason r) {
  switch (r) {
    case CamRejectReason::kNone:
      return "none";
    case CamRejectReason::kOversized:
      return "oversized";
    case CamRejectReason::kGnTruncated:
      return "gn_truncated";
    case CamRejectReason::kGnTrailing:
      return "gn_trailing";
    case CamRejectReason::kGnWrongVersion:
      return "gn_wrong_version";
    case CamRejectReason::kGnSecured:
      return "gn_secured";
    case CamRejectReason::kGnUnsupported:
      return "gn_unsupported";
    case CamRejectReason::kNotCamPort:
      return "not_cam_port";
    case CamRejectReason::kWrongMessageId:
      return "wrong_message_id";
    case CamRejectReason::kWrongVersion:
      return "wrong_version";
    case CamRejectReason::kTruncated:
      return "truncated";
    case CamRejectReason::kConstraint:
      return "constraint";
    case CamRejectReason::kTrailing:
      return "trailing";
    case CamRejectReason::kUnsupportedEncoding:
      return "unsupported_encoding";
    case CamRejectReason::kNotVehicle:
      return "not_vehicle";
    case CamRejectReason::kFuture:
      return "future";
    case CamRejectReason::kStale:
      return "stale";
    case CamRejectReason::kPositionUnavailable:
      return "position_unavailable";
    case CamRejectReason::kTooFar:
      return "too_far";
    case CamRejectReason::kImplausibleSpeed:
      return "implausible_speed";
    case CamRejectReason::kImplausibleAcceleration:
      return "implausible_acceleration";
    case CamRejectReason::kImplausibleJump:
      return "implausible_jump";
    case CamRejectReason::kOutOfOrder:
      return "out_of_order";
    case CamRejectReason::kRateLimited:
      return "rate_limited";
    case CamRejectReason::kTooManyStations:
      return "too_many_stations";
    case CamRejectReason::kReceiverClock:
      return "receiver_clock";
    case CamRejectReason::kCount:
      break;
  }
  return "unknown";
}

int64_t CamReceiverStats::rejected_total() const {
  int64_t n = 0;
  for (int64_t v : rejected) n += v;
  return n;
}

CamReceiver::CamReceiver(const CamReceiverConfig& config, const core::GeoPosition& site_origin)
    : config_(config), site_(site_origin) {
  if (!core::ValidGeoPosition(site_origin)) {
    throw core::Error("v2x: site origin latitude/longitude invalid");
  }
  auto positive = [](double v, const char* key) {
    if (!(v > 0)) throw core::Error(std::string("v2x.cam_receiver.") + key + " must be > 0");
  };
  positive(static_cast<double>(config.max_datagram_bytes), "max_datagram_bytes");
  positive(static_cast<double>(config.max_age_ms), "max_age_ms");
  positive(config.max_speed_mps, "max_speed_mps");
  positive(config.max_acceleration_mps2, "max_acceleration_mps2");
  positive(config.max_distance_m, "max_distance_m");
  positive(config.rate_limit_hz, "rate_limit_hz");
  positive(config.rate_limit_burst, "rate_limit_burst");
  positive(static_cast<double>(config.expiry_ms), "expiry_ms");
  positive(static_cast<double>(config.max_stations), "max_stations");
  if (config.max_future_ms < 0) throw core::Error("v2x.cam_receiver.max_future_ms must be >= 0");
  if (config.exterior_lights_hold_ms < 0) {
    throw core::Error("v2x.cam_receiver.exterior_lights_hold_ms must be >= 0");
  }
}

CamReceiver::Result CamReceiver::Reject(CamRejectReason r, std::string detail) {
  ++stats_.rejected[static_cast<size_t>(r)];
  Result res;
  res.reason = r;
  res.detail = std::move(detail);
  return res;
}

CamReceiver::Result CamReceiver::Receive(const uint8_t* datagram, size_t size, int64_t now_utc_us) {
  ++stats_.received;
  try {
    return Process(datagram, size, now_utc_us);
  } catch (const GnError& e) {
    return Reject(FromGn(e.failure()), e.what());
  } catch (const UperError& e) {
    return Reject(FromUper(e.failure()), e.what());
  } catch (const std::exception& e) {
    // Anything else (an invalid `now`, allocation failure) is still one dropped message.
    return Reject(CamRejectReason::kConstraint, e.what());
  }
}

CamReceiver::Result CamReceiver::Process(const uint8_t* datagram, size_t size, int64_t now_utc_us) {
  GnBtpPacket pkt;
  if (auto r = CheckFraming(config_, datagram, size, &pkt))
    return Reject(r->reason, std::move(r->detail));
  if (auto r = CheckItsPduHeader(pkt)) return Reject(r->reason, std::move(r->detail));
  const Cam cam = DecodeCam(pkt.payload, pkt.payload_size);
  if (!cam.vehicle_hf) return Reject(CamRejectReason::kNotVehicle, "RSU high-frequency container");
  int64_t gen_its = 0;
  if (auto r = CheckFreshness(config_, cam, now_utc_us, &gen_its))
    return Reject(r->reason, std::move(r->detail));
  VehicleReport v;
  if (auto r = MakeReport(config_, site_, cam, gen_its, now_utc_us, &v))
    return Reject(r->reason, std::move(r->detail));
  return CheckStation(v, gen_its, now_utc_us);
}

CamReceiver::Result CamReceiver::CheckStation(const VehicleReport& v, int64_t gen_its,
                                              int64_t now_utc_us) {
  auto it = stations_.find(v.station_id);
  if (it != stations_.end() &&
      now_utc_us - it->second.last_accepted_us > config_.expiry_ms * 1000) {
    stations_.erase(it);  // silent too long: start afresh (as if Expire() had run)
    ++stats_.expired;
    it = stations_.end();
  }
  if (it == stations_.end()) return AddStation(v, gen_its, now_utc_us);
  return UpdateStation(&it->second, v, gen_its, now_utc_us);
}

CamReceiver::Result CamReceiver::AddStation(const VehicleReport& v, int64_t gen_its,
                                            int64_t now_utc_us) {
  if (stations_.size() >= config_.max_stations) {
    Expire(now_utc_us);
    if (stations_.size() >= config_.max_stations) {
      return Reject(CamRejectReason::kTooManyStations,
                    std::to_string(stations_.size()) + " stations tracked");
    }
  }
  Station s;
  s.last = WithLights(&s, v, gen_its);
  s.last_its_ms = gen_its;
  s.last_accepted_us = now_utc_us;
  s.tokens = config_.rate_limit_burst - 1.0;
  s.tokens_us = now_utc_us;
  stations_.emplace(v.station_id, s);
  return Accept(s.last);
}

CamReceiver::Result CamReceiver::UpdateStation(Station* s, const VehicleReport& v, int64_t gen_its,
                                               int64_t now_utc_us) {
  if (gen_its <= s->last_its_ms) {
    return Reject(CamRejectReason::kOutOfOrder, "generated " +
                                                    std::to_string(s->last_its_ms - gen_its) +
                                                    " ms before the last accepted CAM");
  }
  // Token bucket on arrival time.
  const double refill = (now_utc_us - s->tokens_us) * 1e-6 * config_.rate_limit_hz;
  const double tokens = std::min(config_.rate_limit_burst, s->tokens + std::max(0.0, refill));
  if (tokens < 1.0) {
    s->tokens = tokens;
    s->tokens_us = now_utc_us;
    return Reject(CamRejectReason::kRateLimited, "station " + std::to_string(v.station_id));
  }
  if (auto r = CheckMotion(config_, s->last, s->last_its_ms, v, gen_its))
    return Reject(r->reason, std::move(r->detail));
  s->tokens = tokens - 1.0;
  s->tokens_us = now_utc_us;
  s->last = WithLights(s, v, gen_its);
  s->last_its_ms = gen_its;
  s->last_accepted_us = now_utc_us;
  return Accept(s->last);
}

VehicleReport CamReceiver::WithLights(Station* s, VehicleReport v, int64_t gen_its) const {
  if (v.exterior_lights) {
    s->lights = v.exterior_lights;
    s->lights_its_ms = gen_its;
  } else if (s->lights && gen_its - s->lights_its_ms <= config_.exterior_lights_hold_ms) {
    v.exterior_lights = s->lights;
  }
  return v;
}

CamReceiver::Result CamReceiver::Accept(const VehicleReport& v) {
  ++stats_.accepted;
  Result res;
  res.report = v;
  return res;
}

std::vector<uint32_t> CamReceiver::Expire(int64_t now_utc_us) {
  std::vector<uint32_t> gone;
  for (auto it = stations_.begin(); it != stations_.end();) {
    if (now_utc_us - it->second.last_accepted_us > config_.expiry_ms * 1000) {
      gone.push_back(it->first);
      it = stations_.erase(it);
    } else {
      ++it;
    }
  }
  stats_.expired += static_cast<int64_t>(gone.size());
  return gone;
}

std::vector<VehicleReport> CamReceiver::Active() const {
  std::vector<VehicleReport> out;
  out.reserve(stations_.size());
  for (const auto& [id, s] : stations_) out.push_back(s.last);
  return out;
}

}  // namespace p2cws::v2x
