// CAMs in (docs/V2X.md): a thread receiving UDP GeoNetworking/BTP datagrams, decoding and
// validating each CAM (v2x/cam_receiver.h) and submitting the vehicle it describes to the same
// validator as the MQTT reports, on UNIX time (CAMs are GNSS-timed). Bad datagrams are counted.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <unordered_set>

#include "core/geo.h"
#include "io/vehicle_report.h"
#include "v2x/cam_receiver.h"

namespace p2cws::v2x {
class UdpReceiver;
namespace sec {
class SecuredReceiver;
struct SecurityStats;
}  // namespace sec
}  // namespace p2cws::v2x

namespace p2cws::service {

// The validator's report of an accepted CAM: id "its-<station id>", generation time (UNIX
// seconds), position, speed and heading (0 when unavailable), size when both are known, and the
// turn indicator of its exteriorLights (v2x::IndicatorFromExteriorLights; the receiver holds a
// station's last low-frequency container for exterior_lights_hold_ms).
io::VehicleReport VehicleReportFromCam(const v2x::VehicleReport& v);

class CamInput {
 public:
  // Binds `bind:port` (core::Error when it cannot); `reports` must outlive this object.
  // `on_new_station` (optional, called on the CAM thread): a CAM of a station not tracked
  // before (or expired since) was accepted (the signer then sends its certificate with the
  // next CPM).
  // `security` (optional): every datagram is verified first (IEEE 1609.2, v2x/security/
  // secured.h); what it refuses is counted by reason and never reaches the CAM decoder.
  CamInput(const std::string& bind, int port, const core::GeoPosition& origin,
           io::VehicleReportValidator* reports,
           std::unique_ptr<v2x::sec::SecuredReceiver> security = nullptr,
           std::function<void()> on_new_station = {});
  ~CamInput();  // stops and joins the thread
  CamInput(const CamInput&) = delete;
  CamInput& operator=(const CamInput&) = delete;
  void Stop();
  // cam_received, cam_accepted, cam_rejected, cam_reports_accepted.
  nlohmann::json Stats() const;
  // The counters so far, from any thread (a copy the receiving thread refreshes per datagram):
  // Prometheus text (service/metrics.h CamMetricsText).
  std::string MetricsText() const;

 private:
  void Loop();
  std::unique_ptr<v2x::UdpReceiver> socket_;
  std::unique_ptr<v2x::CamReceiver> receiver_;
  io::VehicleReportValidator* reports_;
  std::unique_ptr<v2x::sec::SecuredReceiver> security_;
  std::unique_ptr<v2x::sec::SecurityStats> security_live_;  // guarded by live_mu_
  std::function<void()> on_new_station_;
  std::unordered_set<uint32_t> known_stations_;  // CAM thread only; rebuilt from Active()
  int64_t known_pruned_us_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<int64_t> submitted_{0};
  mutable std::mutex live_mu_;
  v2x::CamReceiverStats live_;  // guarded by live_mu_
  std::thread thread_;
};

}  // namespace p2cws::service
