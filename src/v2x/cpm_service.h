// CpmService — the collective perception service for the RSU's camera (TR 103 562 V2.1.1
// generation and object-inclusion rules, docs/V2X.md): while at least one person is
// perceived, a CPM every `generation_interval_ms`; in it
//   * every object seen for the first time,
//   * persons (pedestrians, cyclists) last included `person_max_interval_ms` (500) or more ago,
//   * other objects (vehicles) that moved > 4 m, changed speed > 0.5 m/s or heading > 4 deg
//     since they were last included, or were last included >= 1 s ago,
// the sensor information container (one mono-video sensor and its detection area) at most every
// `sensor_info_interval_ms`, and numberOfPerceivedObjects = all objects perceived now. More
// objects than `max_objects_per_message` are split into segments (segment info 1/N .. N/N).
//
// Object ids: a tracker id gets the next free CPM Identifier (0..255) round robin and keeps it
// while it is seen; an id absent for `forget_after_ms` is released (reused only after the other
// 255). Objects measured more than max_measurement_age_ms before now are left out (counted):
// timeOfMeasurement cannot express them.
//
// Inputs per Tick: UTC `now_utc_us` and every object perceived now. Output: the CPMs due now.
// Errors: the constructor throws core::Error for out-of-range configuration values.
//
//   CpmService cpm(CpmServiceConfig{}, 77, RsuGeo(ref));
//   for (const Cpm& c : cpm.Tick(now_us, objects)) send(EncodeCpm(c));
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <vector>

#include "v2x/cpm.h"
#include "v2x/inputs.h"

namespace p2cws::v2x {

struct CameraSensorConfig {
  int sensor_id = 0;
  double range_m = 60.0;           // how far the camera detects (AreaRadial range)
  double heading_start_deg = 0.0;  // field of view, compass degrees, clockwise start..end
  double heading_end_deg = 90.0;
  std::optional<cv::Point2d> position_m;  // camera in site metres; empty: at the RSU
  double height_m = kUnavailable;         // above the ground (SensorHeight)
};

struct CpmServiceConfig {
  int64_t generation_interval_ms = 100;  // 10 Hz while persons are present
  int64_t person_max_interval_ms = 500;  // a person is re-sent at least this often
  int64_t other_max_interval_ms = 1000;  // vehicles and unknown objects
  double position_change_m = 4.0;        // inclusion triggers for non-person objects
  double speed_change_mps = 0.5;
  double heading_change_deg = 4.0;
  bool send_while_persons_present = true;  // a CPM every interval even when no object is due
  bool include_vehicles = true;
  size_t max_objects_per_message = 24;  // keeps one CPM well under the GN MTU
  int64_t sensor_info_interval_ms = 1000;
  int64_t max_measurement_age_ms = 1500;  // TimeOfMeasurement range
  int64_t forget_after_ms = 1000;
  CameraSensorConfig sensor;
  std::optional<int> intersection_id;  // originatingRSUContainer, when the site has one
};

struct CpmServiceStats {
  int64_t generated = 0;  // CPM messages (segments count one each)
  int64_t objects_included = 0;
  int64_t objects_stale = 0;         // measured too long ago
  int64_t objects_out_of_range = 0;  // farther than DistanceValue can say (1327 m)
  int64_t ids_exhausted = 0;         // more than 256 objects at once
  int64_t objects_invalid = 0;       // non-finite position / velocity, or a repeated tracker id
};

class CpmService {
 public:
  CpmService(const CpmServiceConfig& config, uint32_t station_id, const RsuGeo& geo);
  std::vector<Cpm> Tick(int64_t now_utc_us, const std::vector<PerceivedObject>& objects);
  const CpmServiceStats& stats() const { return stats_; }
  // The CPM Identifier of a tracker id, if it has one.
  std::optional<int> CpmIdOf(uint64_t tracker_id) const;

 private:
  struct Tracked {
    int cpm_id = 0;
    int64_t first_seen_us = 0;
    int64_t last_seen_us = 0;
    bool included = false;
    int64_t last_included_us = 0;
    cv::Point2d included_position_m;
    double included_speed_mps = 0;
    double included_heading_deg = 0;
  };
  std::optional<int> AllocateId();
  CpmPerceivedObject Build(const PerceivedObject& o, const Tracked& t, int64_t now_its) const;
  bool Due(const PerceivedObject& o, const Tracked& t, int64_t now_us) const;

  CpmServiceConfig config_;
  uint32_t station_id_;
  RsuGeo geo_;
  std::map<uint64_t, Tracked> tracked_;
  bool id_used_[256] = {};
  int next_id_ = 0;
  int64_t next_generation_us_ = 0;
  bool have_generated_ = false;
  int64_t last_sensor_info_us_ = 0;
  bool sensor_info_sent_ = false;
  SensorInformation sensor_;
  CpmServiceStats stats_;
};

}  // namespace p2cws::v2x
