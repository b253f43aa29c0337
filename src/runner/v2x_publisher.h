// The RSU's V2X output (docs/V2X.md): the warning engine's events as
// DENMs (collision risk with a pedestrian, one actionID per conflict, repeated every 100 ms,
// a termination when it clears) and the camera's pedestrians and vehicles as CPMs (10 Hz while
// pedestrians are present), encoded and framed by src/v2x, written to a pcap file (tshark
// dissects it) and/or sent as UDP datagrams to the RSU's forwarder.
//
// Time: every input time is on the source clock (t_us); message time = t_us + the offset from
// the source clock to UNIX time, utc_start_us until SetSourceToUnix() says otherwise (the
// runner's V2X sink sets each frame's unix_us - t_us; the scenario bench keeps the start).
// Position: site metres (ENU) with the origin at `origin` (the site's reference_position).
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/geo.h"
#include "core/types.h"

namespace p2cws::v2x {
class V2xTransmitter;
class V2xOutput;
namespace sec {
class Its1609Signer;
}
}  // namespace p2cws::v2x

namespace p2cws::runner {

// Signing (IEEE 1609.2 / TS 103 097, docs/V2X.md "Security"): the authorization ticket, its
// private key and the trust list (root and AA certificates). All empty: unsigned.
struct V2xSecurityOptions {
  std::string certificate;
  std::string key;
  std::vector<std::string> trust;
  // Set from any thread (serve's CAM thread, when a station not heard before appears): the next
  // CPM carries the full certificate instead of its digest, so the newcomer can verify it.
  std::shared_ptr<std::atomic<bool>> certificate_request;
  bool enabled() const { return !certificate.empty() || !key.empty() || !trust.empty(); }
};
// `--security DIR` / `v2x.security.dir`: DIR/at.cert, DIR/at.key, trust DIR/root.cert, aa.cert.
V2xSecurityOptions SecurityFromDir(const std::string& dir);

struct V2xOutOptions {
  std::string pcap;      // write the datagrams here ("" = no pcap)
  std::string udp_host;  // and/or send them ("" = no UDP)
  uint16_t udp_port = 0;
  uint32_t station_id = 1;   // the RSU's ITS station id
  core::GeoPosition origin;  // WGS84 of the site's metre origin
  // UNIX time of t_us = 0 until SetSourceToUnix(). Default 2026-01-01T00:00:00Z: offline runs
  // get realistic, reproducible message times.
  int64_t utc_start_us = 1767225600000000;
  // The clock is disciplined (GNSS / PTP): offline runs and tests say so; a live service only
  // when its config does. Unsynchronised, nothing is sent (counted).
  bool clock_synchronised = true;
  // Sign every message with security.key; the credentials are checked when the publisher is
  // made (core::Error naming the file: not COER, key mismatch, expired, issuer not trusted,
  // key readable by others).
  V2xSecurityOptions security;
};

class V2xPublisher {
 public:
  explicit V2xPublisher(const V2xOutOptions& options);  // throws core::Error
  ~V2xPublisher();
  // UNIX time minus source time, microseconds, for the next Tick() / TerminateActive().
  void SetSourceToUnix(int64_t unix_minus_source_us) { unix_offset_us_ = unix_minus_source_us; }
  // One tick at t_us: the events of this tick, the pedestrians (ground_m set) and vehicles the
  // camera perceives now (OBU-reported vehicles are not perceived objects and are skipped).
  // `conflict_offset` keeps conflict ids unique when several engines feed one publisher.
  void Tick(int64_t t_us, const std::vector<core::WarningEvent>& events,
            const std::vector<core::PedestrianResult>& pedestrians,
            const std::vector<core::GroundVehicle>& vehicles, uint64_t conflict_offset = 0);
  // Shutdown: a termination DENM (at t_us) for every conflict that was broadcast and not yet
  // cancelled, so receivers drop the warning now instead of at the end of its validity. Returns
  // how many were terminated (also in Stats() as `terminated_at_shutdown`).
  int TerminateActive(int64_t t_us);
  nlohmann::json Stats() const;

 private:
  V2xOutOptions options_;
  int64_t unix_offset_us_ = 0;
  std::set<uint64_t> open_conflicts_;  // conflict ids (with offset) seen and not cancelled
  int64_t terminated_at_shutdown_ = 0;
  std::shared_ptr<v2x::sec::Its1609Signer> signer_;  // null: unsigned
  std::unique_ptr<v2x::V2xTransmitter> tx_;
  std::unique_ptr<v2x::V2xOutput> out_;
};

// `p2cws scenarios --pcap`: plays every scenario of `dir` (warn/scenario_bench.h) one after the
// other (scenario k starts 10 s after scenario k-1 ended, conflict ids kept apart) through the
// engine and the publisher; the scenario's pedestrians and vehicles are the perceived objects.
// Signed (options.security), the messages are stamped from now instead of utc_start_us, so
// they fall inside the validity of the certificate checked at start.
nlohmann::json ScenariosToV2x(const std::string& dir, const V2xOutOptions& options);

}  // namespace p2cws::runner
