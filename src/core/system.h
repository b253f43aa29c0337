// Clocks and process figures. Two clocks, never mixed: the monotonic clock for durations and
// latencies (SteadyMicros), the wall clock (UNIX time, what GNSS-timed V2X and OBU reports
// carry) for timestamps leaving the unit (UnixMicros / UnixMillis). Frame times on the source's
// own clock are core::Frame::t_us (core/types.h).
#pragma once

#include <cstdint>

namespace p2cws::core {

// Wall clock, microseconds / milliseconds since the UNIX epoch.
int64_t UnixMicros();
int64_t UnixMillis();
// Monotonic clock, microseconds (steady_clock's epoch).
int64_t SteadyMicros();

// Peak resident set size of this process, MiB.
double PeakRssMb();
// Resident set size of this process, bytes (from /proc/self/statm; 0 when unknown).
int64_t ResidentBytes();

}  // namespace p2cws::core
