#include "v2x/cpm_service.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/geo.h"
#include "core/geometry2d.h"
#include "v2x/its_time.h"

namespace p2cws::v2x {

namespace {

constexpr double kMaxDistanceM = 1327.67;  // DistanceValue (-132768..132767) cm

// Rounds to the nearest integer within [lo, hi] (NaN -> lo); clamps before rounding so huge
// values never overflow lround.
int Clamp(double v, int lo, int hi) {
  if (!(v >= lo)) return lo;
  if (v >= hi) return hi;
  return static_cast<int>(std::lround(v));
}

int DistanceConfidence(double sigma_m) {
  if (!std::isfinite(sigma_m) || sigma_m < 0) return kDistanceConfidenceUnavailable;
  const double cm95 = 1.96 * sigma_m * 100.0;  // DistanceConfidence is a 95 % bound, cm
  if (cm95 > 100.0) return 101;                // outOfRange
  return std::max(1, static_cast<int>(std::ceil(cm95)));
}

int Percent(double p) {
  if (!std::isfinite(p)) return 0;  // unknown
  return Clamp(p * 100.0, 0, 100);
}

double Magnitude(const cv::Point2d& v) { return core::Hypot(v.x, v.y); }

double HeadingDiffDeg(double a, double b) {
  double d = std::fmod(std::abs(a - b), 360.0);
  return d > 180.0 ? 360.0 - d : d;
}

bool Finite(const PerceivedObject& o) {
  return std::isfinite(o.position_m.x) && std::isfinite(o.position_m.y) &&
         std::isfinite(o.velocity_mps.x) && std::isfinite(o.velocity_mps.y);
}

}  // namespace

CpmService::CpmService(const CpmServiceConfig& config, uint32_t station_id, const RsuGeo& geo)
    : config_(config), station_id_(station_id), geo_(geo) {
  auto require = [](bool ok, const char* what) {
    if (!ok) throw core::Error(std::string("v2x.cpm.") + what);
  };
  require(config.generation_interval_ms >= 50 && config.generation_interval_ms <= 1000,
          "generation_interval_ms must be in 50..1000");
  require(config.person_max_interval_ms >= config.generation_interval_ms,
          "person_max_interval_ms must be >= generation_interval_ms");
  require(config.other_max_interval_ms >= config.generation_interval_ms,
          "other_max_interval_ms must be >= generation_interval_ms");
  require(config.max_objects_per_message >= 1 && config.max_objects_per_message <= kCpmMaxObjects,
          "max_objects_per_message must be in 1..128");
  require(config.max_measurement_age_ms >= 0 && config.max_measurement_age_ms <= 1500,
          "max_measurement_age_ms must be in 0..1500 (TimeOfMeasurement)");
  require(config.forget_after_ms > 0, "forget_after_ms must be > 0");
  const CameraSensorConfig& s = config.sensor;
  require(s.sensor_id >= 0 && s.sensor_id <= 255, "sensor.sensor_id must be in 0..255");
  require(s.range_m >= 0 && s.range_m <= 1000, "sensor.range_m must be in 0..1000");

  sensor_.sensor_id = s.sensor_id;
  sensor_.type = kSensorTypeMonoVideo;
  DetectionArea& a = sensor_.detection_area;
  a.kind = DetectionArea::kRadial;
  a.range = Clamp(s.range_m * 10.0, 0, 10000);
  a.horizontal_angle_start = HeadingWire(s.heading_start_deg).value;
  a.horizontal_angle_end = HeadingWire(s.heading_end_deg).value;
  if (s.position_m) {
    const cv::Point2d off = (*s.position_m - geo.reference().rsu_position_m) * 100.0;
    require(std::abs(off.x) <= 32767 && std::abs(off.y) <= 32767,
            "sensor.position_m must be within 327 m of the RSU reference position");
    OffsetPoint p;
    p.x_cm = static_cast<int>(std::lround(off.x));
    p.y_cm = static_cast<int>(std::lround(off.y));
    a.sensor_position_offset = p;
  }
  if (std::isfinite(s.height_m)) a.sensor_height = Clamp(s.height_m * 100.0, -5000, 5000);
}

std::optional<int> CpmService::CpmIdOf(uint64_t tracker_id) const {
  auto it = tracked_.find(tracker_id);
  if (it == tracked_.end()) return std::nullopt;
  return it->second.cpm_id;
}

std::optional<int> CpmService::AllocateId() {
  for (int k = 0; k < 256; ++k) {
    const int id = (next_id_ + k) % 256;
    if (!id_used_[id]) {
      id_used_[id] = true;
      next_id_ = (id + 1) % 256;
      return id;
    }
  }
  return std::nullopt;
}

bool CpmService::Due(const PerceivedObject& o, const Tracked& t, int64_t now_us) const {
  if (!t.included) return true;
  // Look one generation ahead, so the interval holds even when ticks jitter.
  const int64_t next_us = now_us + config_.generation_interval_ms * 1000;
  if (IsPerson(o.object_class)) {
    return next_us - t.last_included_us > config_.person_max_interval_ms * 1000;
  }
  if (next_us - t.last_included_us > config_.other_max_interval_ms * 1000) return true;
  if (cv::norm(o.position_m - t.included_position_m) > config_.position_change_m) return true;
  const double speed = Magnitude(o.velocity_mps);
  if (std::abs(speed - t.included_speed_mps) > config_.speed_change_mps) return true;
  if (speed > 1.0 && t.included_speed_mps > 1.0) {  // heading is noise when (nearly) standing
    const double heading = core::HeadingDegFromDirection(o.velocity_mps);
    if (HeadingDiffDeg(heading, t.included_heading_deg) > config_.heading_change_deg) return true;
  }
  return false;
}

CpmPerceivedObject CpmService::Build(const PerceivedObject& o, const Tracked& t,
                                     int64_t now_its) const {
  CpmPerceivedObject c;
  c.object_id = t.cpm_id;
  c.sensor_id_list = {config_.sensor.sensor_id};
  // TimeOfMeasurement: positive when measured before the message's generation time.
  c.time_of_measurement_ms =
      Clamp(static_cast<double>(now_its - TimestampItsFromUtcUs(o.t_us)), -1500, 1500);
  c.object_age_ms = Clamp((o.t_us - t.first_seen_us) / 1000.0, 0, 1500);
  c.object_confidence = Percent(o.confidence);
  const cv::Point2d rel = o.position_m - geo_.reference().rsu_position_m;
  const int conf = DistanceConfidence(o.position_sigma_m);
  c.x_distance = {Clamp(rel.x * 100.0, -132768, 132767), conf};
  c.y_distance = {Clamp(rel.y * 100.0, -132768, 132767), conf};
  c.x_speed.value = Clamp(o.velocity_mps.x * 100.0, -16382, 16382);
  c.y_speed.value = Clamp(o.velocity_mps.y * 100.0, -16382, 16382);
  if (std::isfinite(o.length_m)) {
    c.planar_object_dimension1 = ObjectDimension{Clamp(o.length_m * 10.0, 0, 1023), 102};
  }
  if (std::isfinite(o.width_m)) {
    c.planar_object_dimension2 = ObjectDimension{Clamp(o.width_m * 10.0, 0, 1023), 102};
  }
  ObjectClass cls;
  cls.confidence = Percent(o.confidence);
  switch (o.object_class) {
    case PerceivedObject::Class::kPedestrian:
      cls.kind = ObjectClass::kPerson;
      cls.subclass_type = kPersonSubclassPedestrian;
      break;
    case PerceivedObject::Class::kCyclist:
      cls.kind = ObjectClass::kPerson;
      cls.subclass_type = kPersonSubclassCyclist;
      break;
    case PerceivedObject::Class::kVehicle:
      cls.kind = ObjectClass::kVehicle;  // subclass unknown: the camera says "vehicle" only
      break;
    case PerceivedObject::Class::kUnknown:
      cls.kind = ObjectClass::kOther;
      break;
  }
  c.classification = {cls};
  return c;
}

std::vector<Cpm> CpmService::Tick(int64_t now_utc_us, const std::vector<PerceivedObject>& objects) {
  const int64_t now_its = TimestampItsFromUtcUs(now_utc_us);

  // 1. Track ids: every valid object seen now keeps (or gets) a CPM Identifier.
  std::vector<const PerceivedObject*> seen;
  seen.reserve(objects.size());
  bool persons_present = false;
  for (const PerceivedObject& o : objects) {
    if (!Finite(o)) {
      ++stats_.objects_invalid;
      continue;
    }
    auto it = tracked_.find(o.id);
    if (it != tracked_.end() && it->second.last_seen_us == now_utc_us) {
      ++stats_.objects_invalid;  // the same tracker id twice in one tick
      continue;
    }
    if (it == tracked_.end()) {
      const std::optional<int> id = AllocateId();
      if (!id) {
        ++stats_.ids_exhausted;
        continue;
      }
      Tracked t;
      t.cpm_id = *id;
      t.first_seen_us = o.t_us;
      it = tracked_.emplace(o.id, t).first;
    }
    it->second.last_seen_us = now_utc_us;
    seen.push_back(&o);
    persons_present = persons_present || IsPerson(o.object_class);
  }
  for (auto it = tracked_.begin(); it != tracked_.end();) {
    if (now_utc_us - it->second.last_seen_us > config_.forget_after_ms * 1000) {
      id_used_[it->second.cpm_id] = false;
      it = tracked_.erase(it);
    } else {
      ++it;
    }
  }

  // 2. Generation schedule: only while persons are perceived.
  if (!persons_present) return {};
  if (have_generated_ && now_utc_us < next_generation_us_) return {};

  // 3. Object inclusion.
  std::vector<std::pair<const PerceivedObject*, Tracked*>> included;
  for (const PerceivedObject* o : seen) {
    Tracked& t = tracked_.at(o->id);
    // TimeOfMeasurement holds +-1.5 s: older (or implausibly future) measurements stay out.
    if (std::abs(now_utc_us - o->t_us) > config_.max_measurement_age_ms * 1000) {
      ++stats_.objects_stale;
      continue;
    }
    const cv::Point2d rel = o->position_m - geo_.reference().rsu_position_m;
    if (std::abs(rel.x) > kMaxDistanceM || std::abs(rel.y) > kMaxDistanceM) {
      ++stats_.objects_out_of_range;
      continue;
    }
    if (!config_.include_vehicles && !IsPerson(o->object_class)) continue;
    if (Due(*o, t, now_utc_us)) included.emplace_back(o, &t);
  }
  std::sort(included.begin(), included.end(), [](const auto& a, const auto& b) {
    const bool pa = IsPerson(a.first->object_class), pb = IsPerson(b.first->object_class);
    if (pa != pb) return pa;
    return a.second->cpm_id < b.second->cpm_id;
  });
  const bool sensor_due = !sensor_info_sent_ || now_utc_us + config_.generation_interval_ms * 1000 -
                                                        last_sensor_info_us_ >
                                                    config_.sensor_info_interval_ms * 1000;

  std::vector<Cpm> out;
  if (!included.empty() || sensor_due || config_.send_while_persons_present) {
    const size_t per = config_.max_objects_per_message;
    const size_t segments = std::max<size_t>(1, (included.size() + per - 1) / per);
    for (size_t k = 0; k < segments; ++k) {
      Cpm c;
      c.header.station_id = station_id_;
      c.generation_delta_time = GenerationDeltaTime(now_its);
      c.station_type = kStationRoadSideUnit;
      c.reference_position = geo_.RsuPosition();
      c.intersection_id = config_.intersection_id;
      if (segments > 1) {
        c.total_segments = static_cast<int>(segments);
        c.this_segment = static_cast<int>(k + 1);
      }
      if (k == 0 && sensor_due) c.sensors = {sensor_};
      for (size_t i = k * per; i < std::min(included.size(), (k + 1) * per); ++i) {
        c.perceived_objects.push_back(Build(*included[i].first, *included[i].second, now_its));
      }
      c.number_of_perceived_objects = static_cast<int>(std::min<size_t>(seen.size(), 255));
      out.push_back(std::move(c));
    }
    for (auto& [o, t] : included) {
      t->included = true;
      t->last_included_us = now_utc_us;
      t->included_position_m = o->position_m;
      t->included_speed_mps = Magnitude(o->velocity_mps);
      t->included_heading_deg = core::HeadingDegFromDirection(o->velocity_mps);
    }
    if (sensor_due) {
      sensor_info_sent_ = true;
      last_sensor_info_us_ = now_utc_us;
    }
    stats_.objects_included += static_cast<int64_t>(included.size());
    stats_.generated += static_cast<int64_t>(out.size());
  }
  const int64_t interval_us = config_.generation_interval_ms * 1000;
  next_generation_us_ =
      have_generated_ ? next_generation_us_ + interval_us : now_utc_us + interval_us;
  if (next_generation_us_ <= now_utc_us) next_generation_us_ = now_utc_us + interval_us;
  have_generated_ = true;
  return out;
}

}  // namespace p2cws::v2x
