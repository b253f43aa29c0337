#include "service/live_sink.h"

#include <cmath>

#include "core/geo.h"
#include "core/geometry2d.h"
#include "core/system.h"
#include "io/privacy.h"
#include "service/fusion.h"

namespace p2cws::service {

namespace {

// Vehicle fusion gate: GNSS (~1-3 m) plus the foot-point error of a box on the ground plane.
constexpr double kFusionGateM = 3.0;

// Ground position of a box's foot point (bottom centre) through the site homography; unknown
// without one.
cv::Point2d GroundOf(const std::optional<site::Site>& site, const core::BoxTlwhPx& b) {
  if (!site || !site->ground) return {kUnknown, kUnknown};
  return site->ground->ToM({b.CenterX(), b.Bottom()});
}

// P(crossing) of a pedestrian at the horizon nearest 1.5 s (the paper's prediction horizon).
double PCrossing(const core::PedestrianResult& p, const std::vector<double>& horizons_s) {
  if (p.p_cross.empty()) return kUnknown;
  size_t best = 0;
  for (size_t i = 1; i < p.p_cross.size() && i < horizons_s.size(); ++i) {
    if (std::abs(horizons_s[i] - 1.5) < std::abs(horizons_s[best] - 1.5)) best = i;
  }
  return p.p_cross[best];
}

}  // namespace

std::vector<PedestrianObject> Pedestrians(const core::FrameResult& r,
                                          const std::optional<site::Site>& site) {
  std::vector<PedestrianObject> out;
  if (!r.pedestrians.empty()) {  // the scene / intention stages ran: their values
    for (const auto& pr : r.pedestrians) {
      PedestrianObject p;
      p.id = pr.track_id;
      p.box_px = pr.box;
      p.position_m = pr.ground_m ? *pr.ground_m : GroundOf(site, pr.box);
      if (pr.ground_m) {
        p.speed_mps = core::Hypot(pr.velocity_mps.x, pr.velocity_mps.y);
        // Below 0.3 m/s the direction is the foot point's noise (0.03-0.08 m RMS on real tracks).
        if (p.speed_mps >= 0.3)
          p.heading_compass_deg = core::HeadingDegFromDirection(pr.velocity_mps);
      }
      p.p_crossing = PCrossing(pr, r.horizons_s);
      out.push_back(p);
    }
    return out;
  }
  for (const auto& t : r.tracks) {
    if (t.cls != core::ObjectClass::kPerson || t.state != core::TrackState::kConfirmed) continue;
    PedestrianObject p;
    p.id = t.id;
    p.box_px = t.box;
    p.position_m = GroundOf(site, t.box);
    out.push_back(p);
  }
  return out;
}

WarningMessage FromEvent(const core::WarningEvent& e, const std::string& run_tag) {
  WarningMessage w;
  w.conflict_id = run_tag + "-" + std::to_string(e.conflict_id);
  w.kind = e.kind == core::EventKind::kNew      ? WarningKind::kNew
           : e.kind == core::EventKind::kCancel ? WarningKind::kCancel
                                                : WarningKind::kUpdate;
  w.level = e.level == core::Level::kImminent  ? WarningLevel::kImminent
            : e.level == core::Level::kWarning ? WarningLevel::kWarning
                                               : WarningLevel::kAdvisory;
  w.crosswalk_id = e.crosswalk_id;
  w.pedestrian_id = static_cast<int>(e.pedestrian_id);
  w.pedestrian_m = e.pedestrian_position_m;
  w.vehicle_id =
      e.vehicle_label.empty() ? "cam-" + std::to_string(e.vehicle_id) : "obu-" + e.vehicle_label;
  w.vehicle_m = e.vehicle_position_m;
  w.conflict_in_s = static_cast<double>(e.conflict_t_us - e.t_us) / 1e6;
  w.conflict_point_m = e.conflict_point_m;
  w.time_to_conflict_s = e.time_to_conflict_s;
  w.p_crossing = e.p_cross.value_or(kUnknown);
  w.maneuver = core::ManeuverName(e.maneuver);
  w.red_light_runner = e.red_light_runner;
  w.observation_t_us = e.t_us;
  return w;
}

LiveSink::LiveSink(Options options, MqttLink* link, Dashboard* dashboard,
                   io::VehicleReportValidator* reports, std::optional<site::Site> site)
    : options_(std::move(options)),
      link_(link),
      dash_(dashboard),
      reports_(reports),
      site_(std::move(site)) {}

void LiveSink::Open(const runner::RunInfo& info) {
  if (site_) site::CheckImageSize(*site_, info.width_px, info.height_px, info.input);
  privacy_ = info.privacy;
}

// Stamps the frame's glass time and the validity, then hands the message to MQTT and the
// dashboard.
void LiveSink::Emit(WarningMessage w, const runner::ProcessedFrame& p) {
  w.capture_steady_us = p.frame.arrival_steady_us;
  if (w.observation_t_us == 0) w.observation_t_us = p.frame.t_us;
  const int64_t now_us = core::SteadyMicros();
  w.issued_unix_ms = core::UnixMillis();
  w.expires_unix_ms =
      w.issued_unix_ms +
      (w.capture_steady_us + static_cast<int64_t>(options_.warning_validity_s * 1e6) - now_us) /
          1000;
  if (dash_) dash_->OnWarning(w);
  if (link_) link_->PublishWarning(std::move(w));
  ++emitted_;
}

std::vector<VehicleObject> LiveSink::Vehicles(const runner::ProcessedFrame& p) const {
  // With a ground plane the pipeline's warning stage already fused the vehicles it decided on:
  // publish exactly those (one rule, one answer); otherwise pair the camera's tracks here.
  if (!p.result.vehicles.empty()) return VehicleObjects(p.result);
  {
    std::vector<VehicleObject> camera;
    for (const auto& t : p.result.tracks) {
      if (!core::IsVehicle(t.cls) || t.state != core::TrackState::kConfirmed) continue;
      VehicleObject v;
      v.id = "cam-" + std::to_string(t.id);
      v.source = "camera";
      v.cls = t.cls;
      v.camera_track_id = t.id;
      v.position_m = GroundOf(site_, t.box);
      camera.push_back(v);
    }
    const double now_s = static_cast<double>(core::UnixMillis()) / 1000.0;
    return FuseVehicles(camera,
                        reports_ ? reports_->Vehicles(now_s) : std::vector<io::VehicleReport>{},
                        kFusionGateM);
  }
}

void LiveSink::PublishObjects(const runner::ProcessedFrame& p, std::vector<PedestrianObject> peds,
                              std::vector<VehicleObject> vehicles) {
  ObjectList o;
  o.frame_index = p.frame.index;
  o.observation_t_us = p.frame.t_us;
  o.unix_ms = core::UnixMillis();
  o.pedestrians = std::move(peds);
  o.vehicles = std::move(vehicles);
  link_->PublishObjects(o);
}

void LiveSink::Write(const runner::ProcessedFrame& p) {
  const double t_s = static_cast<double>(p.frame.t_us) / 1e6;
  while (next_scripted_ < options_.scripted.size() &&
         options_.scripted[next_scripted_].t_s <= t_s) {
    Emit(options_.scripted[next_scripted_++].msg, p);
  }
  for (const core::WarningEvent& e : p.result.warnings) Emit(FromEvent(e, options_.run_tag), p);
  if (options_.producer) {
    for (auto& w : options_.producer(p)) Emit(std::move(w), p);
  }
  std::vector<PedestrianObject> peds = Pedestrians(p.result, site_);
  const bool dash_due = dash_ && p.done_steady_us - last_dash_us_ >=
                                     static_cast<int64_t>(1e6 / options_.jpeg_rate_hz);
  std::vector<VehicleObject> vehicles;
  if (link_ || dash_due) vehicles = Vehicles(p);
  if (link_) PublishObjects(p, peds, vehicles);
  if (dash_due) {
    last_dash_us_ = p.done_steady_us;
    // Both views leave the unit (the raw one for calibration): faces blurred in both.
    cv::Mat raw = p.frame.image_bgr;
    if (privacy_.faces != io::FacePrivacy::kOff) {
      raw = raw.clone();
      io::BlurFaces(raw, p.result, privacy_);
    }
    cv::Mat canvas = raw.clone();
    annotator_.Draw(p.result, "frame " + std::to_string(p.frame.index), &canvas);
    dash_->UpdateFrame(raw, canvas, std::move(peds), std::move(vehicles), p.frame.index);
  }
}

}  // namespace p2cws::service
