// The collector's boundary by hand: a record the RSU publishes (analytics::ToJson) passes
// unchanged; each schema violation gets its reason; hostile text is accepted verbatim (it is
// bound, never spliced). Also the URI redaction and the ?N -> $N placeholder rewrite.
#include <gtest/gtest.h>

#include "collect/pg_store.h"
#include "collect/record_check.h"
#include "report/load.h"

namespace p2cws::collect {
namespace {

analytics::ConflictRecord Sample() {
  analytics::ConflictRecord r;
  r.rsu_id = "rsu-a";
  r.camera = "main";
  r.conflict_id = 42;
  r.crosswalk_id = "cw1";
  r.maneuver = "left";
  r.pedestrian_id = 7;
  r.vehicle_id = 1000000017;
  r.vehicle_source = "fused";
  r.vehicle_class = "bus";
  r.start_unix_ms = 1767225600123;
  r.end_unix_ms = 1767225603456;
  r.max_level = core::Level::kImminent;
  r.min_ttc_s = 0.1 + 0.2;  // not a short decimal: must survive exactly
  r.pet_s = 1.25;
  r.min_distance_m = 0;
  r.p_cross_max = 1;
  r.point_x_m = -3.5;
  r.point_y_m = 12.0;
  return r;
}

std::string With(const std::string& key, const nlohmann::json& value) {
  nlohmann::json j = analytics::ToJson(Sample());
  j[key] = value;
  return j.dump();
}
std::string Without(const std::string& key) {
  nlohmann::json j = analytics::ToJson(Sample());
  j.erase(key);
  return j.dump();
}

TEST(CollectRecordCheck, TheRsusRecordPassesUnchanged) {
  const CheckedRecord c = CheckConflictRecord(analytics::ToJson(Sample()).dump());
  ASSERT_TRUE(c.record) << c.reason << ": " << c.detail;
  EXPECT_FALSE(c.unknown_keys);
  EXPECT_EQ(analytics::ToJson(*c.record), analytics::ToJson(Sample()));
  EXPECT_EQ(*c.record->min_ttc_s, 0.1 + 0.2);
  EXPECT_FALSE(c.record->lane_id);
  EXPECT_FALSE(c.record->clip);
}

TEST(CollectRecordCheck, EachViolationHasItsReason) {
  struct Case {
    std::string payload, reason, detail_part;
  };
  const std::vector<Case> cases = {
      {"{\"conflict_id\": 1,", "not_json", ""},
      {"\xff\xfe", "not_json", ""},
      {"[1, 2]", "not_object", "array"},
      {Without("max_level"), "missing_key", "max_level"},
      {Without("clip"), "missing_key", "clip"},  // nullable, but required
      {With("conflict_id", "42"), "wrong_type", "conflict_id"},
      {With("conflict_id", 1.5), "wrong_type", "conflict_id"},
      {With("conflict_id", 0), "bad_value", "conflict_id"},
      {With("conflict_id", 18446744073709551615ull), "bad_value", "64-bit"},
      {With("rsu_id", ""), "bad_value", "rsu_id"},
      {With("rsu_id", nullptr), "wrong_type", "rsu_id"},
      {With("camera", "main cam"), "bad_value", "camera"},
      {With("max_level", "severe"), "bad_value", "max_level"},
      {With("maneuver", "u-turn"), "bad_value", "maneuver"},
      {With("vehicle_source", 3), "wrong_type", "vehicle_source"},
      {With("vehicle_class", "tram"), "bad_value", "vehicle_class"},
      {With("p_cross_max", 1.5), "bad_value", "p_cross_max"},
      {With("pet_s", -0.1), "bad_value", "pet_s"},
      {With("min_ttc_s", "1"), "wrong_type", "min_ttc_s"},
      {With("crosswalk_id", 5), "wrong_type", "crosswalk_id"},
      {With("lane_id", std::string("a\0b", 3)), "bad_value", "NUL"},
      {std::string(64 * 1024 + 1, ' '), "too_large", "65537"},
  };
  for (const auto& c : cases) {
    const CheckedRecord r = CheckConflictRecord(c.payload);
    EXPECT_FALSE(r.record) << c.payload.substr(0, 80);
    EXPECT_EQ(r.reason, c.reason) << c.payload.substr(0, 80) << " -> " << r.detail;
    EXPECT_NE(r.detail.find(c.detail_part), std::string::npos) << r.detail;
  }
}

TEST(CollectRecordCheck, HostileTextIsAcceptedVerbatimAndUnknownKeysFlagged) {
  const std::string evil = "x'); DROP TABLE conflicts; --";
  CheckedRecord r = CheckConflictRecord(With("rsu_id", evil));
  ASSERT_TRUE(r.record);
  EXPECT_EQ(r.record->rsu_id, evil);
  r = CheckConflictRecord(With("firmware", "2.1"));
  ASSERT_TRUE(r.record);
  EXPECT_TRUE(r.unknown_keys);
  // Exactly at the limit passes the size check (and then is judged as JSON).
  RecordCheckConfig small;
  small.max_payload_bytes = analytics::ToJson(Sample()).dump().size();
  EXPECT_TRUE(CheckConflictRecord(analytics::ToJson(Sample()).dump(), small).record);
}

TEST(CollectRecordCheck, UrisAreRedactedAndPlaceholdersRewritten) {
  EXPECT_EQ(RedactUri("postgresql://collect:s3cret@db.city/p2cws"),
            "postgresql://collect:***@db.city/p2cws");
  EXPECT_EQ(RedactUri("host=db password=s3cret dbname=p2cws"), "host=db password=*** dbname=p2cws");
  EXPECT_EQ(RedactUri("postgresql://collect@db.city/p2cws"), "postgresql://collect@db.city/p2cws");
  EXPECT_EQ(report::PostgreSQLQuery("a >= ?1 AND a < ?2 AND b = '?'"),
            "a >= $1 AND a < $2 AND b = '?'");
  EXPECT_NE(report::PostgreSQLQuery(report::kConflictsQuery).find("start_unix_ms < $2"),
            std::string::npos);
}

}  // namespace
}  // namespace p2cws::collect
