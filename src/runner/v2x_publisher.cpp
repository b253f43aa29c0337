#include "runner/v2x_publisher.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "core/error.h"
#include "core/geometry2d.h"
#include "core/system.h"
#include "v2x/security/secured.h"
#include "v2x/transmitter.h"
#include "warn/scenario_bench.h"

namespace p2cws::runner {

namespace {
v2x::HazardLevel ToHazard(core::Level l) {
  switch (l) {
    case core::Level::kImminent:
      return v2x::HazardLevel::kImminent;
    case core::Level::kWarning:
      return v2x::HazardLevel::kWarning;
    default:
      return v2x::HazardLevel::kAdvisory;
  }
}
v2x::ClockStatus Clock(const V2xOutOptions& o) {
  return o.clock_synchronised ? v2x::ClockStatus::kSynchronised : v2x::ClockStatus::kUnsynchronised;
}
double CompassDeg(const cv::Point2d& v) {
  if (v.x == 0 && v.y == 0) return v2x::kUnavailable;
  double h = std::atan2(v.x, v.y) * 180.0 / 3.14159265358979323846;
  return h < 0 ? h + 360 : h;
}
}  // namespace

V2xPublisher::V2xPublisher(const V2xOutOptions& o) : options_(o), unix_offset_us_(o.utc_start_us) {
  if (o.pcap.empty() && o.udp_host.empty())
    throw core::Error("v2x: give a pcap file or a UDP host");
  if (!core::ValidGeoPosition(o.origin))
    throw core::Error("v2x: the site origin is not a valid WGS84 position");
  v2x::V2xConfig c;
  c.station_id = o.station_id;
  c.reference.site_origin = o.origin;
  if (o.security.enabled()) {
    v2x::sec::SecurityFiles f{o.security.certificate, o.security.key, o.security.trust};
    auto cred = std::make_shared<const v2x::sec::Credentials>(
        v2x::sec::Credentials::Load(f, core::UnixMicros()));
    v2x::sec::SignerConfig sc;
    sc.elevation_m = o.origin.alt_m;
    signer_ = std::make_shared<v2x::sec::Its1609Signer>(cred, sc);
    c.signer = signer_;
  }
  tx_ = std::make_unique<v2x::V2xTransmitter>(c);
  out_ = std::make_unique<v2x::V2xOutput>(o.udp_host, o.udp_port, o.pcap, c.gn);
}

V2xPublisher::~V2xPublisher() = default;

V2xSecurityOptions SecurityFromDir(const std::string& dir) {
  const v2x::sec::SecurityFiles f = v2x::sec::SecurityFilesInDir(dir);
  V2xSecurityOptions o;
  o.certificate = f.certificate;
  o.key = f.key;
  o.trust = f.trust;
  return o;
}

void V2xPublisher::Tick(int64_t t_us, const std::vector<core::WarningEvent>& events,
                        const std::vector<core::PedestrianResult>& pedestrians,
                        const std::vector<core::GroundVehicle>& vehicles, uint64_t offset) {
  const int64_t utc = unix_offset_us_ + t_us;
  std::vector<v2x::HazardEvent> hz;
  for (const auto& e : events) {
    v2x::HazardEvent h;
    h.conflict_id = e.conflict_id + offset;
    if (e.kind == core::EventKind::kCancel)
      open_conflicts_.erase(h.conflict_id);
    else
      open_conflicts_.insert(h.conflict_id);
    h.kind = e.kind == core::EventKind::kNew      ? v2x::HazardEvent::Kind::kNew
             : e.kind == core::EventKind::kUpdate ? v2x::HazardEvent::Kind::kUpdate
                                                  : v2x::HazardEvent::Kind::kCancel;
    h.t_us = unix_offset_us_ + e.t_us;
    h.position_m = e.conflict_point_m;
    h.time_to_conflict_s = e.time_to_conflict_s;
    h.level = ToHazard(e.level);
    if (e.p_cross) h.confidence = *e.p_cross;
    h.pedestrian_speed_mps = core::Hypot(e.pedestrian_velocity_mps.x, e.pedestrian_velocity_mps.y);
    h.pedestrian_heading_deg = CompassDeg(e.pedestrian_velocity_mps);
    hz.push_back(h);
  }
  std::vector<v2x::PerceivedObject> objs;
  for (const auto& p : pedestrians) {
    // An unconfirmed track is not announced as a perceived object until it is confirmed.
    if (!p.ground_m || p.tentative) continue;
    v2x::PerceivedObject o;
    o.id = static_cast<uint64_t>(p.track_id);
    o.object_class = v2x::PerceivedObject::Class::kPedestrian;
    o.t_us = utc;
    o.position_m = *p.ground_m;
    o.velocity_mps = p.velocity_mps;
    objs.push_back(o);
  }
  for (const auto& v : vehicles) {
    if (v.from_obu) continue;  // a vehicle's own report, not something the camera perceives
    v2x::PerceivedObject o;
    o.id = static_cast<uint64_t>(v.id);
    o.object_class = v2x::PerceivedObject::Class::kVehicle;
    o.t_us = unix_offset_us_ + v.t_us;
    o.position_m = v.position_m;
    objs.push_back(o);
  }
  const auto& request = options_.security.certificate_request;
  if (signer_ && request && request->exchange(false)) signer_->RequestCertificate();
  out_->Deliver(tx_->Tick(utc, Clock(options_), hz, objs));
}

int V2xPublisher::TerminateActive(int64_t t_us) {
  const int64_t utc = unix_offset_us_ + t_us;
  std::vector<v2x::HazardEvent> hz;
  for (const uint64_t id : open_conflicts_) {
    v2x::HazardEvent h;
    h.conflict_id = id;
    h.kind = v2x::HazardEvent::Kind::kCancel;
    h.t_us = utc;
    hz.push_back(h);
  }
  open_conflicts_.clear();
  if (hz.empty()) return 0;
  // Conflicts never broadcast (advisories) or already expired are not terminated: count what
  // the DENM service actually terminated.
  const int64_t before = tx_->denm().stats().terminations;
  out_->Deliver(tx_->Tick(utc, Clock(options_), hz, {}));
  const int64_t n = tx_->denm().stats().terminations - before;
  terminated_at_shutdown_ += n;
  return static_cast<int>(n);
}

nlohmann::json V2xPublisher::Stats() const {
  const auto& s = tx_->stats();
  return {{"denm_sent", s.denm_sent},
          {"cpm_sent", s.cpm_sent},
          {"suppressed_unsynchronised", s.suppressed_unsynchronised},
          {"encode_failures", s.encode_failures},
          {"udp_failures", out_->udp_failures()},
          {"terminated_at_shutdown", terminated_at_shutdown_},
          {"pcap", options_.pcap},
          {"security", signer_ ? signer_->Describe() : std::string("unsigned")},
          {"signed", signer_ ? signer_->stats().signed_messages : 0},
          {"signed_with_certificate", signer_ ? signer_->stats().with_certificate : 0},
          {"sign_failures", s.sign_failures}};
}

nlohmann::json ScenariosToV2x(const std::string& dir, const V2xOutOptions& options) {
  namespace fs = std::filesystem;
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ".yaml") files.push_back(e.path().string());
  if (ec) throw core::Error("scenarios: cannot read the folder '" + dir + "': " + ec.message());
  std::sort(files.begin(), files.end());
  V2xOutOptions o = options;
  if (o.security.enabled()) o.utc_start_us = core::UnixMicros();
  V2xPublisher pub(o);
  int64_t offset_us = 0;
  uint64_t id_offset = 0;
  nlohmann::json played = nlohmann::json::array(), skipped = nlohmann::json::array();
  for (const auto& f : files) {
    warn::Scenario sc;
    try {
      sc = warn::LoadScenario(f);
    } catch (const core::Error& e) {
      skipped.push_back({{"file", fs::path(f).filename().string()}, {"error", e.what()}});
      continue;
    }
    int64_t last_us = 0;
    warn::RunScenario(
        sc, {}, [&](const warn::TickInput& tick, const std::vector<core::WarningEvent>& events) {
          std::vector<core::PedestrianResult> peds;
          for (const auto& p : tick.pedestrians) {
            core::PedestrianResult r;
            r.track_id = static_cast<int>(p.id);
            r.t_us = p.t_us + offset_us;
            r.ground_m = p.position_m;
            peds.push_back(r);
          }
          std::vector<core::GroundVehicle> vehicles;
          for (const auto& v : tick.vehicles) {
            core::GroundVehicle g;
            g.id = v.id;
            g.t_us = v.t_us + offset_us;
            g.position_m = v.position_m;
            vehicles.push_back(g);
          }
          std::vector<core::WarningEvent> shifted = events;
          for (auto& e : shifted) {
            e.t_us += offset_us;
            e.conflict_t_us += offset_us;
          }
          pub.Tick(tick.t_us + offset_us, shifted, peds, vehicles, id_offset);
          last_us = tick.t_us;
        });
    played.push_back({{"file", fs::path(f).filename().string()}, {"start_s", offset_us * 1e-6}});
    offset_us += last_us + 10000000;
    id_offset += 1000000;
  }
  nlohmann::json j = pub.Stats();
  j["scenarios"] = played;
  j["skipped"] = skipped;
  return j;
}

}  // namespace p2cws::runner
