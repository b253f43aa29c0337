// The heatmaps' geometry: metres -> pixels by the inverse homography, the bird's-eye warp, the
// horizon, and the splat.
#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "report/heatmap.h"
#include "report_test_db.h"

namespace p2cws::report {
namespace {

const cv::Size kImage(800, 600);

// px_to_m with a perspective row: w = 1 + 0.002 v, x = (0.02 u - 4) / w, y = (20 - 0.05 v) / w.
// Pixel (400, 200): w = 1.4, x = 4 / 1.4 = 20/7 m, y = 10 / 1.4 = 50/7 m.
const cv::Matx33d kPerspective(0.02, 0, -4, 0, -0.05, 20, 0, 0.002, 1);
// The same with the horizon inside the image: w = 0.002 v - 0.2 is 0 at v = 100 (the rows above
// are sky).
const cv::Matx33d kHorizonInView(0.02, 0, -8, 0, -0.05, 30, 0, 0.002, -0.2);

cv::Point2d Centroid(const cv::Mat& bgr, int threshold) {
  cv::Mat grey, mask;
  cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
  cv::threshold(grey, mask, threshold, 255, cv::THRESH_BINARY);
  const cv::Moments m = cv::moments(mask, true);
  return {m.m10 / m.m00, m.m01 / m.m00};
}

TEST(ReportHeatmap, MetresToPixelIsTheInverseHomography) {
  const GroundPlane affine = MakeGroundPlane(ParsePxToM(testing::kAffinePxToM, "test"), kImage);
  const auto p = MetresToPixel(affine, {5, 5});  // x = 0.05 u - 10, y = 20 - 0.05 v
  ASSERT_TRUE(p.has_value());
  EXPECT_NEAR(p->x, 300, 1e-9);
  EXPECT_NEAR(p->y, 300, 1e-9);

  const GroundPlane persp = MakeGroundPlane(kPerspective, kImage);
  const auto q = MetresToPixel(persp, {20.0 / 7, 50.0 / 7});
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR(q->x, 400, 1e-9);
  EXPECT_NEAR(q->y, 200, 1e-9);
  const cv::Point2d m = PixelToMetres(persp, {400, 200});
  EXPECT_NEAR(m.x, 20.0 / 7, 1e-12);
  EXPECT_NEAR(m.y, 50.0 / 7, 1e-12);
  // Pixel (400, -600) has w = -0.2: its metres (-20, -250) are behind the camera, not on the image.
  EXPECT_FALSE(MetresToPixel(persp, {-20, -250}).has_value());

  // The same plane with the homography's sign flipped is the same plane.
  const GroundPlane flipped = MakeGroundPlane(kPerspective * -1.0, kImage);
  ASSERT_TRUE(MetresToPixel(flipped, {20.0 / 7, 50.0 / 7}).has_value());
  EXPECT_FALSE(MetresToPixel(flipped, {-20, -250}).has_value());
}

TEST(ReportHeatmap, ParsesBothMatrixLayoutsAndRejectsBadOnes) {
  EXPECT_EQ(ParsePxToM("[1, 2, 3, 4, 5, 6, 7, 8, 10]", "t"),
            cv::Matx33d(1, 2, 3, 4, 5, 6, 7, 8, 10));
  EXPECT_EQ(ParsePxToM("[[1, 2, 3], [4, 5, 6], [7, 8, 10]]", "t"),
            cv::Matx33d(1, 2, 3, 4, 5, 6, 7, 8, 10));
  EXPECT_THROW(ParsePxToM("[[1, 2, 3], [4, 5, 6]]", "t"), core::Error);
  EXPECT_THROW(ParsePxToM("[[1, 2, 3], [4, 5, 6], [7, 8, 9]]", "t"), core::Error);  // singular
  EXPECT_THROW(ParsePxToM("{\"a\": 1}", "t"), core::Error);
  EXPECT_THROW(ParsePxToM("nope", "t"), core::Error);
}

TEST(ReportHeatmap, BevGridMapsMetresBothWays) {
  HeatmapConfig cfg;
  cfg.bev_px_per_m = 20;
  cfg.bev_margin_m = 4;
  const BevGrid g = MakeBevGrid({{0, 0}, {10, 6}}, cfg);
  EXPECT_DOUBLE_EQ(g.x_min_m, -4);
  EXPECT_DOUBLE_EQ(g.y_max_m, 10);
  EXPECT_EQ(g.width_px, 18 * 20);
  EXPECT_EQ(g.height_px, 14 * 20);
  const cv::Point2d px = g.ToBev({0, 0});  // 4 m right of the left edge, 10 m below the top
  EXPECT_DOUBLE_EQ(px.x, 80);
  EXPECT_DOUBLE_EQ(px.y, 200);
  const cv::Vec3d h = g.MetresToBev() * cv::Vec3d(0, 0, 1);
  EXPECT_DOUBLE_EQ(h[0], 80);
  EXPECT_DOUBLE_EQ(h[1], 200);
  EXPECT_DOUBLE_EQ(g.ToMetres(px).x, 0);
  // A huge extent lowers the resolution instead of making a huge image.
  cfg.bev_max_side_px = 1000;
  const BevGrid big = MakeBevGrid({{0, 0}, {992, 10}}, cfg);
  EXPECT_LE(big.width_px, 1001);
  EXPECT_DOUBLE_EQ(big.px_per_m, 1);
}

TEST(ReportHeatmap, BevWarpPutsAKnownPixelAtItsMetres) {
  HeatmapConfig cfg;
  cfg.bev_margin_m = 3;
  for (const auto& [h, px] :
       {std::make_pair(ParsePxToM(testing::kAffinePxToM, "t"), cv::Point2d(300, 300)),
        std::make_pair(kPerspective, cv::Point2d(400, 200))}) {
    const GroundPlane plane = MakeGroundPlane(h, kImage);
    cv::Mat image(kImage, CV_8UC3, cv::Scalar(0, 0, 0));
    cv::rectangle(image, cv::Rect(static_cast<int>(px.x) - 5, static_cast<int>(px.y) - 5, 11, 11),
                  cv::Scalar(255, 255, 255), cv::FILLED);
    const cv::Point2d expected = PixelToMetres(plane, px);
    const BevGrid grid = MakeBevGrid({{0, 0}, {10, 10}}, cfg);
    const cv::Mat bev = WarpToBev(image, plane, grid);
    ASSERT_EQ(bev.cols, grid.width_px);
    const cv::Point2d got = grid.ToMetres(Centroid(bev, 127));
    EXPECT_NEAR(got.x, expected.x, 0.06) << px;  // within about one bird's-eye pixel
    EXPECT_NEAR(got.y, expected.y, 0.06) << px;
  }
  // The affine case by hand: (300, 300) px is (5, 5) m.
  EXPECT_NEAR(
      PixelToMetres(MakeGroundPlane(ParsePxToM(testing::kAffinePxToM, "t"), kImage), {300, 300}).x,
      5, 1e-12);
}

TEST(ReportHeatmap, BevIsBlankBeyondTheHorizon) {
  const GroundPlane plane = MakeGroundPlane(kHorizonInView, kImage);
  const cv::Mat white(kImage, CV_8UC3, cv::Scalar(255, 255, 255));
  // Sky pixel (400, 50): w = -0.1, metres (0, -275); a warp without the horizon would sample
  // the (white) image there.
  const cv::Point2d sky = PixelToMetres(plane, {400, 50});
  const cv::Point2d ground = PixelToMetres(plane, {400, 400});  // w = 0.6: (0, 16.67) m
  EXPECT_NEAR(sky.y, -275, 1e-9);
  EXPECT_FALSE(MetresToPixel(plane, sky).has_value());
  HeatmapConfig cfg;
  cfg.bev_max_side_px = 1200;
  const BevGrid grid = MakeBevGrid({sky, ground}, cfg);
  const cv::Mat bev = WarpToBev(white, plane, grid);
  const cv::Point s = grid.ToBev(sky), g = grid.ToBev(ground);
  EXPECT_EQ(bev.at<cv::Vec3b>(s), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(bev.at<cv::Vec3b>(g), cv::Vec3b(255, 255, 255));
}

TEST(ReportHeatmap, SplatPeaksAtThePoints) {
  const cv::Mat heat = SplatHeat({200, 100}, {{50, 40}, {150, 60}, {150, 60}}, 5);
  double max_v;
  cv::Point at;
  cv::minMaxLoc(heat, nullptr, &max_v, nullptr, &at);
  EXPECT_FLOAT_EQ(static_cast<float>(max_v), 1.0f);
  EXPECT_EQ(at, cv::Point(150, 60));                                // two points there
  EXPECT_NEAR(heat.at<float>(40, 50), 0.5, 1e-6);                   // one point: half the peak
  EXPECT_NEAR(heat.at<float>(40, 55), 0.5 * std::exp(-0.5), 1e-6);  // one sigma away
  EXPECT_EQ(heat.at<float>(0, 0), 0.0f);                            // beyond 3 sigma
}

TEST(ReportHeatmap, SiteJsonShapes) {
  const SiteGeometry g = ParseSiteJson(testing::kSiteJson, "t");
  ASSERT_EQ(g.crosswalks.size(), 1u);
  EXPECT_EQ(g.crosswalks[0].id, "cw1");
  EXPECT_EQ(g.crosswalks[0].points_m.size(), 4u);
  ASSERT_EQ(g.lanes.size(), 1u);
  EXPECT_EQ(g.lanes[0].points_m[1], cv::Point2d(12, 4));
  EXPECT_THROW(ParseSiteJson("{\"crosswalks\": [{\"polygon_m\": [[1]]}]}", "t"), core::Error);
  EXPECT_THROW(ParseSiteJson("[]", "t"), core::Error);
  EXPECT_TRUE(ParseSiteJson("{}", "t").crosswalks.empty());
}

}  // namespace
}  // namespace p2cws::report
