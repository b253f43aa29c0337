// PCNC CSV reader/writer and the F_t assembly of Table II.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "features/feature_vector.h"
#include "features/pcnc_csv.h"

namespace p2cws::features {
namespace {

namespace fs = std::filesystem;

std::string Header() {
  std::string h = ",video,ped_id,frame";
  for (int i = 0; i < kNumFeatureColumns; ++i) h += "," + FeatureColumnName(i);
  return h + ",crossing";
}

// One data row: pose values 0.01*k, then the given scalars (as text, may be empty).
std::string Row(int index, int frame, const std::string& scalars, int crossing,
                const std::string& video = "41", const std::string& ped = "7") {
  std::string r = std::to_string(index) + "," + video + "," + ped + "," + std::to_string(frame);
  for (int k = 0; k < kNumPoseValues; ++k) r += "," + std::to_string(0.01 * k);
  return r + "," + scalars + "," + std::to_string(crossing);
}

class PcncCsvTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("p2cws_features_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    std::string p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  // Expects ReadPcncCsv to throw a core::Error whose message contains every `parts`.
  void ExpectError(const std::string& path, std::initializer_list<std::string> parts) {
    try {
      ReadPcncCsv(path);
      FAIL() << "no error for " << path;
    } catch (const core::Error& e) {
      const std::string msg = e.what();
      for (const auto& p : parts) EXPECT_NE(msg.find(p), std::string::npos) << msg;
    }
  }
  fs::path dir_;
};

TEST_F(PcncCsvTest, ReadsValuesAndMissingCells) {
  const std::string p =
      Write("a.csv", Header() + "\n" + Row(0, 3, "1,0.2,0.5,,0.1,0.3,,12", 0) + "\n" +
                         Row(1, 4, "0,0.25,0.5,1.5,0.1,0.3,0.2,6", 1) + "\r\n");
  auto tracks = ReadPcncCsv(p);
  ASSERT_EQ(tracks.size(), 1u);
  const auto& t = tracks[0];
  EXPECT_EQ(t.video, "41");
  EXPECT_EQ(t.ped_id, "7");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].frame, 3);
  EXPECT_FLOAT_EQ(t.rows[0].values[5], 0.05f);
  EXPECT_FLOAT_EQ(t.rows[0].values[kColNGroup], 1.f);
  EXPECT_TRUE(std::isnan(t.rows[0].values[kColVAngle]));
  EXPECT_TRUE(std::isnan(t.rows[0].values[kColEAngle]));
  EXPECT_FLOAT_EQ(t.rows[0].values[kColELoc], 12.f);
  EXPECT_EQ(t.rows[1].crossing, 1);
  EXPECT_FLOAT_EQ(t.rows[1].values[kColVAngle], 1.5f);
  EXPECT_EQ(t.SpanFrames(), 2);
}

TEST_F(PcncCsvTest, WriteReadRoundTripIsExact) {
  PcncTrack t{"", "V9", "P3", {}};
  for (int i = 0; i < 5; ++i) {
    PcncRow r;
    r.frame = 10 + 2 * i;
    for (int k = 0; k < kNumFeatureColumns; ++k) r.values[k] = std::sin(0.37f * k + i) / 3.f;
    r.values[kColVAngle] = i % 2 ? NAN : 1.f / 3.f;
    r.crossing = i >= 3;
    t.rows.push_back(r);
  }
  const std::string p = (dir_ / "rt.csv").string();
  WritePcncCsv(p, {t});
  auto back = ReadPcncCsv(p);
  ASSERT_EQ(back.size(), 1u);
  ASSERT_EQ(back[0].rows.size(), t.rows.size());
  for (size_t i = 0; i < t.rows.size(); ++i) {
    EXPECT_EQ(back[0].rows[i].frame, t.rows[i].frame);
    EXPECT_EQ(back[0].rows[i].crossing, t.rows[i].crossing);
    for (int k = 0; k < kNumFeatureColumns; ++k) {
      const float a = t.rows[i].values[k], b = back[0].rows[i].values[k];
      if (std::isnan(a))
        EXPECT_TRUE(std::isnan(b));
      else
        EXPECT_EQ(a, b) << "row " << i << " col " << FeatureColumnName(k);  // bit exact
    }
  }
}

TEST_F(PcncCsvTest, SplitsTracksByPedestrian) {
  const std::string p =
      Write("two.csv", Header() + "\n" + Row(0, 1, "0,0,0,0,0,0,0,6", 0, "5", "1") + "\n" +
                           Row(1, 2, "0,0,0,0,0,0,0,6", 0, "5", "1") + "\n" +
                           Row(2, 0, "0,0,0,0,0,0,0,6", 1, "5", "2") + "\n");
  auto tracks = ReadPcncCsv(p);
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(tracks[0].rows.size(), 2u);
  EXPECT_EQ(tracks[1].ped_id, "2");
  EXPECT_EQ(tracks[1].rows[0].frame, 0);  // a new track may restart the frame count
}

TEST_F(PcncCsvTest, MissingColumnNamesFileAndColumn) {
  std::string h = Header();
  h.replace(h.find(",e_loc"), 6, "");
  const std::string p = Write("nocol.csv", h + "\n");
  ExpectError(p, {"nocol.csv", "line 1", "e_loc"});
}

TEST_F(PcncCsvTest, TextInNumericCellNamesLineAndColumn) {
  const std::string p = Write("text.csv", Header() + "\n" + Row(0, 3, "0,0.2,0.5,,0.1,0.3,,12", 0) +
                                              "\n" + Row(1, 4, "0,0.2,abc,,0.1,0.3,,12", 0) + "\n");
  ExpectError(p, {"text.csv", "line 3", "'v_dist'", "'abc' is not a number"});
}

TEST_F(PcncCsvTest, RejectsBadStructure) {
  ExpectError(Write("fields.csv", Header() + "\n" + Row(0, 3, "0,0,0,0,0,0,0", 0) + "\n"),
              {"fields.csv", "line 2", "fields"});
  ExpectError(Write("back.csv", Header() + "\n" + Row(0, 5, "0,0,0,0,0,0,0,6", 0) + "\n" +
                                    Row(1, 5, "0,0,0,0,0,0,0,6", 0) + "\n"),
              {"back.csv", "line 3", "'frame'", "does not come after"});
  ExpectError(Write("cross.csv", Header() + "\n" + Row(0, 5, "0,0,0,0,0,0,0,6", 2) + "\n"),
              {"cross.csv", "line 2", "'crossing'", "0 or 1"});
  std::string bad_frame = Row(0, 5, "0,0,0,0,0,0,0,6", 0);
  bad_frame.replace(bad_frame.find(",7,5,"), 5, ",7,5.5,");
  ExpectError(Write("frame.csv", Header() + "\n" + bad_frame + "\n"),
              {"frame.csv", "line 2", "'frame'", "not an integer"});
  ExpectError(Write("empty.csv", ""), {"empty.csv", "empty"});
  EXPECT_THROW(ReadPcncCsv((dir_ / "absent.csv").string()), core::Error);
  EXPECT_THROW(ReadPcncDir((dir_ / "absent").string()), core::Error);
  EXPECT_THROW(ReadPcncDir(dir_.string()), core::Error);  // a folder without CSV
}

TEST(FeatureVector, AssemblesTableIIWithReferenceScaling) {
  PcncRow r;
  for (int k = 0; k < kNumFeatureColumns; ++k) r.values[k] = 0.5f;
  r.values[kColELoc] = 6.f;    // ADE20K "road"
  r.values[kColNGroup] = 2.f;  // raw count
  r.values[kColVAngle] = NAN;
  r.crossing = 1;
  FeatureConfig with;
  float f[kNumFeatureColumns + 1];
  ASSERT_EQ(FeatureDim(with), 51);
  AssembleFt(r, with, f);
  EXPECT_FLOAT_EQ(f[kColELoc], 6.f / 50.f);
  EXPECT_FLOAT_EQ(f[kColNGroup], 2.f);
  EXPECT_FLOAT_EQ(f[kColVAngle], 0.f);  // missing -> 0 like the reference's nan_to_num
  EXPECT_FLOAT_EQ(f[50], 1.f);          // the state, last
  FeatureConfig without;
  without.with_state = false;
  without.n_group_divisor = 10.f;  // Table II's factor
  without.missing_value = -1.f;
  ASSERT_EQ(FeatureDim(without), 50);
  AssembleFt(r, without, f);
  EXPECT_FLOAT_EQ(f[kColNGroup], 0.2f);
  EXPECT_FLOAT_EQ(f[kColVAngle], -1.f);
}

TEST(FeatureVector, OptionsBeyondThePaper) {
  PcncRow r;
  for (int k = 0; k < kNumFeatureColumns; ++k) r.values[k] = 0.25f;
  r.values[kColPSpeed] = 0.5f;
  r.values[kColELoc] = 11.f;  // sidewalk
  r.crossing = 1;
  FeatureConfig c;
  c.pose = false;
  c.location_onehot = true;
  ASSERT_EQ(FeatureDim(c), 7 + 6 + 1);
  float f[64];
  AssembleFt(r, c, f);
  EXPECT_FLOAT_EQ(f[0], 0.25f);                  // n_group
  EXPECT_FLOAT_EQ(f[1], 0.5f);                   // p_speed
  const float sidewalk[6] = {0, 0, 1, 0, 0, 0};  // none, road, sidewalk, person, car, other
  for (int i = 0; i < 6; ++i) EXPECT_EQ(f[7 + i], sidewalk[i]) << i;
  EXPECT_EQ(f[13], 1.f);      // state last
  r.values[kColELoc] = 93.f;  // an unlisted class -> "other"
  AssembleFt(r, c, f);
  EXPECT_EQ(f[12], 1.f);
  EXPECT_EQ(f[9], 0.f);
  // Leaving scalar columns out keeps the order of the rest.
  c.drop = {"n_group", "v_speed"};
  ASSERT_EQ(FeatureDim(c), 5 + 6 + 1);
  r.values[kColVDist] = 0.75f;
  AssembleFt(r, c, f);
  EXPECT_FLOAT_EQ(f[0], 0.5f);   // p_speed first now
  EXPECT_FLOAT_EQ(f[1], 0.75f);  // v_dist
  EXPECT_EQ(f[11], 1.f);         // state still last
  c.drop = {"e_loc"};
  EXPECT_EQ(FeatureDim(c), 7 + 1);
  EXPECT_NO_THROW(ValidateFeatureConfig(c));
  c.drop = {"pose_3_x"};
  EXPECT_THROW(ValidateFeatureConfig(c), core::Error);
  c.drop = {"speed"};
  EXPECT_THROW(ValidateFeatureConfig(c), core::Error);
}

TEST(FeatureVector, EncodesMeasurementsLikeTheReferenceExtractor) {
  PedestrianMeasurement m;
  m.frame = 12;
  m.group_size = 3;
  m.speed_mps = 1.5f;
  m.vehicle_distance_m = 10.f;
  m.v2p_cos = 0.25f;
  m.vehicle_speed_mps = 8.f;
  m.crosswalk_distance_m = 5.f;
  m.location_class = 11;
  m.crossing = 1;
  const PcncRow r = EncodePcncRow(m);
  EXPECT_EQ(r.frame, 12);
  EXPECT_FLOAT_EQ(r.values[kColNGroup], 3.f);
  EXPECT_FLOAT_EQ(r.values[kColPSpeed], 0.3f);          // 1.5 / 5
  EXPECT_NEAR(r.values[kColVDist], 0.36787944f, 1e-6);  // exp(-10 / 10)
  EXPECT_FLOAT_EQ(r.values[kColVAngle], 0.75f);         // 1 - cos
  EXPECT_FLOAT_EQ(r.values[kColVSpeed], 0.8f);          // 8 / 10
  EXPECT_NEAR(r.values[kColEDist], 0.60653066f, 1e-6);  // exp(-5 / 10)
  EXPECT_TRUE(std::isnan(r.values[kColEAngle]));        // no direction: missing
  EXPECT_FLOAT_EQ(r.values[kColELoc], 11.f);
  PedestrianMeasurement none;
  const PcncRow z = EncodePcncRow(none);
  EXPECT_EQ(z.values[kColVDist], 0.f);  // no vehicle: 0 / 0 / 0 as the released data
  EXPECT_EQ(z.values[kColVAngle], 0.f);
  EXPECT_EQ(z.values[kColELoc], -1.f);
}

TEST(PcncData, ReadsTheReleasedValidationSplit) {
  const std::string dir = core::DataDir() + "/pcnc/val";
  P2CWS_REQUIRE_SHARED(dir);
  const auto tracks = ReadPcncDir(dir);
  ASSERT_EQ(tracks.size(), 7u);
  size_t rows = 0, missing_v_angle = 0, missing_e_angle = 0, crossing = 0;
  for (const auto& t : tracks)
    for (const auto& r : t.rows) {
      ++rows;
      missing_v_angle += std::isnan(r.values[kColVAngle]);
      missing_e_angle += std::isnan(r.values[kColEAngle]);
      crossing += r.crossing;
    }
  EXPECT_EQ(rows, 1627u);
  EXPECT_EQ(missing_v_angle, 39u);
  EXPECT_EQ(missing_e_angle, 7u);
  EXPECT_EQ(crossing, 500u);
  EXPECT_EQ(tracks[0].source.substr(tracks[0].source.size() - 10), "V41_P1.csv");
}

}  // namespace
}  // namespace p2cws::features
