// libFuzzer target for the OBU vehicle-report parser and validator (src/io/vehicle_report.h).
// Each input is split at '\n' into messages that go through one validator with an advancing
// receiver clock, so the stateful checks (order, jumps, rate, expiry, table cap) are exercised
// as well as the parser. Any crash, sanitizer report, exception or broken invariant is a bug.
// Built with clang (tests/fuzz/CMakeLists.txt); crashes found become cases in
// tests/io/test_vehicle_report.cpp and inputs in corpus/vehicle_report/.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "io/vehicle_report.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace p2cws::io;
  VehicleReportConfig config;
  config.max_vehicles = 8;
  config.reference = p2cws::core::GeoPosition{48.137154, 11.576124, 0};
  VehicleReportValidator validator(config);
  std::string_view all(reinterpret_cast<const char*>(data), size);
  double now_s = 0;
  while (!all.empty()) {
    const size_t nl = all.find('\n');
    const std::string_view msg = all.substr(0, nl);
    VehicleReport parsed;
    const ReportOutcome p = ParseVehicleReport(msg, config, &parsed);
    const ReportOutcome o = validator.Submit(msg, now_s);
    if (!p.accepted && o.accepted) std::abort();  // the validator accepted what parsing refused
    if (o.accepted && validator.NumVehicles() == 0) std::abort();
    if (validator.NumVehicles() > config.max_vehicles) std::abort();
    now_s += 0.05;
    if (nl == std::string_view::npos) break;
    all.remove_prefix(nl + 1);
  }
  const VehicleReportStats s = validator.Stats();
  if (s.accepted + s.Rejected() != s.received) std::abort();
  for (const VehicleReport& r : validator.Vehicles(now_s)) {
    if (r.id.empty() || r.speed_mps < 0 || r.speed_mps > config.max_speed_mps) std::abort();
  }
  return 0;
}
