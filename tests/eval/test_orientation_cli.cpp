// End-to-end: `p2cws orientation` and `p2cws eval orientation` (env P2CWS_BIN) on vtest.avi
// frames, a miniature TUD folder built from a vtest frame, and bad input.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"
#include "eval/orientation_dataset.h"
#include "eval/orientation_eval.h"

namespace {

using p2cws::testing::RunP2cws;

std::string Fixture(const std::string& name) {
  return std::string(P2CWS_SOURCE_DIR) + "/tests/fixtures/orientation/" + name;
}

std::string Tmp(const std::string& name) { return ::testing::TempDir() + "orient_cli_" + name; }

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// One row of `eval orientation --per-person`: image,x,y,w,h,camera,truth_deg,estimate_deg,
// error_deg,calibrated_deg,calibrated_error_deg,problem (empty cell: no value).
struct PersonRow {
  std::vector<std::string> cells;
  std::optional<double> Num(size_t i) const {
    if (i >= cells.size() || cells[i].empty()) return std::nullopt;
    return std::stod(cells[i]);
  }
};

std::vector<PersonRow> ReadPerPerson(const std::string& path) {
  std::ifstream in(path);
  std::vector<PersonRow> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    PersonRow r;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) r.cells.push_back(cell);
    if (!line.empty() && line.back() == ',') r.cells.emplace_back();
    rows.push_back(r);
  }
  return rows;
}

// Scores the per-person estimates in column `est_col` against column 6 (truth) with the
// library's scorer, for comparison with the summary the command printed.
p2cws::eval::OrientationScore ScoreRows(const std::vector<PersonRow>& rows, size_t est_col) {
  std::vector<std::optional<double>> est;
  std::vector<double> truth;
  for (const auto& r : rows) {
    est.push_back(r.Num(est_col));
    truth.push_back(*r.Num(6));
  }
  return p2cws::eval::ScoreOrientation(est, truth);
}

// The summary numbers (rounded to 0.001 in the JSON) against a recomputation from the rows
// (estimates rounded to 0.01 deg in the CSV).
void ExpectSummaryMatches(const nlohmann::json& j, const p2cws::eval::OrientationScore& s) {
  EXPECT_EQ(j["people"].get<int>(), s.people);
  EXPECT_EQ(j["estimated"].get<int>(), s.estimated);
  EXPECT_EQ(j["misses"].get<int>(), s.misses);
  EXPECT_NEAR(j["acc22_5"].get<double>(), s.accuracy_pct[0], 1e-3);
  EXPECT_NEAR(j["acc45"].get<double>(), s.accuracy_pct[1], 1e-3);
  EXPECT_NEAR(j["mae_deg"].get<double>(), s.mae_deg, 0.01);
}

#define REQUIRE_MODELS()                                             \
  P2CWS_REQUIRE_VIDEO(p2cws::core::DemoVideo());                     \
  P2CWS_REQUIRE_MODEL(p2cws::testing::Model("blazepose-full.onnx")); \
  P2CWS_REQUIRE_BINARY()

TEST(OrientationCli, BoxFacingTheCamera) {
  REQUIRE_MODELS();
  // vtest.avi frame 100: the man at 377,177 walks straight towards the camera (label 270).
  const auto r = RunP2cws("orientation --image vtest.avi#100 --box 377,177,32,84 --json");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["people"].size(), 1u);
  const auto& body = j["people"][0]["body"];
  ASSERT_FALSE(body.is_null()) << r.out;
  EXPECT_LE(p2cws::eval::CircularErrorDeg(body["angle_deg"].get<double>(), 270), 30.0);
  EXPECT_LT(body["direction_world"][2].get<double>(), -0.5);  // towards the camera: -z
  EXPECT_FALSE(j["people"][0]["head"].is_null());
}

TEST(OrientationCli, BadInputIsAClearMessage) {
  REQUIRE_MODELS();
  const auto outside = RunP2cws("orientation --image vtest.avi#100 --box 900,700,30,80", true);
  EXPECT_EQ(outside.status, 2);
  EXPECT_NE(outside.out.find("lies outside the 768x576 image"), std::string::npos) << outside.out;
  // An image without a person: a uniform grey picture.
  const std::string blank = Tmp("blank.png");
  cv::imwrite(blank, cv::Mat(240, 320, CV_8UC3, cv::Scalar(128, 128, 128)));
  const auto none = RunP2cws("orientation --json --image " + blank);
  EXPECT_EQ(none.status, 1) << none.out;
  const auto j = nlohmann::json::parse(none.out);
  EXPECT_EQ(j["people"].size(), 0u);
  EXPECT_EQ(j["message"], "no person detected");
  const auto missing = RunP2cws("orientation --image /nonexistent/x.png", true);
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.out.find("/nonexistent/x.png"), std::string::npos) << missing.out;
}

// The fixture, raw and calibrated on the other list, with plots, per-person CSV and the saved
// calibration; then the saved calibration must be refused on the list it was fitted on.
TEST(EvalOrientationCli, FixtureRawAndCalibrated) {
  REQUIRE_MODELS();
  const std::string plots = Tmp("plots");
  const std::string cal = Tmp("calibration.json");
  const std::string per_person = Tmp("per_person.csv");
  const auto r =
      RunP2cws("eval orientation --json --threads 2 --list " + Fixture("vtest_orientation.csv") +
               " --calibrate " + Fixture("vtest_orientation_calib.csv") + " --save-calibration " +
               cal + " --plots " + plots + " --per-person " + per_person);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"people", "acc22_5", "acc45", "mae_deg", "fps", "fps_by_threads"}) {
    EXPECT_TRUE(j.contains(k)) << k;
  }
  EXPECT_EQ(j["people"], 28);
  EXPECT_GE(j["acc45"].get<double>(), 75.0);  // percent (see test_orientation_vtest.cpp)
  EXPECT_LE(j["mae_deg"].get<double>(), 30.0);
  EXPECT_GT(j["fps"].get<double>(), 0.5);
  EXPECT_TRUE(j["fps_by_threads"].contains("2"));
  ASSERT_TRUE(j.contains("calibrated"));
  EXPECT_EQ(j["calibrated"]["people"], 28);
  EXPECT_GE(j["calibrated"]["acc45"].get<double>(), 70.0);
  EXPECT_FALSE(j.contains("paper_table_iv"));  // only for TUD
  ASSERT_EQ(j["plots"].size(), 6u);
  for (const auto& p : j["plots"]) {
    const cv::Mat png = cv::imread(p.get<std::string>());
    EXPECT_EQ(png.cols, 900) << p;
  }
  // The summary is the score of the per-person estimates (raw: column 7, calibrated: 9), and
  // each error column is the circular error of its estimate.
  const auto rows = ReadPerPerson(per_person);
  ASSERT_EQ(rows.size(), 28u);  // one row per listed person
  for (const auto& row : rows) {
    ASSERT_EQ(row.cells.size(), 12u) << row.cells[0];
    for (size_t est : {7u, 9u}) {
      if (!row.Num(est)) continue;
      EXPECT_NEAR(*row.Num(est + 1), p2cws::eval::CircularErrorDeg(*row.Num(est), *row.Num(6)),
                  0.011)
          << row.cells[0];
    }
  }
  ExpectSummaryMatches(j, ScoreRows(rows, 7));
  ExpectSummaryMatches(j["calibrated"], ScoreRows(rows, 9));

  // Never score with a calibration fitted on the scored list.
  const auto refused =
      RunP2cws("eval orientation --no-plots --list " + Fixture("vtest_orientation_calib.csv") +
                   " --calibration " + cal,
               true);
  EXPECT_EQ(refused.status, 2);
  EXPECT_NE(refused.out.find("fitted on"), std::string::npos) << refused.out;
}

TEST(EvalOrientationCli, RefusesToFitOnTheScoredList) {
  P2CWS_REQUIRE_BINARY();
  const std::string list = Fixture("vtest_orientation.csv");
  const auto same = RunP2cws("eval orientation --list " + list + " --calibrate " + list, true);
  EXPECT_EQ(same.status, 2);
  EXPECT_NE(same.out.find("is the list being scored"), std::string::npos) << same.out;
  // A copy of it (other file, same content) and a list sharing one person are refused too.
  const std::string copy = Tmp("copy.csv");
  {
    std::ifstream in(list);
    std::ofstream out(copy);
    out << in.rdbuf();
  }
  const std::string overlap = Tmp("overlap.csv");
  Write(overlap,
        "image,x,y,w,h,orientation_deg\nvtest.avi#100,377,177,32,84,270\n"
        "vtest.avi#101,1,1,30,80,0\nvtest.avi#102,1,1,30,80,0\n");
  p2cws::eval::CalibrationSet set;
  // Each is refused by its own check: the content hash (the copy), the shared person (overlap).
  const std::pair<std::string, std::string> cases[] = {
      {copy, "was fitted on a file with the same content as '" + list + "'"},
      {overlap, "was fitted on 1 of the people being scored (e.g. vtest.avi#100|377,177,32,84)"}};
  for (const auto& [fitted, message] : cases) {
    set.fitted_on = fitted;
    set.fitted_on_content_hash = p2cws::eval::FileContentHash(fitted);
    set.fitted_sample_keys.clear();
    for (const auto& s : p2cws::eval::LoadOrientationList(fitted)) {
      set.fitted_sample_keys.push_back(p2cws::eval::SampleKey(s));
    }
    const std::string cal = Tmp("cal_refused.json");
    p2cws::eval::SaveCalibration(set, cal);
    const auto r =
        RunP2cws("eval orientation --no-plots --list " + list + " --calibration " + cal, true);
    EXPECT_EQ(r.status, 2) << fitted;
    EXPECT_NE(r.out.find(message), std::string::npos) << r.out;
  }
}

// Bad people are misses that stay in the denominator: a box outside the image, a box on empty
// grass (no person: no pose), a malformed row; plus one good person.
TEST(EvalOrientationCli, BadPeopleAreCountedAsMisses) {
  REQUIRE_MODELS();
  const std::string list = Tmp("bad_people.csv");
  Write(list,
        "image,x,y,w,h,orientation_deg\n"
        "vtest.avi#100,377,177,32,84,270\n"
        "vtest.avi#100,900,700,30,80,270\n"
        "vtest.avi#100,100,450,40,90,0\n"
        "vtest.avi#100,10,20\n");
  const auto r = RunP2cws("eval orientation --json --no-plots --threads 1 --list " + list);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["people"], 4);
  EXPECT_EQ(j["misses"], 3);
  EXPECT_EQ(j["estimated"], 1);
  EXPECT_LE(j["acc45"].get<double>(), 25.0);
  EXPECT_GE(j["mae_deg"].get<double>(), 3 * 90.0 / 4);  // each miss adds 90 deg
  const auto log = RunP2cws("eval orientation --no-plots --threads 1 --list " + list, true);
  EXPECT_NE(log.out.find("lies outside the 768x576 image"), std::string::npos) << log.out;
  EXPECT_NE(log.out.find("no pose"), std::string::npos) << log.out;
  EXPECT_NE(log.out.find("expected 6 or 7 columns"), std::string::npos) << log.out;
}

// A miniature TUD folder (one test image = vtest frame 100, two people, Hara CSV in order): the
// one-command path a TUD owner runs, and a malformed .al.
TEST(EvalOrientationCli, TudFolderEndToEnd) {
  REQUIRE_MODELS();
  const std::string dir = Tmp("tud");
  ::mkdir(dir.c_str(), 0755);
  ::mkdir((dir + "/test").c_str(), 0755);
  cv::imwrite(dir + "/test/00001.png", p2cws::eval::LoadImageRef({p2cws::core::DemoVideo(), 100}));
  Write(dir + "/viewpoints_test.al",
        "<?xml version=\"1.0\"?>\n<annotationlist><annotation>"
        "<image><name>test/00001.png</name></image>"
        "<annorect><x1>377</x1><y1>177</y1><x2>409</x2><y2>261</y2>"
        "<silhouette><id>7</id></silhouette></annorect>"
        "<annorect><x1>346</x1><y1>203</y1><x2>380</x2><y2>274</y2>"
        "<silhouette><id>5</id></silhouette></annorect>"
        "</annotation></annotationlist>\n");
  // The validation split (vtest frame 300, three people) is what `--calibrate DIR` fits on.
  ::mkdir((dir + "/validate").c_str(), 0755);
  cv::imwrite(dir + "/validate/00001.png",
              p2cws::eval::LoadImageRef({p2cws::core::DemoVideo(), 300}));
  Write(dir + "/viewpoints_validate.al",
        "<annotationlist><annotation><image><name>validate/00001.png</name></image>"
        "<annorect><x1>580</x1><y1>161</y1><x2>610</x2><y2>234</y2></annorect>"
        "<annorect><x1>618</x1><y1>162</y1><x2>644</x2><y2>231</y2></annorect>"
        "<annorect><x1>294</x1><y1>153</y1><x2>327</x2><y2>226</y2></annorect>"
        "</annotation></annotationlist>\n");
  Write(dir + "/finalMeanAnnotationTUD.csv",
        "name,angle\ntest_00001,270\ntest_00001,180\nval_00001,270\nval_00001,270\n"
        "val_00001,135\n");
  const std::string per_person = Tmp("tud_per_person.csv");
  const auto r = RunP2cws("eval orientation --json --no-plots --threads 1,2 --tud " + dir +
                          " --calibrate " + dir + " --per-person " + per_person);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["people"], 2);
  EXPECT_EQ(j["misses"], 0);
  // The loader's work, person by person: <x1..x2, y1..y2> became x,y,w,h and the Hara CSV's
  // angles were given to the people in file order (270 to the first, 180 to the second).
  const auto rows = ReadPerPerson(per_person);
  ASSERT_EQ(rows.size(), 2u);
  const char* boxes[] = {"377,177,32,84", "346,203,34,71"};
  const double truth[] = {270, 180};
  for (int i = 0; i < 2; ++i) {
    ASSERT_EQ(rows[i].cells.size(), 12u);
    EXPECT_EQ(
        rows[i].cells[1] + "," + rows[i].cells[2] + "," + rows[i].cells[3] + "," + rows[i].cells[4],
        boxes[i]);
    EXPECT_DOUBLE_EQ(*rows[i].Num(6), truth[i]);
    // The same person through `p2cws orientation` on the same image and box: the same angle.
    const auto one = RunP2cws("orientation --json --pose-variant full --image " + dir +
                              "/test/00001.png --box " + boxes[i]);
    ASSERT_EQ(one.status, 0) << one.out;
    const auto body = nlohmann::json::parse(one.out)["people"][0]["body"];
    ASSERT_FALSE(body.is_null()) << one.out;
    ASSERT_TRUE(rows[i].Num(7).has_value()) << "no estimate for person " << i;
    EXPECT_NEAR(*rows[i].Num(7), body["angle_deg"].get<double>(), 0.006) << boxes[i];
  }
  // Acc / MAE recomputed from those estimates and the Hara angles.
  ExpectSummaryMatches(j, ScoreRows(rows, 7));
  ASSERT_TRUE(j.contains("paper_table_iv"));               // only for a TUD folder
  EXPECT_GT(j["fps_by_threads"]["1"].get<double>(), 0.0);  // the step timed at 1 and 2 threads
  EXPECT_GT(j["fps_by_threads"]["2"].get<double>(), 0.0);
  ASSERT_TRUE(j.contains("calibrated")) << r.out;  // fitted on viewpoints_validate.al
  EXPECT_NE(j["calibrated"]["fitted_on"].get<std::string>().find("viewpoints_validate.al"),
            std::string::npos);
  EXPECT_EQ(j["calibrated"]["people"], 2);

  Write(dir + "/viewpoints_test.al", "<annotationlist><annotation><annorect></annotation>\n");
  const auto bad = RunP2cws("eval orientation --no-plots --tud " + dir, true);
  EXPECT_EQ(bad.status, 2);
  EXPECT_NE(bad.out.find("viewpoints_test.al:1: malformed XML"), std::string::npos) << bad.out;
}

}  // namespace
