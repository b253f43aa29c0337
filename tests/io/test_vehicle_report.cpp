// OBU vehicle reports: schema, domains, plausibility bounds at their hand-computed edges, the
// per-vehicle state (order, rate, expiry, table cap), the file reader and a flood.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>

#include "core/error.h"
#include "io/vehicle_report.h"

namespace p2cws::io {
namespace {

std::string Msg(const std::string& id, double t_s, double x, double y, double speed, double heading,
                const std::string& extra = "") {
  char buf[512];
  std::snprintf(
      buf, sizeof buf,
      R"({"id":%s,"t_s":%.6f,"x_m":%.6f,"y_m":%.6f,"speed_mps":%.6f,"heading_deg":%.6f%s})",
      id.c_str(), t_s, x, y, speed, heading, extra.c_str());
  return buf;
}

ReportOutcome Parse(const std::string& m, VehicleReport* r = nullptr,
                    const VehicleReportConfig& c = {}) {
  VehicleReport tmp;
  return ParseVehicleReport(m, c, r ? r : &tmp);
}

TEST(VehicleReportParse, MetresAndHeadingToVelocity) {
  VehicleReport r;
  auto o = Parse(Msg("\"obu-1\"", 3.5, 10, -4, 8, 90, R"(,"length_m":12,"width_m":2.5)"), &r);
  ASSERT_TRUE(o.accepted) << o.detail;
  EXPECT_EQ(r.id, "obu-1");
  EXPECT_DOUBLE_EQ(r.t_s, 3.5);
  EXPECT_DOUBLE_EQ(r.position_m.x, 10);
  EXPECT_DOUBLE_EQ(r.position_m.y, -4);
  // heading 90 = east: all speed on +x.
  EXPECT_NEAR(r.velocity_mps.x, 8, 1e-12);
  EXPECT_NEAR(r.velocity_mps.y, 0, 1e-12);
  EXPECT_TRUE(r.has_size);
  EXPECT_DOUBLE_EQ(r.length_m, 12);
  EXPECT_DOUBLE_EQ(r.width_m, 2.5);
  EXPECT_FALSE(o.unknown_keys);

  ASSERT_TRUE(Parse(Msg("17", 0, 0, 0, 5, 225), &r).accepted);
  EXPECT_EQ(r.id, "17");  // integer ids become their decimal text
  // 225 = south-west: (-5/sqrt2, -5/sqrt2).
  EXPECT_NEAR(r.velocity_mps.x, -5 / std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(r.velocity_mps.y, -5 / std::sqrt(2.0), 1e-9);
  EXPECT_FALSE(r.has_size);
  EXPECT_DOUBLE_EQ(r.length_m, 4.5);  // the documented default footprint
  ASSERT_TRUE(Parse(Msg("\"a\"", 0, 0, 0, 1, 360), &r).accepted);
  EXPECT_DOUBLE_EQ(r.heading_compass_deg, 0);  // 360 is north, stored as 0
}

TEST(VehicleReportParse, LatLonNeedsTheSiteReference) {
  const std::string m = R"({"id":"v","t_s":1,"lat":0.001,"lon":0.0,"speed_mps":0,"heading_deg":0})";
  auto o = Parse(m);
  EXPECT_FALSE(o.accepted);
  EXPECT_EQ(o.reason, ReportReject::kNoReference);

  VehicleReportConfig c;
  c.reference = core::GeoPosition{0, 0, 0};
  VehicleReport r;
  o = Parse(m, &r, c);
  ASSERT_TRUE(o.accepted) << o.detail;
  // 0.001 deg of latitude at the equator: a (1 - e^2) * pi / 180 * 0.001 = 110.574 m north.
  EXPECT_NEAR(r.position_m.y, 110.574, 0.01);
  EXPECT_NEAR(r.position_m.x, 0, 1e-6);
  EXPECT_TRUE(r.from_geo);
  EXPECT_EQ(
      Parse(R"({"id":"v","t_s":1,"lat":91,"lon":0,"speed_mps":0,"heading_deg":0})", &r, c).reason,
      ReportReject::kBadValue);
}

TEST(VehicleReportParse, SchemaErrorsNameTheKey) {
  struct Case {
    std::string msg;
    ReportReject why;
    std::string detail_has;
  };
  const std::vector<Case> cases = {
      {"{", ReportReject::kNotJson, "JSON"},
      {"", ReportReject::kNotJson, "JSON"},
      {"[1,2]", ReportReject::kNotObject, "array"},
      {R"({"t_s":1,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})", ReportReject::kMissingKey,
       "'id'"},
      {R"({"id":1,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})", ReportReject::kMissingKey,
       "'t_s'"},
      {R"({"id":1,"t_s":0,"x_m":0,"speed_mps":0,"heading_deg":0})", ReportReject::kMissingKey,
       "'y_m'"},
      {R"({"id":1,"t_s":0,"speed_mps":0,"heading_deg":0})", ReportReject::kMissingKey, "position"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"heading_deg":0})", ReportReject::kMissingKey,
       "'speed_mps'"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"speed_mps":0})", ReportReject::kMissingKey,
       "'heading_deg'"},
      {R"({"id":1.5,"t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kWrongType, "'id'"},
      {R"({"id":true,"t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kWrongType, "'id'"},
      {R"({"id":1,"t_s":"0","x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kWrongType, "'t_s' must be a number, got string"},
      {R"({"id":1,"t_s":0,"x_m":null,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kWrongType, "'x_m'"},
      {R"({"id":"","t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kBadValue, "'id'"},
      {R"({"id":"a\nb","t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kBadValue, "printable"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"lat":1,"lon":1,"speed_mps":0,"heading_deg":0})",
       ReportReject::kBadValue, "both"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"speed_mps":-0.1,"heading_deg":0})",
       ReportReject::kBadValue, "negative"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":360.5})",
       ReportReject::kBadValue, "'heading_deg'"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0,"length_m":0})",
       ReportReject::kBadValue, "'length_m'"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0,"width_m":5.1})",
       ReportReject::kBadValue, "'width_m'"},
      // nlohmann rejects a number that overflows a double as invalid JSON.
      {R"({"id":1,"t_s":1e999,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})",
       ReportReject::kNotJson, "JSON"},
      {R"({"id":1,"t_s":0,"x_m":0,"y_m":0,"speed_mps":70.01,"heading_deg":0})",
       ReportReject::kSpeedImplausible, "70"},
      {R"({"id":1,"t_s":0,"x_m":600,"y_m":800.1,"speed_mps":0,"heading_deg":0})",
       ReportReject::kOutsideArea, "1e+03"},
  };
  for (const auto& c : cases) {
    const auto o = Parse(c.msg);
    EXPECT_FALSE(o.accepted) << c.msg;
    EXPECT_EQ(o.reason, c.why) << c.msg << " -> " << ReportRejectName(o.reason) << ": " << o.detail;
    EXPECT_NE(o.detail.find(c.detail_has), std::string::npos) << c.msg << " -> " << o.detail;
  }
  // Exactly at the bounds is accepted: 70 m/s, 1000 m (600-800-1000 triangle).
  EXPECT_TRUE(
      Parse(R"({"id":1,"t_s":0,"x_m":600,"y_m":800,"speed_mps":70,"heading_deg":0})").accepted);
}

TEST(VehicleReportParse, SizeCapAndUnknownKeys) {
  std::string big = Msg("1", 0, 0, 0, 0, 0);
  big.insert(big.size() - 1, ",\"pad\":\"" + std::string(5000, 'x') + "\"");
  auto o = Parse(big);
  EXPECT_EQ(o.reason, ReportReject::kTooLarge);
  EXPECT_NE(o.detail.find("limit 4096"), std::string::npos) << o.detail;
  o = Parse(Msg("1", 0, 0, 0, 0, 0, R"(,"vendor":{"fw":"2.1"})"));
  EXPECT_TRUE(o.accepted);
  EXPECT_TRUE(o.unknown_keys);
  VehicleReportValidator v({});
  v.Submit(Msg("1", 0, 0, 0, 0, 0, R"(,"vendor":1)"), 0);
  EXPECT_EQ(v.Stats().with_unknown_keys, 1);
  EXPECT_EQ(v.Stats().accepted, 1);
}

TEST(VehicleReportParse, TheOptionalIndicator) {
  VehicleReport r;
  ASSERT_TRUE(Parse(Msg("1", 0, 0, 0, 5, 90), &r).accepted);
  EXPECT_FALSE(r.indicator);  // not reported
  for (const auto& [text, want] :
       {std::pair{"left", core::Indicator::kLeft}, std::pair{"right", core::Indicator::kRight},
        std::pair{"none", core::Indicator::kNone}}) {
    const ReportOutcome o =
        Parse(Msg("1", 0, 0, 0, 5, 90, std::string(R"(,"indicator":")") + text + "\""), &r);
    ASSERT_TRUE(o.accepted) << o.detail;
    EXPECT_FALSE(o.unknown_keys);  // a key of the format, not a vendor's
    ASSERT_TRUE(r.indicator);
    EXPECT_EQ(*r.indicator, want) << text;
  }
  ReportOutcome o = Parse(Msg("1", 0, 0, 0, 5, 90, R"(,"indicator":"Left")"));
  EXPECT_EQ(o.reason, ReportReject::kBadValue);
  EXPECT_EQ(o.detail, R"('indicator' 'Left' is not "left", "right" or "none")");
  o = Parse(Msg("1", 0, 0, 0, 5, 90, R"(,"indicator":1)"));
  EXPECT_EQ(o.reason, ReportReject::kWrongType);
  EXPECT_EQ(o.detail, R"('indicator' must be a string ("left", "right" or "none"), got number)");
  o = Parse(Msg("1", 0, 0, 0, 5, 90, R"(,"indicator":null)"));
  EXPECT_EQ(o.reason, ReportReject::kWrongType);
  // A long or unprintable value is not echoed.
  o = Parse(Msg("1", 0, 0, 0, 5, 90, R"(,"indicator":"left\u0007")"));
  EXPECT_EQ(o.reason, ReportReject::kBadValue);
  EXPECT_EQ(o.detail, R"('indicator' is not "left", "right" or "none")");
}

TEST(VehicleReportFile, ABadIndicatorIsNamedWithFileLineAndKey) {
  const std::string path = ::testing::TempDir() + "/indicator.jsonl";
  {
    std::ofstream f(path);
    f << Msg("1", 0.0, 0, 0, 5, 90, R"(,"indicator":"left")") << "\n"
      << Msg("1", 0.1, 0.5, 0, 5, 90, R"(,"indicator":"hazard")") << "\n"
      << Msg("1", 0.2, 1.0, 0, 5, 90) << "\n";
  }
  const auto log = ReadVehicleReportFile(path, {});
  ASSERT_EQ(log.reports.size(), 2u);
  ASSERT_TRUE(log.reports[0].indicator);
  EXPECT_EQ(*log.reports[0].indicator, core::Indicator::kLeft);
  EXPECT_FALSE(log.reports[1].indicator);
  ASSERT_EQ(log.errors.size(), 1u);
  EXPECT_EQ(log.errors[0],
            path + R"(:2: bad_value: 'indicator' 'hazard' is not "left", "right" or "none")");
  // The validator keeps it with the report.
  VehicleReportValidator v({});
  ASSERT_TRUE(v.Submit(log.reports[0], 0.0).accepted);
  ASSERT_EQ(v.Vehicles(0.0).size(), 1u);
  EXPECT_EQ(v.Vehicles(0.0)[0].indicator, core::Indicator::kLeft);
}

TEST(VehicleReportValidator, TimeWindow) {
  VehicleReportValidator v({});
  // now = 10: stale beyond 2 s, future beyond 0.1 s.
  EXPECT_EQ(v.Submit(Msg("1", 7.99, 0, 0, 0, 0), 10).reason, ReportReject::kStale);
  EXPECT_TRUE(v.Submit(Msg("2", 8.01, 0, 0, 0, 0), 10).accepted);
  EXPECT_EQ(v.Submit(Msg("3", 10.11, 0, 0, 0, 0), 10).reason, ReportReject::kFuture);
  EXPECT_TRUE(v.Submit(Msg("4", 10.09, 0, 0, 0, 0), 10).accepted);
  const auto s = v.Stats();
  EXPECT_EQ(s.received, 4);
  EXPECT_EQ(s.accepted, 2);
  EXPECT_EQ(s.rejected[static_cast<int>(ReportReject::kStale)], 1);
  EXPECT_EQ(s.rejected[static_cast<int>(ReportReject::kFuture)], 1);
}

TEST(VehicleReportValidator, OrderAccelerationAndJumpAtTheirBounds) {
  VehicleReportValidator v({});
  ASSERT_TRUE(v.Submit(Msg("1", 1.0, 0, 0, 10, 90), 1.0).accepted);
  // Same or older sender time: replay / duplicate.
  EXPECT_EQ(v.Submit(Msg("1", 1.0, 0, 0, 10, 90), 1.0).reason, ReportReject::kOutOfOrder);
  // dt 0.1 s: speed may change by 10 * 0.1 + 1 = 2 m/s.
  EXPECT_EQ(v.Submit(Msg("1", 1.1, 1, 0, 12.2, 90), 1.1).reason, ReportReject::kAccelImplausible);
  // Reach = 10 * 0.1 + 0.5 * 10 * 0.01 + 3 = 4.05 m: 5 m is a jump, 4 m is not.
  EXPECT_EQ(v.Submit(Msg("1", 1.1, 5, 0, 10, 90), 1.1).reason, ReportReject::kJumpImplausible);
  EXPECT_TRUE(v.Submit(Msg("1", 1.1, 4, 0, 11.9, 90), 1.1).accepted);
  const auto veh = v.Vehicles(1.1);
  ASSERT_EQ(veh.size(), 1u);
  EXPECT_DOUBLE_EQ(veh[0].position_m.x, 4);  // the rejected reports did not move it
  EXPECT_DOUBLE_EQ(veh[0].received_s, 1.1);
}

TEST(VehicleReportValidator, RateLimitIsATokenBucketOnTheReceiverClock) {
  VehicleReportValidator v({});  // 20 Hz, burst 5
  int ok = 0, limited = 0;
  for (int i = 0; i < 10; ++i) {
    const auto o = v.Submit(Msg("1", 1.0 + 0.001 * i, 0, 0, 0, 0), 1.0);
    ok += o.accepted;
    limited += !o.accepted && o.reason == ReportReject::kRateLimited;
  }
  EXPECT_EQ(ok, 5);
  EXPECT_EQ(limited, 5);
  // 50 ms later one token is back (20 Hz), not two.
  EXPECT_TRUE(v.Submit(Msg("1", 1.05, 0, 0, 0, 0), 1.05).accepted);
  EXPECT_EQ(v.Submit(Msg("1", 1.051, 0, 0, 0, 0), 1.05).reason, ReportReject::kRateLimited);
  // Another vehicle has its own bucket.
  EXPECT_TRUE(v.Submit(Msg("2", 1.05, 0, 0, 0, 0), 1.05).accepted);
}

TEST(VehicleReportValidator, ExpiryTableCapAndPseudonyms) {
  VehicleReportConfig c;
  c.max_vehicles = 3;
  VehicleReportValidator v(c);
  for (int id = 1; id <= 3; ++id)
    ASSERT_TRUE(v.Submit(Msg(std::to_string(id), 0, 0, 0, 0, 0), 0).accepted);
  EXPECT_EQ(v.Submit(Msg("4", 0, 0, 0, 0, 0), 0).reason, ReportReject::kTableFull);
  ASSERT_TRUE(v.Submit(Msg("1", 1.0, 0, 0, 0, 0), 1.0).accepted);
  EXPECT_EQ(v.Vehicles(1.5).size(), 3u);  // 2 and 3 silent 1.5 s: not yet expired (> 1.5)
  const auto left = v.Vehicles(1.6);
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(left[0].id, "1");
  EXPECT_EQ(v.Stats().expired, 2);
  // A report built in code with NaN is refused, not stored.
  VehicleReport nan_report;
  nan_report.id = "n";
  nan_report.t_s = 1.6;
  nan_report.position_m.x = std::nan("");
  EXPECT_EQ(v.Submit(nan_report, 1.6).reason, ReportReject::kNotFinite);
  // A pseudonym change: the new id is a new vehicle at once, the old one expires later.
  EXPECT_TRUE(v.Submit(Msg("\"1b\"", 1.6, 0.5, 0, 0, 0), 1.6).accepted);
  EXPECT_EQ(v.NumVehicles(), 2u);
  // A vehicle stuck on implausible reports recovers once its old state expires.
  ASSERT_TRUE(v.Submit(Msg("9", 2.0, 0, 0, 0, 0), 2.0).accepted);
  EXPECT_EQ(v.Submit(Msg("9", 2.5, 100, 0, 0, 0), 2.5).reason, ReportReject::kJumpImplausible);
  EXPECT_TRUE(v.Submit(Msg("9", 3.6, 100, 0, 0, 0), 3.6).accepted);
}

TEST(VehicleReportValidator, ConfigErrorsNameTheKey) {
  VehicleReportConfig c;
  c.max_speed_mps = 0;
  try {
    VehicleReportValidator v(c);
    FAIL() << "no error";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("max_speed_mps"), std::string::npos) << e.what();
  }
}

TEST(VehicleReportFile, BadLinesNamedRestKept) {
  const std::string path = ::testing::TempDir() + "/reports.jsonl";
  {
    std::ofstream f(path);
    f << Msg("1", 0.0, 0, 0, 5, 90) << "\n"
      << R"({"id":1,"t_s":0.1,"x_m":0.5,"y_m":0,"heading_deg":90})"
      << "\n"
      << "\n"
      << Msg("1", 0.2, 1.0, 0, 5, 90) << "\r\n"
      << "not json\n"
      << Msg("2", 0.1, 3, 3, 0, 0) << "\n";
  }
  const auto log = ReadVehicleReportFile(path, {});
  ASSERT_EQ(log.reports.size(), 3u);
  EXPECT_EQ(log.lines, (std::vector<int>{1, 4, 6}));
  ASSERT_EQ(log.errors.size(), 2u);
  EXPECT_EQ(log.errors[0], path + ":2: missing_key: missing key 'speed_mps'");
  EXPECT_EQ(log.errors[1], path + ":5: not_json: not valid JSON");
  EXPECT_THROW(ReadVehicleReportFile(path + ".absent", {}), core::Error);

  // Replay in sender time: by t = 0.1 the reports at 0.0 and 0.1 are in.
  VehicleReportReplay replay(log);
  VehicleReportValidator v({});
  EXPECT_EQ(replay.FeedUntil(0.1, &v), 2u);
  EXPECT_EQ(v.NumVehicles(), 2u);
  EXPECT_EQ(replay.FeedUntil(0.15, &v), 0u);
  EXPECT_EQ(replay.FeedUntil(0.3, &v), 1u);
  EXPECT_TRUE(replay.Done());
  EXPECT_DOUBLE_EQ(v.Vehicles(0.3)[0].position_m.x, 1.0);
}

// 1000 messages/s for 10 s of simulated time: 5 honest vehicles at 10 Hz among malformed
// messages, implausible ones, replays and a fresh-id flood. Nothing crashes, the table stays
// within its cap, the counters add up, and every honest report is accepted.
TEST(VehicleReportValidator, Flood) {
  VehicleReportConfig c;
  c.max_vehicles = 64;
  VehicleReportValidator v(c);
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> byte(0, 255);
  int64_t honest_sent = 0, honest_accepted = 0;
  size_t max_table = 0;
  const int kRateHz = 1000, kSeconds = 10;
  for (int k = 0; k < kRateHz * kSeconds; ++k) {
    const double now = static_cast<double>(k) / kRateHz;
    if (k % 100 < 5) {  // honest vehicle k%100 every 100 ms, driving east at 10 m/s
      const int id = k % 100;
      honest_accepted +=
          v.Submit(Msg("\"car" + std::to_string(id) + "\"", now, -50 + 10 * now, 3.0 * id, 10, 90),
                   now)
              .accepted;
      ++honest_sent;
      continue;
    }
    std::string m;
    switch (k % 7) {
      case 0: {  // random bytes
        m.resize(1 + byte(rng) % 64);
        for (char& ch : m) ch = static_cast<char>(byte(rng));
        break;
      }
      case 1:  // fresh ids (pseudonym flood)
        m = Msg(std::to_string(100000 + k), now, 0, 0, 0, 0);
        break;
      case 2:  // an honest vehicle's id with a teleport
        m = Msg("\"car1\"", now, 900, 0, 10, 90);
        break;
      case 3:  // replay of an old honest message
        m = Msg("\"car2\"", now - 1.0, -50 + 10 * (now - 1.0), 6, 10, 90);
        break;
      case 4:  // truncated JSON
        m = Msg("7", now, 0, 0, 0, 0).substr(0, 20 + byte(rng) % 40);
        break;
      case 5:  // oversized
        m = std::string(5000, '{');
        break;
      default:  // implausible speed, NaN-like overflow
        m = (k % 2) ? Msg("8", now, 0, 0, 300, 0)
                    : R"({"id":8,"t_s":1e400,"x_m":0,"y_m":0,"speed_mps":0,"heading_deg":0})";
    }
    v.Submit(m, now);
    max_table = std::max(max_table, v.NumVehicles());
  }
  const auto s = v.Stats();
  EXPECT_EQ(s.received, kRateHz * kSeconds);
  EXPECT_EQ(s.accepted + s.Rejected(), s.received);
  EXPECT_LE(max_table, c.max_vehicles);
  EXPECT_GT(s.rejected[static_cast<int>(ReportReject::kTableFull)], 0);
  // Every honest vehicle is live at the end with its last report.
  const auto veh = v.Vehicles(kSeconds - 0.001);
  int honest = 0;
  for (const auto& r : veh) {
    if (r.id.rfind("car", 0) != 0) continue;
    ++honest;
    EXPECT_NEAR(r.t_s, 9.9 + 0.001 * std::stoi(r.id.substr(3)), 1e-6) << r.id;
  }
  EXPECT_EQ(honest, 5);
  // Every honest message accepted: the teleports and replays under car1 / car2's ids are
  // rejected without costing those vehicles their rate.
  EXPECT_EQ(honest_sent, 500);
  EXPECT_EQ(honest_accepted, honest_sent);
}

}  // namespace
}  // namespace p2cws::io
