// End-to-end: the `p2cws eval mot` and `p2cws track` commands on the shared TUD-Campus data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

#include "common/run_cli.h"
#include "common/test_paths.h"
#include "core/paths.h"

namespace {

using p2cws::testing::RunP2cws;

std::string TudDir() { return p2cws::core::DataDir() + "/mot15/TUD-Campus"; }

#define SKIP_WITHOUT_DATA()                      \
  P2CWS_REQUIRE_SHARED(TudDir() + "/gt/gt.txt"); \
  P2CWS_REQUIRE_BINARY()

TEST(EvalMotCli, JsonHasEveryKeyAsFractions) {
  SKIP_WITHOUT_DATA();
  const auto r = RunP2cws("eval mot --json --gt " + TudDir() + "/gt/gt.txt --pred " + TudDir() +
                          "/reference-tracker/test.txt");
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key : {"mota", "motp", "idf1", "idp", "idr", "recall", "precision", "gt", "mt",
                          "pt", "ml", "fp", "fn", "idsw", "fm"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NEAR(j["mota"].get<double>(), 0.526462, 1e-3);
  EXPECT_NEAR(j["motp"].get<double>(), 0.277201, 1e-3);
  EXPECT_NEAR(j["idf1"].get<double>(), 0.557659, 1e-3);
  EXPECT_EQ(j["idsw"].get<int>(), 7);
  EXPECT_EQ(j["fn"].get<int>(), 150);
}

TEST(EvalMotCli, MissingFileIsAClearError) {
  P2CWS_REQUIRE_BINARY();
  const auto r = RunP2cws("eval mot --gt /nonexistent/gt.txt --pred /nonexistent/p.txt");
  EXPECT_NE(r.status, 0);
}

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/p2cws_track_" + name;
}

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(TrackCli, SortOnTudCampusScoresItsPublishedMotaAndIdsw) {
  SKIP_WITHOUT_DATA();
  const std::string out = TempPath("sort.txt");
  ASSERT_EQ(
      RunP2cws("track --tracker sort --fps 25 --det " + TudDir() + "/det/det.txt --out " + out)
          .status,
      0);
  const auto r = RunP2cws("eval mot --json --gt " + TudDir() + "/gt/gt.txt --pred " + out);
  ASSERT_EQ(r.status, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["mota"].get<double>(), 0.627, 5e-4);
  EXPECT_EQ(j["idsw"].get<int>(), 6);

  const std::string def = TempPath("default.txt");
  ASSERT_EQ(RunP2cws("track --fps 25 --det " + TudDir() + "/det/det.txt --out " + def).status, 0);
  const auto jd = nlohmann::json::parse(
      RunP2cws("eval mot --json --gt " + TudDir() + "/gt/gt.txt --pred " + def).out);
  EXPECT_GT(jd["mota"].get<double>(), j["mota"].get<double>());
  EXPECT_LT(jd["idsw"].get<int>(), j["idsw"].get<int>());
}

TEST(TrackCli, BadLinesAreSkippedOrRejectedWithStrict) {
  P2CWS_REQUIRE_BINARY();
  const std::string det = TempPath("bad_det.txt");
  WriteFile(det,
            "2,-1,100,100,40,100,0.9\n"  // unsorted: frame 2 first
            "1,-1,100,100,40,100,0.9\n"
            "1,-1,100,100,-40,100,0.9\n"  // negative width
            "1,-1,100,100,40,100,nan\n"   // NaN score
            "garbage line\n"
            "3,-1,102,100,40,100,0.9\n");
  const std::string out = TempPath("bad_out.txt");
  ASSERT_EQ(RunP2cws("track --det " + det + " --out " + out).status, 0);
  const std::string tracks = ReadFile(out);
  EXPECT_EQ(tracks.substr(0, 2), "1,");  // one track, from frame 1, in frame order
  EXPECT_EQ(std::count(tracks.begin(), tracks.end(), '\n'), 3);
  EXPECT_NE(RunP2cws("track --strict --det " + det + " --out " + out).status, 0);
}

TEST(TrackCli, EmptyDetectionFileGivesEmptyTracks) {
  P2CWS_REQUIRE_BINARY();
  const std::string det = TempPath("empty_det.txt");
  WriteFile(det, "");
  const std::string out = TempPath("empty_out.txt");
  ASSERT_EQ(RunP2cws("track --det " + det + " --out " + out).status, 0);
  EXPECT_EQ(ReadFile(out), "");
}

TEST(TrackCli, BadConfigIsAClearError) {
  P2CWS_REQUIRE_BINARY();
  const std::string det = TempPath("cfg_det.txt");
  WriteFile(det, "1,-1,100,100,40,100,0.9\n");
  const std::string cfg = TempPath("cfg.yaml");
  WriteFile(cfg, "tracker:\n  max_age: -3\n");
  EXPECT_NE(
      RunP2cws("track --det " + det + " --out " + TempPath("cfg_out.txt") + " --config " + cfg)
          .status,
      0);
}

}  // namespace
