// Parameters of the collision-warning engine, with their sources (docs/WARNINGS.md has the
// table), and the YAML loader for a site file's `warnings:` section.
//
//   warnings:                 # every key optional; unknown keys are an error
//     horizon_s: 8
//     t_react_s: 1.5
//     filter: {pedestrian_accel_psd: 0.3}
//
//   warn::EngineConfig c = warn::LoadEngineConfig(node["warnings"], "sites/x.yaml: warnings");
//
// Errors: core::Error naming `where`, the key and its line (unknown key, wrong type, out of range).
#pragma once

#include <string>

namespace YAML {
class Node;
}

namespace p2cws::warn {

// The motion filters (warn/kinematics.h).
struct FilterConfig {
  // Pedestrian: constant velocity, white-noise acceleration of this power spectral density
  // (m^2/s^3). From the noise study in docs/WARNINGS.md (bench/warn_filter_study.cpp): a
  // walking start is seen within 0.27 s at sigma 0.05 m (0.87 s at 0.3 m), a stop within 0.6 s
  // (1.1 s), a standing pedestrian never counts as moving, and a 0.5 m/s walker does at low
  // noise; larger values see stops sooner but lose slow walkers and wobble the heading.
  double pedestrian_accel_psd = 0.05;
  // Vehicle: constant acceleration, white-noise jerk PSD (m^2/s^5); same study: a 3 m/s^2
  // brake is seen within 0.6 s at 0.05 m (1.2 s at 0.3 m), no acceleration is used at
  // constant speed.
  double vehicle_jerk_psd = 1.0;
  double pedestrian_init_speed_sigma_mps = 2.0;  // velocity unknown at the first sighting
  double vehicle_init_speed_sigma_mps = 15.0;
  double vehicle_init_accel_sigma_mps2 = 3.0;
  double min_sigma_m = 0.05;  // floor of an observation's position sigma
  // An object takes part in decisions once its velocity sigma (per axis) is below this.
  double pedestrian_ready_sigma_mps = 0.5;
  double vehicle_ready_sigma_mps = 1.0;
  // Measured speed / heading of a vehicle report (OBU, CAM), one sigma.
  double reported_speed_sigma_mps = 0.3;
  double reported_heading_sigma_deg = 3.0;
};

struct EngineConfig {
  // --- Prediction -------------------------------------------------------------------------------
  double horizon_s = 8.0;          // how far ahead conflicts are looked for
  double step_s = 0.05;            // sampling of the predicted trajectories
  double p_enter = 0.5;            // a standing pedestrian with P(crossing) >= this starts to cross
  double p_cross_horizon_s = 1.5;  // which of the model's horizons is used (the nearest)
  double start_speed_mps = 1.4;    // walking speed of a pedestrian starting to cross
  double standing_speed_mps = 0.3;  // slower than this, a pedestrian is standing ...
  // ... and also while its velocity is not significantly non-zero: v' Cov(v)^-1 v below this
  // (chi-square, 2 degrees of freedom, 99 %), so position noise does not make it walk.
  double moving_chi2 = 9.21;
  // Off the road, the velocity component towards the nearest road / crosswalk counts only when
  // it exceeds this many sigmas (else the pedestrian is predicted along the kerb).
  double approach_sigmas = 2.0;
  double crosswalk_near_m = 2.0;  // a pedestrian this close to a crosswalk crosses along it
  double pedestrian_radius_m = 0.3;
  double vehicle_length_m = 4.5;
  double vehicle_width_m = 1.8;
  double lane_margin_m = 0.5;          // in a lane: |lateral| <= width/2 + this
  double lane_max_heading_deg = 45;    // and heading within this of the lane direction
  double min_vehicle_speed_mps = 0.5;  // slower: a stopped vehicle, no conflict
  double max_accel_mps2 = 3.0;         // estimated acceleration clamped to [-max_decel, max_accel]
  double max_decel_mps2 = 9.0;
  // The estimated along-track acceleration is used only when |a| >= accel_deadband_mps2 and
  // >= accel_sigmas times its sigma (noise must not brake or speed up a cruising vehicle).
  double accel_deadband_mps2 = 0.3;
  double accel_sigmas = 2.0;
  double max_accel_duration_s = 3.0;  // a positive acceleration is extrapolated this long at most

  // --- Lane graph: multi-hypothesis vehicles (docs/WARNINGS.md, "Turns and signals") -------------
  // Comfortable curve speed v_c = sqrt(lateral_accel R) for a curve of radius R (~3 m/s^2:
  // drivers' comfortable lateral acceleration in urban turns).
  double lateral_accel_mps2 = 3.0;
  // A route's curve speeds are reachable when they need at most turn_decel_mps2 from now (own:
  // an ordinary turn approach); the turn is implausible from turn_decel_max_mps2 on (AASHTO's
  // 3.4 m/s^2, which 90 % of drivers exceed only when braking for an unexpected object), the
  // likelihood linear in between. The prediction along a turn brakes at turn_decel_mps2.
  double turn_decel_mps2 = 2.5;
  double turn_decel_max_mps2 = 3.4;
  double implausible_likelihood = 0.02;  // likelihood factor of an implausible hypothesis
  double curve_probe_m = 3.0;     // local radius of a centre-line from points this far either side
  double maneuver_turn_deg = 30;  // a route turning by this much is a left / right turn
  double maneuver_p_min = 0.1;    // vehicle hypotheses below this probability are not assessed
  // Direction indicator (when reported): P(indicator on | turning that way), P(on | not).
  double indicator_hit = 0.75;
  double indicator_false = 0.02;
  double yaw_rate_min_dps = 5;    // a yaw rate above this (at >= 2 m/s) says which way it turns
  double yaw_rate_factor = 3;     // ... multiplying the agreeing hypotheses' likelihood by this
  double decel_turn_factor = 2;   // a decelerating vehicle (significant a < 0): turning x this
  double lateral_offset_m = 0.5;  // an offset this far to one side of the lane centre ...
  double lateral_offset_factor = 1.5;  // ... favours the turns to that side by this
  // --- Signals
  // ------------------------------------------------------------------------------------ Facing
  // red, a vehicle stops when it can: v t_r + v^2 / (2 a) fits before the stop line (ITE kinematic
  // values 1.0 s, 10 ft/s^2), or its own deceleration already stops it there; else it is a
  // red-light runner.
  double signal_reaction_s = 1.0;
  double signal_decel_mps2 = 3.0;
  double p_enter_red = 0.8;   // a pedestrian at a red pedestrian signal starts only from this P
  double walk_start_s = 3.2;  // after its walk turns green a waiting pedestrian is assumed to start

  // --- Decision ---------------------------------------------------------------------------------
  double sep_m = 0.5;              // footprints closer than this: conflict
  double stop_margin_m = 1.0;      // a vehicle predicted to stop closer than this: conflict
  double pet_serious_s = 1.0;      // PET below this: conflict
  double pet_clear_s = 2.0;        // an issued conflict clears once PET exceeds this
  double sep_clear_m = 1.0;        // ... and the predicted gap exceeds this
  bool pedestrian_on_road = true;  // the conflict point must be on a road / crosswalk (if any)

  // --- Levels (by the vehicle's time to the conflict) -------------------------------------------
  double t_react_s = 1.5;  // warning: T_warn(v) = t_react + v / (2 a) + t_latency
  double decel_mps2 = 3.4;
  double t_latency_s = 0.3;
  double imminent_delay_s = 1.2;  // imminent: T_imm(v) = delay + v / (2 a_imm)
  double imminent_decel_mps2 = 4.0;
  double advisory_s = 6.0;  // advisory: up to this

  // --- Hysteresis and issuing -------------------------------------------------------------------
  int onset_ticks = 2;               // consecutive ticks with a conflict before it is issued
  double level_down_margin_s = 0.3;  // a level is left once the time is this far past it ...
  double level_down_hold_s = 0.5;    // ... for this long
  double clear_hold_s = 0.5;         // a conflict is cancelled once clear for this long
  double reissue_hz = 10;            // updates of an active conflict per second
  double lost_after_s = 1.0;         // an object not observed for this long is dropped

  FilterConfig filter;
  // Not a file key: the id of the first conflict (then +1 each). `p2cws serve` starts after the
  // largest id its conflict store holds, so ids stay unique across restarts (docs/ANALYTICS.md).
  uint64_t first_conflict_id = 1;
};

// Throws core::Error naming the parameter when a value is out of its range.
void ValidateEngineConfig(const EngineConfig& config, const std::string& where);

// Overrides the defaults with the keys present in `node` (a map, or null for all defaults),
// validates the result. `where` names the file and section for messages.
EngineConfig LoadEngineConfig(const YAML::Node& node, const std::string& where);

// T_warn(v) = t_react + v / (2 a) + t_latency (AASHTO reaction and deceleration; docs/WARNINGS.md).
double WarningTimeS(const EngineConfig& c, double speed_mps);
// T_imm(v) = 1.2 s + v / 8 (Euro NCAP AEB VRU simulated driver: 1.2 s delay, 4 m/s^2).
double ImminentTimeS(const EngineConfig& c, double speed_mps);

}  // namespace p2cws::warn
