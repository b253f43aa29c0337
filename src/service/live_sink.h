// The service's sink of the runner (runner/runner.h): each processed frame's warnings to MQTT
// and the dashboard (with the glass time and validity stamped: docs/MQTT.md), the object list
// (pedestrians, vehicles as the warning stage fused them) to MQTT, and the annotated live view
// to the dashboard at http.jpeg_rate_hz (faces blurred, io/privacy.h, in it and in the raw view).
// Scripted warnings (a demo / test file) are issued by source time beside the engine's.
#pragma once

#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "io/annotate.h"
#include "io/vehicle_report.h"
#include "runner/runner.h"
#include "service/dashboard.h"
#include "service/messages.h"
#include "service/mqtt.h"
#include "site/site.h"

namespace p2cws::service {

struct ScriptedWarning {
  double t_s = 0;  // source time at which it is issued
  WarningMessage msg;
};

// Extra warnings for one processed frame, on top of the warning engine's events
// (FrameResult::warnings, always published). Called on the publisher thread.
using WarningProducer = std::function<std::vector<WarningMessage>(const runner::ProcessedFrame&)>;

// The warning engine's event (core/warning.h) as the wire message. Conflict ids are the
// engine's prefixed with `run_tag` (the service's start time), so that ids stay unique across
// restarts of the unit; observation_t_us is the event's source time.
WarningMessage FromEvent(const core::WarningEvent& e, const std::string& run_tag);

// The MQTT object list's pedestrians: the scene stage's values when it ran, else the confirmed
// person tracks (ground position through the site's homography when it has one).
std::vector<PedestrianObject> Pedestrians(const core::FrameResult& r,
                                          const std::optional<site::Site>& site);

class LiveSink : public runner::Sink {
 public:
  struct Options {
    double warning_validity_s = 2.5;
    double jpeg_rate_hz = 5;
    std::string run_tag;
    std::vector<ScriptedWarning> scripted;
    WarningProducer producer;
  };
  // `link`, `dashboard`, `reports` may be null; all must outlive the sink.
  LiveSink(Options options, MqttLink* link, Dashboard* dashboard,
           io::VehicleReportValidator* reports, std::optional<site::Site> site);
  // Checks the site's image size against the source's (core::Error naming both).
  void Open(const runner::RunInfo& info) override;
  void Write(const runner::ProcessedFrame& p) override;
  int64_t Emitted() const { return emitted_; }

 private:
  void Emit(WarningMessage w, const runner::ProcessedFrame& p);
  // The frame's vehicles: the warning stage's fused ones, else camera tracks paired with reports.
  std::vector<VehicleObject> Vehicles(const runner::ProcessedFrame& p) const;
  void PublishObjects(const runner::ProcessedFrame& p, std::vector<PedestrianObject> peds,
                      std::vector<VehicleObject> vehicles);

  Options options_;
  MqttLink* link_;
  Dashboard* dash_;
  io::VehicleReportValidator* reports_;
  std::optional<site::Site> site_;
  io::Annotator annotator_;
  io::PrivacyConfig privacy_;  // from RunInfo (the pipeline config's `privacy:`)
  size_t next_scripted_ = 0;
  int64_t last_dash_us_ = 0;
  std::atomic<int64_t> emitted_{0};
};

}  // namespace p2cws::service
