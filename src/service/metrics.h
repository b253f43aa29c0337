// /metrics: the Prometheus exposition text of everything the service counts (docs/SERVICE.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "io/vehicle_report.h"
#include "io/video_source.h"
#include "pipeline/pipeline.h"
#include "runner/runtime.h"
#include "service/mqtt.h"

namespace p2cws::v2x {
struct CamReceiverStats;
namespace sec {
struct SecurityStats;
}
}  // namespace p2cws::v2x

namespace p2cws::service {

// Frames, FPS, latency, camera state and events, MQTT, warnings, vehicle reports, memory.
std::string MetricsText(const runner::RuntimeStats& rt, const io::VideoSourceStats& src,
                        const MqttStats* mqtt, BrokerState broker,
                        const io::VehicleReportStats& reports, size_t vehicles,
                        int64_t warnings_emitted);

// The CAM input's counters (docs/V2X.md): datagrams received / accepted / expired, rejections
// by reason, vehicle reports the validator accepted from CAMs.
std::string CamMetricsText(const v2x::CamReceiverStats& s, int64_t reports_accepted);
// Received V2X packets through the IEEE 1609.2 verifier: verified / unsigned let through, and
// each reject reason (p2cws_v2x_security_rejected_total{reason=...}). `family`: the metric
// names' stem (the CAM input's is the default; MAPEM / SPATEM use p2cws_mapem_spatem_security).
std::string SecurityMetricsText(const v2x::sec::SecurityStats& s,
                                const std::string& family = "p2cws_v2x_security");

// The pipeline's counters (stage times, failures, skipped pedestrians).
std::string PipelineMetricsText(const pipeline::PipelineStats& p);

}  // namespace p2cws::service
