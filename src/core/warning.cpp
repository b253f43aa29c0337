#include "core/warning.h"

namespace p2cws::core {

const char* LevelName(Level level) {
  switch (level) {
    case Level::kAdvisory:
      return "advisory";
    case Level::kWarning:
      return "warning";
    case Level::kImminent:
      return "imminent";
    default:
      return "none";
  }
}

const char* EventKindName(EventKind kind) {
  switch (kind) {
    case EventKind::kNew:
      return "new";
    case EventKind::kUpdate:
      return "update";
    default:
      return "cancel";
  }
}

const char* HypothesisName(PedestrianHypothesis h) {
  switch (h) {
    case PedestrianHypothesis::kMoving:
      return "moving";
    case PedestrianHypothesis::kStanding:
      return "standing";
    default:
      return "starting";
  }
}

bool HasLaneManeuver(const WarningEvent& e) { return !e.lane_id.empty(); }

const char* ManeuverName(Maneuver m) {
  switch (m) {
    case Maneuver::kLeft:
      return "left";
    case Maneuver::kRight:
      return "right";
    default:
      return "straight";
  }
}

}  // namespace p2cws::core
