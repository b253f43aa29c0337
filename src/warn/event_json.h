// JSON encoding of a WarningEvent, for events.jsonl and dashboards (one object per event).
//
//   {"kind": "new", "conflict_id": 3, "t_us": 4200000, "level": "warning",
//    "crosswalk": "cw1" | null, "pedestrian": {"id": 1, "position_m": [x, y],
//    "velocity_mps": [vx, vy]}, "vehicle": {"id": 2, "position_m": [...], "velocity_mps": [...],
//    "speed_mps": 13.9}, "conflict": {"t_us": ..., "point_m": [x, y], "time_to_conflict_s": ...,
//    "min_distance_m": ..., "pet_s": ... | null}, "p_cross": 0.8 | null,
//    "hypothesis": "moving|standing|starting", "maneuver": "straight|left|right",
//    "maneuver_p": 0.5 (the vehicle hypothesis's probability), "red_light_runner": true (only
//    when it is one), "reason": "cleared" (cancel only)}
#pragma once

#include <nlohmann/json.hpp>

#include "warn/types.h"

namespace p2cws::warn {

nlohmann::json EventToJson(const WarningEvent& e);

}  // namespace p2cws::warn
