#include "v2x/denm_service.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "v2x/its_time.h"

namespace p2cws::v2x {

namespace {

// informationQuality (0..7) from a 0..1 confidence: 0 = unavailable, 1 lowest .. 7 highest.
int InformationQuality(double confidence) {
  if (!std::isfinite(confidence)) return 0;
  const double c = std::max(0.0, std::min(1.0, confidence));
  return 1 + static_cast<int>(std::lround(c * 6.0));
}

}  // namespace

DenmService::DenmService(const DenmServiceConfig& config, uint32_t station_id, const RsuGeo& geo)
    : config_(config),
      station_id_(station_id),
      geo_(geo),
      next_sequence_(config.first_sequence_number) {
  if (config.repetition_interval_ms < 1 || config.repetition_interval_ms > 10000) {
    throw core::Error("v2x.denm.repetition_interval_ms must be in 1..10000 (TransmissionInterval)");
  }
  if (config.validity_duration_s < 1 || config.validity_duration_s > 86400) {
    throw core::Error("v2x.denm.validity_duration_s must be in 1..86400");
  }
  if (config.termination_repetition_ms < 0) {
    throw core::Error("v2x.denm.termination_repetition_ms must be >= 0");
  }
  if (config.relevance_distance < 0 || config.relevance_distance > 7) {
    throw core::Error("v2x.denm.relevance_distance must be in 0..7 (RelevanceDistance)");
  }
  if (config.relevance_traffic_direction < 0 || config.relevance_traffic_direction > 3) {
    throw core::Error("v2x.denm.relevance_traffic_direction must be in 0..3");
  }
}

void DenmService::Apply(const HazardEvent& ev, int64_t now_us, int64_t now_its) {
  if (ev.kind != HazardEvent::Kind::kCancel &&
      !(std::isfinite(ev.position_m.x) && std::isfinite(ev.position_m.y))) {
    ++stats_.invalid_events;
    return;
  }
  // detectionTime may not lie after referenceTime: an event stamped ahead of our clock is
  // clamped to now; one with an impossible time (before 2004) is taken as detected now.
  int64_t det_its = now_its;
  if (ev.t_us >= kUnixUtcSecondsAt2004 * 1000000 && ev.t_us < now_us) {
    det_its = TimestampItsFromUtcUs(ev.t_us);
  }
  auto it = entries_.find(ev.conflict_id);
  if (ev.kind == HazardEvent::Kind::kCancel) {
    if (it == entries_.end() || it->second.terminating) {
      ++stats_.unknown_cancels;
      return;
    }
    if (!it->second.announced) {  // never broadcast: nothing to cancel
      entries_.erase(it);
      return;
    }
    Entry& e = it->second;
    e.terminating = true;
    e.last.t_us = ev.t_us;
    e.detection_its = det_its;
    e.reference_its = now_its;
    e.next_send_us = now_us;
    e.terminate_until_us = now_us + config_.termination_repetition_ms * 1000;
    ++stats_.terminations;
    return;
  }
  if (it != entries_.end() && it->second.terminating) {
    // Events after a cancel for the same id: the engine re-opened it; start a new actionID once
    // the termination has gone out (treat as new below).
    entries_.erase(it);
    it = entries_.end();
  }
  const bool at_level = ev.level >= config_.min_level;
  if (it == entries_.end()) {
    Entry e;
    e.last = ev;
    e.detection_its = det_its;
    e.reference_its = now_its;
    if (at_level) {
      e.announced = true;
      e.sequence_number = next_sequence_++;
      e.next_send_us = now_us;
      ++stats_.created;
    } else {
      ++stats_.below_level;
    }
    entries_.emplace(ev.conflict_id, e);
    return;
  }
  Entry& e = it->second;
  const HazardLevel previous = e.last.level;
  e.last = ev;
  e.detection_its = det_its;
  if (!e.announced) {
    if (!at_level) {
      ++stats_.below_level;
      return;
    }
    e.announced = true;
    e.sequence_number = next_sequence_++;
    e.reference_its = now_its;
    e.next_send_us = now_us;
    ++stats_.created;
    return;
  }
  e.reference_its = now_its;
  ++stats_.updates;
  if (ev.level > previous) e.next_send_us = now_us;  // escalation goes out at once
}

Denm DenmService::Build(const Entry& e) const {
  Denm d;
  d.header.station_id = station_id_;
  d.action_id = {station_id_, e.sequence_number};
  d.detection_time = e.detection_its;
  d.reference_time = e.reference_its;
  d.event_position = geo_.ToReferencePosition(e.last.position_m, e.last.position_uncertainty_m);
  d.relevance_distance = config_.relevance_distance;
  d.relevance_traffic_direction = config_.relevance_traffic_direction;
  d.validity_duration_s = config_.validity_duration_s;
  d.transmission_interval_ms = static_cast<int>(config_.repetition_interval_ms);
  d.station_type = kStationRoadSideUnit;
  if (e.terminating) {
    // A termination DENM carries the management container only.
    d.termination = Termination::kCancellation;
    return d;
  }
  SituationContainer s;
  s.information_quality = InformationQuality(e.last.confidence);
  s.event_type = {config_.cause_code, config_.sub_cause_code};
  d.situation = s;
  LocationContainer l;
  if (std::isfinite(e.last.pedestrian_speed_mps))
    l.event_speed = SpeedWire(e.last.pedestrian_speed_mps);
  if (std::isfinite(e.last.pedestrian_heading_deg)) {
    l.event_position_heading = HeadingWire(e.last.pedestrian_heading_deg);
  }
  d.location = l;  // traces: one empty path history (the conflict point has no history)
  return d;
}

std::vector<DenmOut> DenmService::Tick(int64_t now_utc_us, const std::vector<HazardEvent>& events) {
  const int64_t now_its = TimestampItsFromUtcUs(now_utc_us);
  for (const HazardEvent& ev : events) Apply(ev, now_utc_us, now_its);

  std::vector<DenmOut> out;
  const int64_t interval_us = config_.repetition_interval_ms * 1000;
  for (auto it = entries_.begin(); it != entries_.end();) {
    Entry& e = it->second;
    if (!e.terminating && now_its >= e.detection_its + 1000LL * config_.validity_duration_s) {
      if (e.announced) ++stats_.expired;  // every receiver has dropped it by now
      it = entries_.erase(it);
      continue;
    }
    if (e.announced && now_utc_us >= e.next_send_us) {
      out.push_back({it->first, Build(e)});
      e.next_send_us += interval_us;
      if (e.next_send_us <= now_utc_us) e.next_send_us = now_utc_us + interval_us;  // late tick
    }
    // A termination goes out at the cancel tick and at each slot up to terminate_until_us.
    if (e.terminating && e.next_send_us > e.terminate_until_us) {
      it = entries_.erase(it);
      continue;
    }
    ++it;
  }
  stats_.generated += static_cast<int64_t>(out.size());
  return out;
}

}  // namespace p2cws::v2x
