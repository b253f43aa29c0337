// `p2cws extract` end to end (the binary, as a user runs it): hand-computed PCNC rows from a
// hand-made track file, hand-checked rows of MOT15 TUD-Campus, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "features/pcnc_csv.h"

namespace p2cws::runner {
namespace {

const std::string kSrc = P2CWS_SOURCE_DIR;

struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::string Cell(size_t row, const std::string& col) const {
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == col) return rows.at(row).at(i);
    return "<no column " + col + ">";
  }
  double Num(size_t row, const std::string& col) const { return std::stod(Cell(row, col)); }
};

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.emplace_back("");
  return out;
}

Csv ReadCsv(const std::string& path) {
  Csv c;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) c.header = Split(line);
  while (std::getline(in, line)) c.rows.push_back(Split(line));
  return c;
}

TEST(Extract, HandComputedRowsFromTrackFiles) {
  const std::string out = ::testing::TempDir() + "/extract_hand.csv";
  const auto r = testing::RunP2cws(
      "extract --pedestrians " + kSrc + "/tests/fixtures/extract/pedestrians.txt --vehicles " +
          kSrc + "/tests/fixtures/extract/vehicles.txt --site " + kSrc +
          "/tests/fixtures/sites/pcnc-test.yaml --fps 30 --out " + out,
      true);
  ASSERT_EQ(r.status, 0) << r.out;
  const Csv c = ReadCsv(out);
  // PCNC's columns in PCNC's order, no crossing column without a label.
  ASSERT_EQ(c.header.size(), 4u + 50u);
  EXPECT_EQ(c.header[0], "");
  EXPECT_EQ(c.header[1], "video");
  EXPECT_EQ(c.header[4], "pose_0_x");
  EXPECT_EQ(c.header[53], "e_loc");
  ASSERT_EQ(c.rows.size(),
            4u);  // per track, in frame order: (f10, p1), (f11, p1), (f13, p1), (f11, p2)
  for (size_t i = 0; i < c.rows.size(); ++i) {
    EXPECT_EQ(c.rows[i].size(), c.header.size()) << i;
    EXPECT_EQ(c.Cell(i, ""), std::to_string(i));
    EXPECT_EQ(c.Cell(i, "video"), "pedestrians");
    EXPECT_EQ(c.Cell(i, "pose_7_y"), "");  // no video: no pose
  }
  // Row 0: MOT frame 11 -> frame 10, first row of track 1 (see tests/orientation/ and tests/eval/
  // test_pcnc_features.cpp for the derivations; boxes shifted to 0-based pixels first).
  EXPECT_EQ(c.Cell(0, "frame"), "10");
  EXPECT_EQ(c.Cell(0, "ped_id"), "1");
  EXPECT_EQ(c.Cell(0, "p_speed"), "0");
  EXPECT_EQ(c.Cell(0, "v_angle"), "");  // NaN as an empty cell, like PCNC
  EXPECT_EQ(c.Cell(0, "e_angle"), "");
  EXPECT_EQ(c.Cell(0, "v_dist"), "0.4790472655767794");  // shortest round-trip form
  EXPECT_EQ(c.Cell(0, "e_dist"), "0.9169674241486756");
  EXPECT_EQ(c.Cell(0, "n_group"), "0");
  EXPECT_EQ(c.Cell(0, "e_loc"), "6");
  EXPECT_EQ(c.Cell(1, "frame"), "11");
  EXPECT_NEAR(c.Num(1, "p_speed"), 0.51, 1e-15);
  EXPECT_NEAR(c.Num(1, "v_speed"), 0.6, 1e-15);
  EXPECT_NEAR(c.Num(1, "v_angle"), 1.6, 1e-15);
  EXPECT_NEAR(c.Num(1, "e_angle"), 1.6, 1e-15);
  EXPECT_EQ(c.Cell(1, "n_group"), "1");
  EXPECT_EQ(c.Cell(3, "ped_id"), "2");
  EXPECT_EQ(c.Cell(3, "frame"), "11");
  EXPECT_NEAR(c.Num(3, "v_dist"), 0.54002371055303033, 1e-15);
  EXPECT_EQ(c.Cell(2, "frame"), "13");
  EXPECT_NEAR(c.Num(2, "p_speed"), 0.52538032871046703, 1e-15);
  EXPECT_NEAR(c.Num(2, "v_angle"), 1.5547001962252289, 1e-15);
}

TEST(Extract, TudCampusRowsHandChecked) {
  const std::string gt = testing::SharedData("mot15/TUD-Campus/gt/gt.txt");
  P2CWS_REQUIRE_SHARED(gt);
  const std::string out = ::testing::TempDir() + "/extract_tud.csv";
  const auto r =
      testing::RunP2cws("extract --pedestrians " + gt + " --site " + kSrc +
                            "/tests/fixtures/sites/tud-campus.yaml --fps 25 --video-id tud "
                            "--out " +
                            out,
                        true);
  ASSERT_EQ(r.status, 0) << r.out;
  const Csv c = ReadCsv(out);
  // Every gt row becomes a row: TUD-Campus gt has 359 boxes over 71 frames.
  EXPECT_EQ(c.rows.size(), 359u);
  std::map<std::pair<std::string, std::string>, size_t> at;  // (frame, ped_id) -> row
  for (size_t i = 0; i < c.rows.size(); ++i) at[{c.Cell(i, "frame"), c.Cell(i, "ped_id")}] = i;
  // Hand-checked (Python, float64, from the formulas of docs/FEATURES.md): tracks 1 and 2 at
  // frames 0-2; site entrance p1 (50, 420), p2 (250, 440) -> "centre" (300, 860).
  struct Want {
    const char* frame;
    const char* id;
    double p_speed, e_dist, e_angle;
    int n_group, e_loc;
  };
  const Want want[] = {
      {"0", "1", 0, 0.64709214310563457, NAN, 5, 6},
      {"1", "1", 0.33778503399564458, 0.65404922104503793, 1.9929278168066742, 5, 6},
      {"1", "2", 0.7199453551912568, 0.58821768865381774, 0.004962809790010847, 5, 11},
      {"2", "2", 0.18421825500144534, 0.60046541765752792, 0.086698113923750708, 5, 11},
  };
  for (const auto& w : want) {
    ASSERT_TRUE(at.count({w.frame, w.id})) << w.frame << "/" << w.id;
    const size_t i = at[{w.frame, w.id}];
    EXPECT_NEAR(c.Num(i, "p_speed"), w.p_speed, 1e-15) << w.frame << "/" << w.id;
    EXPECT_NEAR(c.Num(i, "e_dist"), w.e_dist, 1e-15) << w.frame << "/" << w.id;
    if (std::isnan(w.e_angle))
      EXPECT_EQ(c.Cell(i, "e_angle"), "");
    else
      EXPECT_NEAR(c.Num(i, "e_angle"), w.e_angle, 1e-15);
    EXPECT_EQ(c.Cell(i, "n_group"), std::to_string(w.n_group));
    EXPECT_EQ(c.Cell(i, "e_loc"), std::to_string(w.e_loc));
    EXPECT_EQ(c.Cell(i, "v_dist"), "0");  // no vehicle file: 0, 0, 0
    EXPECT_EQ(c.Cell(i, "video"), "tud");
  }
}

// Boxes with decimals (the reference tracker's output) against a float64 implementation of the
// documented formulas (tests/runner/pcnc_reference.py, written from docs/FEATURES.md): equal to
// 1e-9 in every row and column. Boxes read as float32 differed by up to ~1e-4 here.
TEST(Extract, EqualsAFloat64ReferenceOnDecimalBoxes) {
  const std::string peds = testing::SharedData("mot15/TUD-Campus/reference-tracker/test.txt");
  const std::string vehs = testing::SharedData("mot15/TUD-Campus/gt/gt.txt");
  P2CWS_REQUIRE_SHARED(peds);
  P2CWS_REQUIRE_SHARED(vehs);
  const std::string out = ::testing::TempDir() + "/extract_f64.csv";
  const std::string ref = ::testing::TempDir() + "/extract_f64_ref.csv";
  const auto r =
      testing::RunP2cws("extract --pedestrians " + peds + " --vehicles " + vehs + " --site " +
                            kSrc + "/tests/fixtures/sites/tud-campus.yaml --fps 25 --out " + out,
                        true);
  ASSERT_EQ(r.status, 0) << r.out;
  const std::string cmd = "python3 " + kSrc + "/tests/runner/pcnc_reference.py " + peds + " " +
                          vehs + " 25 '50,420,250,440' " + ref;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const Csv ours = ReadCsv(out), want = ReadCsv(ref);
  ASSERT_EQ(ours.rows.size(), want.rows.size());
  std::map<std::pair<std::string, std::string>, size_t> at;
  for (size_t i = 0; i < ours.rows.size(); ++i)
    at[{ours.Cell(i, "frame"), ours.Cell(i, "ped_id")}] = i;
  int compared = 0;
  double worst = 0;
  for (size_t k = 0; k < want.rows.size(); ++k) {
    const auto key = std::make_pair(want.Cell(k, "frame"), want.Cell(k, "ped_id"));
    ASSERT_TRUE(at.count(key)) << key.first << "/" << key.second;
    const size_t i = at[key];
    for (const char* col :
         {"p_speed", "n_group", "v_dist", "v_angle", "v_speed", "e_dist", "e_angle"}) {
      const double w = want.Num(k, col);
      if (std::isnan(w)) {
        EXPECT_EQ(ours.Cell(i, col), "") << key.first << "/" << key.second << " " << col;
        continue;
      }
      const double o = ours.Num(i, col);
      worst = std::max(worst, std::abs(o - w));
      EXPECT_NEAR(o, w, 1e-9) << key.first << "/" << key.second << " " << col;
      ++compared;
    }
  }
  EXPECT_GT(compared, 1200);  // 222 rows x 7 columns, minus the undefined angles
  RecordProperty("max_abs_difference", std::to_string(worst));
}

TEST(Extract, BadInputIsRefusedWithFileAndKey) {
  const std::string dir = ::testing::TempDir();
  std::ofstream(dir + "/bad_site.yaml") << "image_size_px: [640, 480]\ncrosswalks:\n  - id: a\n"
                                           "    entrance_px: [[0, 0], [10, 10]]\n    colour: red\n";
  auto r = testing::RunP2cws("extract --pedestrians " + kSrc +
                                 "/tests/fixtures/extract/pedestrians.txt"
                                 " --site " +
                                 dir + "/bad_site.yaml --fps 30 --out " + dir + "/x.csv",
                             true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("bad_site.yaml:5: crosswalks[0].colour: unknown key"), std::string::npos)
      << r.out;
  r = testing::RunP2cws("extract --pedestrians " + kSrc +
                            "/tests/fixtures/extract/pedestrians.txt"
                            " --site " +
                            kSrc + "/tests/fixtures/sites/pcnc-test.yaml --out " + dir + "/x.csv",
                        true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--fps"), std::string::npos) << r.out;
  r = testing::RunP2cws("extract --pedestrians " + dir + "/none.txt --site " + kSrc +
                            "/tests/fixtures/sites/pcnc-test.yaml --fps 30 --out " + dir + "/x.csv",
                        true);
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("none.txt"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace p2cws::runner
