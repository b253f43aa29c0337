#include "service/metrics.h"

#include <sstream>

#include "core/system.h"
#include "v2x/cam_receiver.h"
#include "v2x/security/secured.h"

namespace p2cws::service {

using pipeline::kNumStages;
using pipeline::StageName;

std::string PipelineMetricsText(const pipeline::PipelineStats& p) {
  std::ostringstream o;
  o << "# HELP p2cws_stage_ms_total Wall time per pipeline stage, milliseconds\n"
       "# TYPE p2cws_stage_ms_total counter\n";
  for (int s = 0; s < kNumStages; ++s) {
    o << "p2cws_stage_ms_total{stage=\"" << StageName(s) << "\"} " << p.total_ms[s] << "\n";
  }
  o << "# HELP p2cws_stage_failures_total Frames / crops on which a stage threw\n"
       "# TYPE p2cws_stage_failures_total counter\n";
  for (int s = 0; s < kNumStages; ++s) {
    o << "p2cws_stage_failures_total{stage=\"" << StageName(s) << "\"} " << p.failures[s] << "\n";
  }
  o << "# HELP p2cws_pedestrians_skipped_total Pose estimates skipped (budget, rate)\n"
       "# TYPE p2cws_pedestrians_skipped_total counter\n"
    << "p2cws_pedestrians_skipped_total{why=\"budget\"} " << p.poses_skipped_budget << "\n"
    << "p2cws_pedestrians_skipped_total{why=\"rate\"} " << p.poses_skipped_rate << "\n";
  return o.str();
}

std::string CamMetricsText(const v2x::CamReceiverStats& s, int64_t reports_accepted) {
  std::ostringstream o;
  o << "# HELP p2cws_cam_total CAM datagrams received on cam_listen_port, by outcome\n"
       "# TYPE p2cws_cam_total counter\n"
    << "p2cws_cam_total{outcome=\"received\"} " << s.received << "\n"
    << "p2cws_cam_total{outcome=\"accepted\"} " << s.accepted << "\n"
    << "p2cws_cam_total{outcome=\"rejected\"} " << s.rejected_total() << "\n"
    << "p2cws_cam_total{outcome=\"expired\"} " << s.expired << "\n";
  o << "# HELP p2cws_cam_rejected_total Rejected CAMs by reason\n"
       "# TYPE p2cws_cam_rejected_total counter\n";
  for (size_t i = 1; i < s.rejected.size(); ++i) {
    o << "p2cws_cam_rejected_total{reason=\""
      << v2x::CamRejectReasonName(static_cast<v2x::CamRejectReason>(i)) << "\"} " << s.rejected[i]
      << "\n";
  }
  o << "# HELP p2cws_cam_reports_accepted_total Vehicle reports from CAMs the validator accepted\n"
       "# TYPE p2cws_cam_reports_accepted_total counter\n"
    << "p2cws_cam_reports_accepted_total " << reports_accepted << "\n";
  return o.str();
}

std::string MetricsText(const runner::RuntimeStats& rt, const io::VideoSourceStats& src,
                        const MqttStats* mqtt, BrokerState broker,
                        const io::VehicleReportStats& reports, size_t vehicles,
                        int64_t warnings_emitted) {
  std::ostringstream o;
  auto metric = [&](const char* name, const char* type, const char* help) {
    o << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n";
  };
  metric("p2cws_up", "gauge", "1 while the service runs");
  o << "p2cws_up 1\n";
  metric("p2cws_frames_total", "counter", "Frames by fate");
  o << "p2cws_frames_total{fate=\"captured\"} " << rt.frames_in << "\n"
    << "p2cws_frames_total{fate=\"processed\"} " << rt.frames_processed << "\n"
    << "p2cws_frames_total{fate=\"dropped_capture\"} " << rt.dropped_capture << "\n"
    << "p2cws_frames_total{fate=\"dropped_publish\"} " << rt.dropped_publish << "\n"
    << "p2cws_frames_total{fate=\"failed\"} " << rt.process_failures << "\n";
  metric("p2cws_fps", "gauge", "Frames per second over the last window");
  o << "p2cws_fps{kind=\"in\"} " << rt.fps_in << "\np2cws_fps{kind=\"processed\"} "
    << rt.fps_processed << "\n";
  metric("p2cws_latency_ms", "gauge", "Arrival-to-processed latency, milliseconds");
  o << "p2cws_latency_ms{quantile=\"0.5\"} " << rt.latency_p50_ms << "\n"
    << "p2cws_latency_ms{quantile=\"0.99\"} " << rt.latency_p99_ms << "\n";
  metric("p2cws_camera_state", "gauge", "1 for the current camera state");
  for (auto s : {io::SourceState::kOk, io::SourceState::kReconnecting, io::SourceState::kFrozen,
                 io::SourceState::kEnded}) {
    o << "p2cws_camera_state{state=\"" << io::SourceStateName(s) << "\"} "
      << (rt.source_state == s ? 1 : 0) << "\n";
  }
  metric("p2cws_camera_events_total", "counter", "Camera faults");
  o << "p2cws_camera_events_total{event=\"decode_failure\"} " << src.decode_failures << "\n"
    << "p2cws_camera_events_total{event=\"reconnect\"} " << src.reconnects << "\n"
    << "p2cws_camera_events_total{event=\"reconnect_failure\"} " << src.reconnect_failures << "\n"
    << "p2cws_camera_events_total{event=\"stale_frame\"} " << src.stale_frames << "\n"
    << "p2cws_camera_events_total{event=\"frozen\"} " << src.frozen_events << "\n"
    << "p2cws_camera_events_total{event=\"loop\"} " << src.loops << "\n";
  metric("p2cws_mqtt_connected", "gauge", "1 while connected to the broker");
  o << "p2cws_mqtt_connected " << (broker == BrokerState::kConnected ? 1 : 0) << "\n";
  if (mqtt) {
    metric("p2cws_mqtt_warnings_total", "counter", "Warning messages by outcome");
    o << "p2cws_mqtt_warnings_total{outcome=\"in\"} " << mqtt->warnings_in << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"sent\"} " << mqtt->warnings_sent << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"acked\"} " << mqtt->warnings_acked << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"expired\"} " << mqtt->warnings_expired << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"coalesced\"} " << mqtt->warnings_coalesced << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"dropped_full\"} " << mqtt->warnings_dropped_full
      << "\n"
      << "p2cws_mqtt_warnings_total{outcome=\"resent\"} " << mqtt->warnings_resent << "\n";
    metric("p2cws_mqtt_conflict_records_total", "counter", "Conflict records by outcome");
    o << "p2cws_mqtt_conflict_records_total{outcome=\"in\"} " << mqtt->records_in << "\n"
      << "p2cws_mqtt_conflict_records_total{outcome=\"sent\"} " << mqtt->records_sent << "\n"
      << "p2cws_mqtt_conflict_records_total{outcome=\"acked\"} " << mqtt->records_acked << "\n"
      << "p2cws_mqtt_conflict_records_total{outcome=\"dropped_full\"} "
      << mqtt->records_dropped_full << "\n"
      << "p2cws_mqtt_conflict_records_total{outcome=\"resent\"} " << mqtt->records_resent << "\n";
    metric("p2cws_mqtt_objects_total", "counter", "Object lists");
    o << "p2cws_mqtt_objects_total{outcome=\"sent\"} " << mqtt->objects_sent << "\n"
      << "p2cws_mqtt_objects_total{outcome=\"skipped\"} " << mqtt->objects_skipped << "\n";
    metric("p2cws_mqtt_connections_total", "counter", "Broker connection events");
    o << "p2cws_mqtt_connections_total{event=\"connect\"} " << mqtt->connects << "\n"
      << "p2cws_mqtt_connections_total{event=\"failure\"} " << mqtt->connect_failures << "\n"
      << "p2cws_mqtt_connections_total{event=\"disconnect\"} " << mqtt->disconnects << "\n";
    metric("p2cws_glass_to_mqtt_ms", "gauge", "Camera arrival to warning publish, milliseconds");
    o << "p2cws_glass_to_mqtt_ms{quantile=\"0.5\"} " << mqtt->glass_to_mqtt_p50_ms << "\n"
      << "p2cws_glass_to_mqtt_ms{quantile=\"0.99\"} " << mqtt->glass_to_mqtt_p99_ms << "\n";
  }
  metric("p2cws_warnings_emitted_total", "counter", "Warnings handed to the publishers");
  o << "p2cws_warnings_emitted_total " << warnings_emitted << "\n";
  metric("p2cws_vehicle_reports_total", "counter", "OBU vehicle reports");
  o << "p2cws_vehicle_reports_total{outcome=\"accepted\"} " << reports.accepted << "\n";
  metric("p2cws_vehicle_reports_rejected_total", "counter", "Rejected reports by reason");
  for (int i = 0; i < io::kNumReportRejects; ++i) {
    o << "p2cws_vehicle_reports_rejected_total{reason=\""
      << io::ReportRejectName(static_cast<io::ReportReject>(i)) << "\"} " << reports.rejected[i]
      << "\n";
  }
  metric("p2cws_vehicles_tracked", "gauge", "OBU vehicles currently tracked");
  o << "p2cws_vehicles_tracked " << vehicles << "\n";
  metric("p2cws_resident_bytes", "gauge", "Resident set size");
  o << "p2cws_resident_bytes " << core::ResidentBytes() << "\n";
  return o.str();
}

}  // namespace p2cws::service

namespace p2cws::service {

std::string SecurityMetricsText(const v2x::sec::SecurityStats& s, const std::string& family) {
  const std::string total = family + "_total", rejected = family + "_rejected_total";
  std::ostringstream o;
  o << "# HELP " << total << " Received V2X packets through the signature check\n"
    << "# TYPE " << total << " counter\n"
    << total << "{outcome=\"verified\"} " << s.verified << "\n"
    << total << "{outcome=\"unsigned_passed\"} " << s.unsigned_passed << "\n"
    << total << "{outcome=\"certificates_learnt\"} " << s.certificates_learnt << "\n";
  o << "# HELP " << rejected << " Received V2X packets refused, by reason\n"
    << "# TYPE " << rejected << " counter\n";
  for (size_t i = 1; i < s.rejected.size(); ++i) {
    o << rejected << "{reason=\""
      << v2x::sec::SecurityRejectName(static_cast<v2x::sec::SecurityReject>(i)) << "\"} "
      << s.rejected[i] << "\n";
  }
  return o.str();
}

}  // namespace p2cws::service
