// Multi-camera sites (docs/SITE.md, "Several cameras"): sites/vtest-2cam.yaml is vtest.avi as two
// overlapping crops, each with a ground plane derived from sites/vtest.yaml's. What the views,
// footprints and overlaps must be follows from the full view independently of the clip code:
// OpenCV's perspectiveTransform through vtest's homography and cv::intersectConvexConvex.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgproc.hpp>

#include "common/test_paths.h"
#include "core/error.h"
#include "pipeline/pipeline_config.h"
#include "site/site.h"

namespace p2cws::site {
namespace {

std::string Src(const std::string& rel) { return std::string(P2CWS_SOURCE_DIR) + "/" + rel; }

std::string Write(const std::string& name, const std::string& text) {
  std::string path = testing::TempPath(name);
  std::ofstream(path) << text;
  return path;
}

std::string ErrorOf(const std::string& text) {
  try {
    LoadSite(Write("bad-cams.yaml", text));
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

// The full view's pixels -> metres, through OpenCV (not the site code's ToM).
std::vector<cv::Point2d> FullToM(const Site& full, const std::vector<cv::Point2d>& px) {
  std::vector<cv::Point2d> m;
  cv::perspectiveTransform(px, m, cv::Mat(full.ground->px_to_m));
  return m;
}

double ConvexIntersectionArea(const std::vector<cv::Point2d>& a,
                              const std::vector<cv::Point2d>& b) {
  std::vector<cv::Point2f> fa(a.begin(), a.end()), fb(b.begin(), b.end()), both;
  return cv::intersectConvexConvex(fa, fb, both, true);
}

TEST(Cameras, VtestTwoCropsAgreeWithTheFullView) {
  const Site full = LoadSite(Src("sites/vtest.yaml"));
  const Site s = LoadSite(Src("sites/vtest-2cam.yaml"));
  ASSERT_TRUE(s.MultiCamera());
  ASSERT_EQ(s.cameras.size(), 2u);
  EXPECT_EQ(s.width_px, 0);
  EXPECT_FALSE(s.HasGround());
  const Camera* north = s.FindCamera("north");
  const Camera* east = s.FindCamera("east");
  ASSERT_NE(north, nullptr);
  ASSERT_NE(east, nullptr);
  EXPECT_EQ(s.FindCamera("west"), nullptr);
  EXPECT_EQ(north->view->width_px, 480);
  EXPECT_EQ(east->view->height_px, 576);
  EXPECT_EQ(east->view->name, "vtest-2cam/east");
  // Each crop's ground plane is the full view's, shifted: a point of the overlap lands at the same
  // metres from both crops and from the full view (metres rounded to 1 mm in the file).
  for (const cv::Point2d full_px :
       {cv::Point2d(300, 300), cv::Point2d(450, 500), cv::Point2d(400, 120)}) {
    const cv::Point2d want = FullToM(full, {full_px})[0];
    const cv::Point2d a = north->view->ground->ToM(full_px);
    const cv::Point2d b = east->view->ground->ToM(full_px - cv::Point2d(288, 0));
    EXPECT_NEAR(a.x, want.x, 0.01);
    EXPECT_NEAR(a.y, want.y, 0.01);
    EXPECT_NEAR(b.x, want.x, 0.01);
    EXPECT_NEAR(b.y, want.y, 0.01);
  }
  // cw1 lies at x 640-752 of the full view: inside the east crop only. East draws it where the
  // full view has it (shifted by 288 px); north has no pixel of it.
  ASSERT_EQ(east->view->crosswalks.size(), 1u);
  const Crosswalk& cw = east->view->crosswalks[0];
  EXPECT_EQ(cw.id, "cw1");
  ASSERT_EQ(cw.polygon_px.size(), full.crosswalks[0].polygon_px.size());
  for (size_t i = 0; i < cw.polygon_px.size(); ++i) {
    EXPECT_NEAR(cw.polygon_px[i].x, full.crosswalks[0].polygon_px[i].x - 288, 0.25) << i;
    EXPECT_NEAR(cw.polygon_px[i].y, full.crosswalks[0].polygon_px[i].y, 0.25) << i;
  }
  // East gives its own entrance_px (vtest's clicks, shifted): taken as given, click order kept.
  ASSERT_EQ(cw.entrances.size(), 2u);
  EXPECT_EQ(cw.entrances[0].p1_px, cv::Point2d(362, 452));
  EXPECT_EQ(cw.entrances[1].p2_px, cv::Point2d(447, 158));
  // North: no pixel of the crosswalk, but its entrances (site metres, mapped: in front of the
  // camera, off the image) so that its pedestrians' distance-to-crosswalk features still see it.
  bool north_has_cw = false;
  for (const Crosswalk& c : north->view->crosswalks) {
    if (c.id != "cw1") continue;
    north_has_cw = true;
    EXPECT_TRUE(c.polygon_px.empty());
    ASSERT_EQ(c.entrances.size(), 2u);
    EXPECT_NEAR(c.entrances[0].p1_px.x, 650, 0.5);  // full-view x 650, crop x0 = 0
    EXPECT_NEAR(c.entrances[0].p1_px.y, 452, 0.5);
  }
  EXPECT_TRUE(north_has_cw);
  // The road: both see it; clipped to each image (every vertex on or inside it).
  ASSERT_EQ(north->view->roads.size(), 1u);
  for (const auto& p : north->view->roads[0].polygon_px) {
    EXPECT_GE(p.x, 0);
    EXPECT_LE(p.x, 480);
    EXPECT_GE(p.y, 0);
    EXPECT_LE(p.y, 576);
  }
  // Location semantics per camera: the regions of the crop.
  EXPECT_EQ(north->view->SemanticAt(100, 230), full.SemanticAt(100, 230));  // road
  EXPECT_EQ(east->view->SemanticAt(100, 400), full.SemanticAt(388, 400));   // lawn
  EXPECT_EQ(east->view->SemanticAt(100, 400), 9);
}

TEST(Cameras, FootprintsAndOverlapMatchTheFullViewStrip) {
  const Site full = LoadSite(Src("sites/vtest.yaml"));
  const Site s = LoadSite(Src("sites/vtest-2cam.yaml"));
  const Camera& north = *s.FindCamera("north");
  const Camera& east = *s.FindCamera("east");
  // The ground the north crop sees: full-view columns 0-480 (the horizon is above the image, so
  // the whole crop maps to a finite quadrilateral), bounded by the camera's range box.
  auto strip = [&](double u0, double u1) {
    return FullToM(full, {{u0, 0}, {u1, 0}, {u1, 576}, {u0, 576}});
  };
  cv::Point2d c;
  for (const auto& p : north.view->ground->points) c += p.m;
  c *= 1.0 / static_cast<double>(north.view->ground->points.size());
  const double r = kMaxCameraRangeM;
  const std::vector<cv::Point2d> box = {
      {c.x - r, c.y - r}, {c.x + r, c.y - r}, {c.x + r, c.y + r}, {c.x - r, c.y + r}};
  const double want_north = ConvexIntersectionArea(strip(0, 480), box);
  const double got_north = std::abs(core::SignedArea(north.footprint_m));
  EXPECT_GT(want_north, 1000);  // ~ thousands of m^2 of campus road and lawn
  EXPECT_NEAR(got_north, want_north, 0.005 * want_north);
  // The overlap of the two: full-view columns 288-480.
  const core::Polygon2d both = ClipToImage(*east.view->ground, 480, 576, north.footprint_m);
  const double want_both = ConvexIntersectionArea(strip(288, 480), box);
  EXPECT_NEAR(std::abs(core::SignedArea(both)), want_both, 0.005 * want_both);
  // A point seen by both, one seen by north only, one by neither.
  EXPECT_TRUE(core::PointInPolygon(both, FullToM(full, {{400, 300}})[0]));
  EXPECT_FALSE(core::PointInPolygon(both, FullToM(full, {{100, 300}})[0]));
  EXPECT_TRUE(core::PointInPolygon(north.footprint_m, FullToM(full, {{100, 300}})[0]));
  EXPECT_FALSE(core::PointInPolygon(north.footprint_m, FullToM(full, {{700, 300}})[0]));
  EXPECT_TRUE(InFrontOfCamera(*north.view->ground, {0, 20}));
  EXPECT_FALSE(InFrontOfCamera(*north.view->ground, {0, -50}));  // behind the camera's foot
}

const char* kTwoCams = R"(name: t
crosswalks:
  - {id: cw, polygon_m: [[0, 10], [4, 10], [4, 14], [0, 14]], entrance_m: [[0, 10], [4, 10]]}
lanes:
  - {id: l, centerline_m: [[-20, 12], [20, 12]]}
cameras:
  - id: a
    image_size_px: [100, 100]
    ground_plane:
      points: [{px: [0, 100], m: [0, 0]}, {px: [100, 100], m: [10, 0]}, {px: [100, 0], m: [10, 10]},
               {px: [0, 0], m: [0, 10]}]
)";

TEST(Cameras, AffineCameraViewIsHandComputable) {
  const Site s = LoadSite(Write("two.yaml", kTwoCams));
  const Site& v = *s.cameras.at(0).view;
  // px = (10 x, 100 - 10 y); the crosswalk [0,4]x[10,14] is cut at the image's top edge y = 10:
  // nothing of it but its bottom edge is in the image (zero area): not drawn, entrance kept.
  ASSERT_EQ(v.crosswalks.size(), 1u);
  EXPECT_TRUE(v.crosswalks[0].polygon_px.empty());
  ASSERT_EQ(v.crosswalks[0].entrances.size(), 1u);
  EXPECT_NEAR(v.crosswalks[0].entrances[0].p2_px.x, 40, 1e-9);
  EXPECT_NEAR(v.crosswalks[0].entrances[0].p2_px.y, 0, 1e-9);
  // The footprint is the image's 10 m x 10 m square.
  EXPECT_NEAR(std::abs(core::SignedArea(s.cameras[0].footprint_m)), 100, 1e-6);
  // A square half inside: [5, 15] x [5, 15] -> [5, 10] x [5, 10], 25 m^2, pixels [50, 100]x[0, 50].
  const core::Polygon2d half =
      ClipToImage(*v.ground, 100, 100, {{5, 5}, {15, 5}, {15, 15}, {5, 15}});
  EXPECT_NEAR(std::abs(core::SignedArea(half)), 25, 1e-9);
  // An affine ground plane has no horizon: the lane, y = 12, maps to v = -20 in full.
  ASSERT_EQ(v.lanes.size(), 1u);
  EXPECT_NEAR(v.lanes[0].centerline_px[0].y, -20, 1e-9);
}

TEST(Cameras, ErrorsNameTheFileKeyAndCamera) {
  const std::string cam =
      "cameras:\n  - id: a\n    image_size_px: [100, 100]\n    ground_plane:\n      points: "
      "[{px: [0, 100], m: [0, 0]}, {px: [100, 100], m: [10, 0]}, {px: [100, 0], m: [10, 10]}, "
      "{px: [0, 0], m: [0, 10]}]\n";
  EXPECT_EQ(ErrorOf(cam), "");
  EXPECT_NE(ErrorOf("image_size_px: [100, 100]\n" + cam)
                .find("image_size_px: a site with cameras: has this per camera "
                      "(cameras[i].image_size_px)"),
            std::string::npos);
  EXPECT_NE(ErrorOf(cam + cam.substr(9)).find("cameras[1].id: camera id 'a' is used twice"),
            std::string::npos);
  std::string bad_id = cam;
  bad_id.replace(bad_id.find("id: a"), 5, "id: a b");
  EXPECT_NE(ErrorOf(bad_id).find("cameras[0].id: 'a b': a camera id is [A-Za-z0-9_-]+"),
            std::string::npos);
  EXPECT_NE(ErrorOf("cameras:\n  - {id: a, image_size_px: [100, 100]}\n")
                .find("cameras[0]: missing key 'ground_plane'"),
            std::string::npos);
  EXPECT_NE(ErrorOf(cam + "    entrance_px: {nope: [[1, 1], [2, 2]]}\n")
                .find("cameras[0].entrance_px.nope: no crosswalk 'nope' in the site"),
            std::string::npos);
  EXPECT_NE(ErrorOf(cam + "    mask_px: [[0, 0], [200, 0], [0, 50]]\n")
                .find("cameras[0].mask_px[1]: point (200.000000, 0.000000) is outside the image"),
            std::string::npos);
  // Crosswalks of a multi-camera site are in metres: a pixel key is unknown there.
  const std::string e =
      ErrorOf(cam + "crosswalks:\n  - {id: c, polygon_px: [[0, 0], [1, 0], [1, 1]]}\n");
  EXPECT_NE(
      e.find(
          "crosswalks[0].polygon_px: unknown key (known: entrance_m, id, polygon_m, signal_group)"),
      std::string::npos)
      << e;
  // `cameras: []` is a map of the intersection whose cameras are still to be added.
  const Site map =
      LoadSite(Write("map.yaml", "cameras: []\n" + std::string(kTwoCams).substr(
                                                       0, std::string(kTwoCams).find("cameras:"))));
  EXPECT_TRUE(map.MultiCamera());
  EXPECT_TRUE(map.cameras.empty());
  EXPECT_EQ(map.crosswalks.size(), 1u);
  // Every message starts with the file and line.
  EXPECT_EQ(ErrorOf(cam + cam.substr(9)).rfind(testing::TempPath("bad-cams.yaml") + ":", 0), 0u);
}

TEST(Cameras, RunRefusesAMultiCameraSiteNamingSiteCheck) {
  try {
    pipeline::LoadRunConfig(Src("sites/vtest-2cam.yaml"), "");
    FAIL() << "a multi-camera site must be refused by the one-camera runner";
  } catch (const core::Error& e) {
    EXPECT_NE(std::string(e.what()).find("cameras: a multi-camera site"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("p2cws site check --site"), std::string::npos);
  }
}

}  // namespace
}  // namespace p2cws::site
