// `p2cws site check` of a multi-camera site (runner::CheckSite): per-camera reprojection error,
// the crosswalks each camera sees, the overlap of the two vtest crops, one overlay per camera.
#include <gtest/gtest.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "core/paths.h"
#include "runner/site_check.h"

namespace p2cws::runner {
namespace {

std::string Src(const std::string& rel) { return std::string(P2CWS_SOURCE_DIR) + "/" + rel; }

TEST(SiteCheck, TwoCamerasOfVtest) {
  P2CWS_REQUIRE_VIDEO(core::DemoVideo());
  cv::VideoCapture cap(core::DemoVideo());
  cv::Mat frame;
  ASSERT_TRUE(cap.read(frame));
  ASSERT_EQ(frame.cols, 768);
  const std::string dir = ::testing::TempDir() + "/site-check-2cam";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  const std::string north_png = dir + "/north-in.png", east_png = dir + "/east-in.png";
  ASSERT_TRUE(cv::imwrite(north_png, frame(cv::Rect(0, 0, 480, 576))));
  ASSERT_TRUE(cv::imwrite(east_png, frame(cv::Rect(288, 0, 480, 576))));

  SiteCheckRequest r;
  r.site = Src("sites/vtest-2cam.yaml");
  r.images = {"east=" + east_png, "north=" + north_png};
  r.out = dir + "/overlays";
  const nlohmann::json j = CheckSite(r);
  ASSERT_EQ(j["cameras"].size(), 2u);
  const nlohmann::json& north = j["cameras"][0];
  const nlohmann::json& east = j["cameras"][1];
  EXPECT_EQ(north["id"], "north");
  EXPECT_EQ(north["image_size_px"], nlohmann::json({480, 576}));
  EXPECT_EQ(north["crosswalks"], nlohmann::json::array());  // cw1 is out of its picture
  EXPECT_EQ(east["crosswalks"], nlohmann::json({"cw1"}));
  EXPECT_EQ(east["ground_plane"]["points"], 6);
  // The pairs are exact images of vtest's homography, rounded to 1 mm.
  EXPECT_LT(north["ground_plane"]["max_error_m"].get<double>(), 0.005);
  EXPECT_LT(east["ground_plane"]["rms_error_m"].get<double>(), 0.005);
  ASSERT_EQ(j["overlaps"].size(), 1u);
  EXPECT_EQ(j["overlaps"][0]["cameras"], nlohmann::json({"north", "east"}));
  // The overlap (192 of 480 columns) is less than either footprint; tests/site checks its value.
  const double both = j["overlaps"][0]["area_m2"].get<double>();
  EXPECT_GT(both, 100);
  EXPECT_LT(both, north["footprint_area_m2"].get<double>());
  // One overlay per camera, the camera's size, drawn as the full view's overlay of vtest.yaml is:
  // inside cw1 (full-view pixel (700, 300) -> east (412, 300)), on the road, on the lawn, the
  // crop's overlay pixels are the full overlay's.
  const cv::Mat e = cv::imread(east["overlay"].get<std::string>());
  const cv::Mat n = cv::imread(north["overlay"].get<std::string>());
  ASSERT_EQ(e.cols, 480);
  ASSERT_EQ(n.rows, 576);
  const std::string full_png = dir + "/full-in.png";
  ASSERT_TRUE(cv::imwrite(full_png, frame));
  CheckSite({Src("sites/vtest.yaml"), {full_png}, dir + "/full-overlay.png"});
  const cv::Mat f = cv::imread(dir + "/full-overlay.png");
  const cv::Mat e_in = cv::imread(east_png);
  EXPECT_NE(e.at<cv::Vec3b>(300, 412), e_in.at<cv::Vec3b>(300, 412));  // cw1 is filled
  for (const cv::Point full_px : {cv::Point(700, 300), cv::Point(600, 250), cv::Point(500, 500)}) {
    const cv::Vec3b& want = f.at<cv::Vec3b>(full_px);
    const cv::Vec3b got = e.at<cv::Vec3b>(full_px - cv::Point(288, 0));
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 2) << full_px << " channel " << c;
  }
  for (const cv::Point full_px : {cv::Point(100, 230), cv::Point(200, 450)}) {
    const cv::Vec3b& want = f.at<cv::Vec3b>(full_px);
    const cv::Vec3b& got = n.at<cv::Vec3b>(full_px);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 2) << full_px << " channel " << c;
  }
  EXPECT_EQ(j["crosswalks"], nlohmann::json({"cw1"}));
  EXPECT_EQ(j["entrances"], 2);
}

TEST(SiteCheck, PicturesMustNameACameraOnce) {
  SiteCheckRequest r;
  r.site = Src("sites/vtest-2cam.yaml");
  auto error = [&](std::vector<std::string> images) -> std::string {
    r.images = std::move(images);
    try {
      CheckSite(r);
    } catch (const core::Error& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error({"x.png"}).find("a site with cameras takes ID=FILE"), std::string::npos);
  EXPECT_NE(error({"west=x.png"}).find("no camera 'west'"), std::string::npos);
  EXPECT_NE(error({"north=a.png", "north=b.png"}).find("camera 'north' given twice"),
            std::string::npos);
  // A single-camera site takes one picture.
  r.site = Src("sites/vtest.yaml");
  EXPECT_NE(error({"a.png", "b.png"}).find("one --image at most"), std::string::npos);
}

}  // namespace
}  // namespace p2cws::runner
