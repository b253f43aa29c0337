// The page: every figure referenced and written, merged databases, the empty range, a camera
// without an image or ground plane, and the heatmap landing where the metres say.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "report/report.h"
#include "report_test_db.h"

namespace p2cws::report {
namespace {

namespace fs = std::filesystem;
using testing::kHourMs;
using testing::kJan1Ms;
using testing::TestConflict;
using testing::TestDb;
using testing::TestDir;

const cv::Scalar kGrey(128, 128, 128);

std::vector<unsigned char> GreyJpeg(int w, int h) {
  std::vector<unsigned char> jpeg;
  cv::imencode(".jpg", cv::Mat(h, w, CV_8UC3, kGrey), jpeg);
  return jpeg;
}

std::string Read(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// The files report.html points at (img src, a href other than clips).
std::set<std::string> Referenced(const std::string& html) {
  std::set<std::string> files;
  const std::regex ref("src=\"([^\"]+)\"");
  for (auto it = std::sregex_iterator(html.begin(), html.end(), ref); it != std::sregex_iterator();
       ++it) {
    files.insert((*it)[1]);
  }
  return files;
}

// A database of rsu `rsu` with `n` conflicts an hour apart from 08:00, levels cycling, and a
// camera with a grey image and the affine ground plane of the tests.
void MakeDb(const std::string& path, const std::string& rsu, int n, bool camera = true) {
  TestDb db(path);
  const char* levels[] = {"advisory", "warning", "imminent"};
  for (int i = 0; i < n; ++i) {
    TestConflict c;
    c.rsu_id = rsu;
    c.conflict_id = i + 1;
    c.start_unix_ms = kJan1Ms + (8 + i) * kHourMs;
    c.max_level = levels[i % 3];
    c.pet_s = 0.5 + i * 0.4;
    c.point_x_m = 3.0 + i;
    c.clip = "clips/" + std::to_string(i + 1) + ".mp4";
    db.AddConflict(c);
  }
  db.AddCount(rsu, kJan1Ms + 8 * kHourMs, "", 10, 20);
  db.AddCount(rsu, kJan1Ms + 8 * kHourMs + 900000, "", 12, 25);
  if (camera) {
    db.AddCamera(rsu, "main", 800, 600, GreyJpeg(800, 600), std::string(testing::kAffinePxToM),
                 testing::kSiteJson);
  }
}

TEST(ReportHtml, ReferencesEveryFigureAndEachExists) {
  const std::string dir = TestDir("html");
  MakeDb(dir + "/a.sqlite", "rsu-a", 3);
  ReportOptions o;
  o.sqlite_paths = {dir + "/a.sqlite"};
  o.out_dir = dir + "/out";
  const ReportSummary s = WriteReport(o);
  EXPECT_EQ(s.html_path, o.out_dir + "/report.html");
  const std::string html = Read(s.html_path);
  const std::set<std::string> refs = Referenced(html);
  const std::set<std::string> written(s.figure_files.begin(), s.figure_files.end());
  EXPECT_EQ(refs, written);
  for (const char* f :
       {"conflicts_by_hour.svg", "pet_histogram.svg", "ttc_histogram.svg",
        "severity_by_crosswalk.svg", "severity_by_maneuver.svg", "volumes_15min.svg",
        "heatmap_rsu-a_main_image.png", "heatmap_rsu-a_main_bev.png"}) {
    EXPECT_TRUE(refs.count(f)) << f;
  }
  std::string svgs;
  for (const auto& f : refs) {
    const std::string path = o.out_dir + "/" + f;
    ASSERT_TRUE(fs::exists(path)) << path;
    if (f.size() > 4 && f.substr(f.size() - 4) == ".png") {
      EXPECT_FALSE(cv::imread(path).empty()) << path;
    } else {
      svgs += " '" + path + "'";
    }
  }
  EXPECT_EQ(std::system(("python3 -c \"import sys, xml.dom.minidom\nfor f in sys.argv[1:]: "
                         "xml.dom.minidom.parse(f)\"" +
                         svgs)
                            .c_str()),
            0);
  EXPECT_NE(html.find("RSU rsu-a"), std::string::npos);
  EXPECT_EQ(html.find("No conflicts in this range"), std::string::npos);
  // The table: 3 rows, the imminent one (PET 1.3 s) first; the clip linked from the report
  // folder to the database's folder.
  const size_t table = html.find("most severe");
  ASSERT_NE(table, std::string::npos);
  EXPECT_LT(html.find("<tr class=\"imminent\">", table),
            html.find("<tr class=\"warning\">", table));
  EXPECT_NE(html.find("href=\"../clips/3.mp4\""), std::string::npos);
  EXPECT_EQ(s.by_level, (LevelCounts{1, 1, 1}));
}

TEST(ReportHtml, MergesTwoDatabases) {
  const std::string dir = TestDir("merged");
  MakeDb(dir + "/a.sqlite", "rsu-a", 3);
  MakeDb(dir + "/b.sqlite", "rsu-b", 2, /*camera=*/false);
  ReportOptions o;
  o.sqlite_paths = {dir + "/a.sqlite", dir + "/b.sqlite"};
  o.out_dir = dir + "/out";
  const ReportSummary s = WriteReport(o);
  EXPECT_EQ(s.conflicts, 5);
  EXPECT_EQ(s.by_level, (LevelCounts{2, 2, 1}));
  EXPECT_EQ(s.count_rows, 4u);
  const std::string html = Read(s.html_path);
  EXPECT_NE(html.find("RSU rsu-a, rsu-b"), std::string::npos);
  EXPECT_NE(html.find("<td>5</td>"), std::string::npos);   // the key numbers' total
  EXPECT_NE(html.find("<td>44</td>"), std::string::npos);  // pedestrians: (10 + 12) x 2
  // rsu-b has conflict points but no cameras row: its points alone on a bird's-eye view.
  EXPECT_TRUE(fs::exists(o.out_dir + "/heatmap_rsu-b_main_bev.png"));
  EXPECT_FALSE(fs::exists(o.out_dir + "/heatmap_rsu-b_main_image.png"));
  EXPECT_NE(html.find("no cameras row"), std::string::npos);
}

TEST(ReportHtml, TimeRangeFilters) {
  const std::string dir = TestDir("range");
  MakeDb(dir + "/a.sqlite", "rsu-a", 3);  // 08:00, 09:00, 10:00
  ReportOptions o;
  o.sqlite_paths = {dir + "/a.sqlite"};
  o.out_dir = dir + "/out";
  o.range = ParseTimeRange("2026-01-01T09:00Z", "2026-01-01T10:00Z");
  const ReportSummary s = WriteReport(o);
  EXPECT_EQ(s.conflicts, 1);
  EXPECT_EQ(s.by_level, (LevelCounts{0, 1, 0}));
  EXPECT_EQ(s.count_rows, 0u);  // the buckets are at 08:00 and 08:15
  EXPECT_NE(Read(s.html_path).find("2026-01-01 09:00 UTC to 2026-01-01 10:00 UTC"),
            std::string::npos);
}

TEST(ReportHtml, EmptyDatabaseGivesAValidPage) {
  const std::string dir = TestDir("empty");
  {
    TestDb db(dir + "/a.sqlite");
    db.AddCamera("rsu-a", "main", 800, 600, GreyJpeg(800, 600), std::string(testing::kAffinePxToM),
                 testing::kSiteJson);
  }
  ReportOptions o;
  o.sqlite_paths = {dir + "/a.sqlite"};
  o.out_dir = dir + "/out";
  const ReportSummary s = WriteReport(o);
  EXPECT_EQ(s.conflicts, 0);
  const std::string html = Read(s.html_path);
  EXPECT_NE(html.find("No conflicts in this range"), std::string::npos);
  EXPECT_GE(s.figure_files.size(), 8u);  // 6 charts + the camera's two heatmaps
  for (const auto& f : s.figure_files) EXPECT_TRUE(fs::exists(o.out_dir + "/" + f)) << f;
}

TEST(ReportHtml, CameraWithoutImageOrGroundPlaneSaysSo) {
  const std::string dir = TestDir("noimage");
  {
    TestDb db(dir + "/a.sqlite");
    db.AddConflict(TestConflict{});
    db.AddCamera("rsu-a", "main", 800, 600, {}, std::nullopt, testing::kSiteJson);
  }
  ReportOptions o;
  o.sqlite_paths = {dir + "/a.sqlite"};
  o.out_dir = dir + "/out";
  const ReportSummary s = WriteReport(o);
  EXPECT_TRUE(fs::exists(o.out_dir + "/heatmap_rsu-a_main_bev.png"));
  EXPECT_FALSE(fs::exists(o.out_dir + "/heatmap_rsu-a_main_image.png"));
  const std::string html = Read(s.html_path);
  EXPECT_NE(html.find("no camera image"), std::string::npos);
  EXPECT_NE(html.find("no ground plane (px_to_m)"), std::string::npos);
  EXPECT_NE(html.find("site geometry only"), std::string::npos);
}

// The point at (5, 5) m lands at pixel (300, 300) of the camera image (affine plane): the
// heat and its dot are centred there.
TEST(ReportHtml, HeatmapOnTheImageIsAtThePointsPixel) {
  const std::string dir = TestDir("heatpx");
  {
    TestDb db(dir + "/a.sqlite");
    db.AddConflict(TestConflict{});  // point (5, 5) m
    db.AddCamera("rsu-a", "main", 800, 600, GreyJpeg(800, 600), std::string(testing::kAffinePxToM),
                 "{}");
  }
  ReportOptions o;
  o.sqlite_paths = {dir + "/a.sqlite"};
  o.out_dir = dir + "/out";
  WriteReport(o);
  const cv::Mat img = cv::imread(o.out_dir + "/heatmap_rsu-a_main_image.png");
  ASSERT_EQ(img.size(), cv::Size(800, 600));
  cv::Mat diff, grey, mask;
  cv::absdiff(img, cv::Mat(img.size(), CV_8UC3, kGrey), diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  cv::threshold(grey, mask, 20, 255, cv::THRESH_BINARY);
  const cv::Moments m = cv::moments(mask, true);
  ASSERT_GT(m.m00, 0);
  EXPECT_NEAR(m.m10 / m.m00, 300, 1.0);
  EXPECT_NEAR(m.m01 / m.m00, 300, 1.0);
  EXPECT_EQ(cv::countNonZero(mask.rowRange(0, 250)), 0);  // nothing far from it

  // A downscaled stored frame (400 x 300 for an 800 x 600 plane): the point at (150, 150).
  {
    TestDb db(dir + "/b.sqlite");
    db.AddConflict(TestConflict{});
    db.AddCamera("rsu-a", "main", 800, 600, GreyJpeg(400, 300), std::string(testing::kAffinePxToM),
                 "{}");
  }
  o.sqlite_paths = {dir + "/b.sqlite"};
  o.out_dir = dir + "/out_b";
  WriteReport(o);
  const cv::Mat small = cv::imread(o.out_dir + "/heatmap_rsu-a_main_image.png");
  ASSERT_EQ(small.size(), cv::Size(400, 300));
  cv::absdiff(small, cv::Mat(small.size(), CV_8UC3, kGrey), diff);
  cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
  cv::threshold(grey, mask, 20, 255, cv::THRESH_BINARY);
  const cv::Moments ms = cv::moments(mask, true);
  ASSERT_GT(ms.m00, 0);
  EXPECT_NEAR(ms.m10 / ms.m00, 150, 1.0);
  EXPECT_NEAR(ms.m01 / ms.m00, 150, 1.0);
}

}  // namespace
}  // namespace p2cws::report
