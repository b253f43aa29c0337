// Site files: what a valid file gives (homography error, mapped polygons, label map) and what
// a broken one is told (file, line, key).
#include <gtest/gtest.h>

#include <fstream>

#include "common/test_paths.h"
#include "core/error.h"
#include "site/site.h"

namespace p2cws::site {
namespace {

std::string Write(const std::string& name, const std::string& text) {
  std::string path = testing::TempPath(name);
  std::ofstream(path) << text;
  return path;
}

// The error message of loading `text`, or "" when it loads.
std::string ErrorOf(const std::string& text) {
  try {
    LoadSite(Write("bad.yaml", text));
  } catch (const core::Error& e) {
    return e.what();
  }
  return "";
}

const char* kGood = R"(name: test
image_size_px: [800, 600]
ground_plane:
  points:
    - {px: [0, 600], m: [0, 0]}
    - {px: [800, 600], m: [8, 0]}
    - {px: [800, 0], m: [8, 6]}
    - {px: [0, 0], m: [0, 6]}
crosswalks:
  - id: cw1
    entrance_px: [[100, 500], [200, 500]]
    polygon_px: [[100, 500], [200, 500], [200, 300], [100, 300]]
  - id: cw2
    entrance_px: [[[300, 500], [400, 500]], [[300, 300], [400, 300]]]
regions:
  - {label: road, ade20k: 6, polygon_px: [[0, 300], [800, 300], [800, 500], [0, 500]]}
roads:
  - {id: main, polygon_px: [[0, 300], [800, 300], [800, 500], [0, 500]]}
lanes:
  - {id: east, centerline_px: [[0, 400], [800, 400]], width_m: 3.0}
reference_position: {lat_deg: 48.1, lon_deg: 11.5}
detector: {score_threshold: 0.25}
)";

TEST(Site, LoadsAndMapsThroughTheHomography) {
  const Site s = LoadSite(Write("good.yaml", kGood));
  EXPECT_EQ(s.width_px, 800);
  ASSERT_TRUE(s.ground.has_value());
  EXPECT_LT(s.ground->rms_error_m, 1e-9);  // an exact affine map
  const cv::Point2d m = s.ground->ToM({400, 300});
  EXPECT_NEAR(m.x, 4.0, 1e-9);
  EXPECT_NEAR(m.y, 3.0, 1e-9);
  ASSERT_EQ(s.crosswalks.size(), 2u);
  EXPECT_EQ(s.crosswalks[1].entrances.size(), 2u);
  ASSERT_EQ(s.crosswalks[0].polygon_m.size(), 4u);
  EXPECT_NEAR(s.crosswalks[0].polygon_m[2].y, 3.0, 1e-9);  // (200, 300) px -> (2, 3) m
  EXPECT_NEAR(s.lanes[0].centerline_m[1].x, 8.0, 1e-9);
  EXPECT_EQ(s.lanes[0].width_m, 3.0);
  EXPECT_EQ(s.SemanticAt(10, 400), 6);
  EXPECT_EQ(s.SemanticAt(10, 100), 11);  // default: sidewalk
  EXPECT_EQ(s.SemanticAt(-1, 100), -1);
  EXPECT_TRUE(s.InRoadPx({150, 450}));
  EXPECT_FALSE(s.InRoadPx({150, 550}));
  EXPECT_EQ(s.reference->lat_deg, 48.1);
  EXPECT_DOUBLE_EQ(s.heights.bus_m, 2.5);  // Table I default
}

TEST(Site, ReprojectionErrorIsReported) {
  // Five pairs, one of them 0.1 m off: a least-squares fit leaves a non-zero error.
  std::vector<GroundPlane::Pair> p = {{{0, 600}, {0, 0}},
                                      {{800, 600}, {8, 0}},
                                      {{800, 0}, {8, 6}},
                                      {{0, 0}, {0, 6}},
                                      {{400, 300}, {4.1, 3}}};
  const GroundPlane g = FitGroundPlane(p, "test");
  EXPECT_GT(g.rms_error_m, 0.01);
  EXPECT_LT(g.rms_error_m, 0.1);
  EXPECT_GE(g.max_error_m, g.rms_error_m);
}

TEST(Site, ErrorsNameFileLineAndKey) {
  std::string e = ErrorOf("image_size_px: [800, 600]\ncrosswalk: []\n");
  EXPECT_NE(e.find("bad.yaml:2: crosswalk: unknown key"), std::string::npos) << e;
  e = ErrorOf("name: x\n");
  EXPECT_NE(e.find("missing key 'image_size_px'"), std::string::npos) << e;
  e = ErrorOf(
      "image_size_px: [800, 600]\ncrosswalks:\n  - id: a\n    polygon_px: [[0, 0], [10, 0]]\n");
  EXPECT_NE(e.find("crosswalks[0]: missing key 'entrance_px'"), std::string::npos) << e;
  // A bow tie: self-intersecting.
  e = ErrorOf(
      "image_size_px: [800, 600]\nregions:\n  - {label: r, ade20k: 6, polygon_px: [[0, 0], [100, "
      "100], [100, 0], [0, 90]]}\n");
  EXPECT_NE(e.find("bad.yaml:3: regions[0].polygon_px: is self-intersecting"), std::string::npos)
      << e;
  // Collinear homography points.
  e = ErrorOf(
      "image_size_px: [800, 600]\nground_plane:\n  points:\n    - {px: [0, 0], m: [0, 0]}\n"
      "    - {px: [100, 100], m: [1, 0]}\n    - {px: [200, 200], m: [2, 1]}\n"
      "    - {px: [300, 300], m: [0, 3]}\n");
  EXPECT_NE(e.find("ground_plane.points"), std::string::npos) << e;
  EXPECT_NE(e.find("collinear"), std::string::npos) << e;
  // Three of four collinear.
  e = ErrorOf(
      "image_size_px: [800, 600]\nground_plane:\n  points:\n    - {px: [0, 0], m: [0, 0]}\n"
      "    - {px: [100, 0], m: [1, 0]}\n    - {px: [200, 0], m: [2, 0]}\n"
      "    - {px: [0, 300], m: [0, 3]}\n");
  EXPECT_NE(e.find("no three may be collinear"), std::string::npos) << e;
  // A point outside the image; a text where a number belongs; a duplicate id.
  e = ErrorOf(
      "image_size_px: [800, 600]\ncrosswalks:\n  - {id: a, entrance_px: [[0, 0], [900, 0]]}\n");
  EXPECT_NE(e.find("crosswalks[0].entrance_px[1]"), std::string::npos) << e;
  EXPECT_NE(e.find("outside the image"), std::string::npos) << e;
  e = ErrorOf("image_size_px: [800, wide]\n");
  EXPECT_NE(e.find("image_size_px[1]: expected a number, got 'wide'"), std::string::npos) << e;
  e = ErrorOf(
      "image_size_px: [800, 600]\nroads:\n  - {id: a, polygon_px: [[0, 0], [10, 0], [0, 10]]}\n"
      "lanes:\n  - {id: a, centerline_px: [[0, 0], [10, 0]]}\n");
  EXPECT_NE(e.find("id 'a' is used twice"), std::string::npos) << e;
  e = ErrorOf(
      "image_size_px: [800, 600]\nregions:\n  - {label: r, ade20k: 200, polygon_px: [[0, 0], [10, "
      "0], [0, 10]]}\n");
  EXPECT_NE(e.find("ADE20K"), std::string::npos) << e;
  e = ErrorOf("image_size_px: [800, 600\n");
  EXPECT_NE(e.find("YAML error"), std::string::npos) << e;
}

// Site metres are ENU (right-handed, z up): a frame with y pointing south (towards the camera
// here) is mirrored in the image and rejected, naming the point; the same pairs with y north load.
// Issue 22: lane successors, signal groups and stop lines; the lane graph's problems named with
// file, line and key.
TEST(Site, LaneGraphKeys) {
  const std::string base =
      "image_size_px: [800, 600]\n"
      "crosswalks:\n"
      "  - {id: cw, entrance_px: [[1, 1], [5, 1]], polygon_m: [[-2, -3], [2, -3], [2, 3], [-2, 3]],"
      " signal_group: 3}\n"
      "lanes:\n"
      "  - {id: in, centerline_m: [[-80, -1.75], [-8, -1.75]], next: [out, left], signal_group: 1,"
      " stop_line_m: [[-8, -3.5], [-8, 0]]}\n"
      "  - {id: out, centerline_m: [[-8, -1.75], [80, -1.75]]}\n"
      "  - {id: left, centerline_m: [[-8, -1.75], [1.75, 8], [1.75, 80]]}\n";
  const Site s = LoadSite(Write("lanes.yaml", base));
  ASSERT_EQ(s.lanes.size(), 3u);
  EXPECT_EQ(s.lanes[0].next, (std::vector<std::string>{"out", "left"}));
  EXPECT_EQ(*s.lanes[0].signal_group, 1);
  EXPECT_EQ(s.lanes[0].stop_line_m[0], cv::Point2d(-8, -3.5));
  EXPECT_FALSE(s.lanes[1].signal_group);
  EXPECT_EQ(*s.crosswalks[0].signal_group, 3);

  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = base;
    t.replace(t.find(from), from.size(), to);
    return ErrorOf(t);
  };
  std::string e = with("next: [out, left]", "next: [out, lfet]");
  EXPECT_NE(e.find("bad.yaml:5: lanes[0].next[1]: lane 'in': no lane 'lfet' in the site"),
            std::string::npos)
      << e;
  e = with("[[-8, -1.75], [80, -1.75]]}", "[[-8, -1.75], [80, -1.75]], next: [in]}");
  EXPECT_NE(e.find("bad.yaml:6: lanes[1].next[0]: lane 'in' starts 160 m from the end of lane "
                   "'out'"),
            std::string::npos)
      << e;
  e = with("[1.75, 80]]}",
           "[1.75, 80], [-80, -1.75]]}\n  - {id: x, centerline_m: [[0, 0], [1, 0]]}");
  EXPECT_EQ(e, "");  // a lane ending where `in` starts is fine while no `next` closes a loop
  e = with("[1.75, 80]]}", "[1.75, 40], [-80, -1.75]], next: [in]}");
  EXPECT_NE(e.find("bad.yaml:7: lanes[2].next[0]: the lanes form a cycle: 'in' -> 'left' -> 'in'"),
            std::string::npos)
      << e;
  e = with("signal_group: 1,", "signal_group: 256,");
  EXPECT_NE(e.find("bad.yaml:5: lanes[0].signal_group: must be in 0..255"), std::string::npos) << e;
  e = with("[[-8, -3.5], [-8, 0]]", "[[-8, -3.5], [-8, -3.5]]");
  EXPECT_NE(e.find("lanes[0].stop_line_m: the two points are less than 0.1 m apart"),
            std::string::npos)
      << e;
  e = with("signal_group: 3}", "signal_group: x}");
  EXPECT_NE(e.find("bad.yaml:3: crosswalks[0].signal_group: expected a number"), std::string::npos)
      << e;
}

TEST(Site, MirroredMetreFrameIsRejected) {
  const std::string mirrored =
      "image_size_px: [800, 600]\nground_plane:\n  points:\n    - {px: [0, 600], m: [0, 6]}\n"
      "    - {px: [800, 600], m: [8, 6]}\n    - {px: [800, 0], m: [8, 0]}\n"
      "    - {px: [0, 0], m: [0, 0]}\n";
  const std::string e = ErrorOf(mirrored);
  EXPECT_NE(e.find("ground_plane.points"), std::string::npos) << e;
  EXPECT_NE(e.find("mirrored at points[0]"), std::string::npos) << e;
  EXPECT_NE(e.find("ENU"), std::string::npos) << e;
  std::string upright = mirrored;
  for (auto [from, to] : {std::pair<std::string, std::string>{"m: [0, 6]", "m: [0, #]"},
                          {"m: [0, 0]", "m: [0, 6]"},
                          {"m: [0, #]", "m: [0, 0]"},
                          {"m: [8, 6]", "m: [8, #]"},
                          {"m: [8, 0]", "m: [8, 6]"},
                          {"m: [8, #]", "m: [8, 0]"}})
    upright.replace(upright.find(from), from.size(), to);
  EXPECT_EQ(ErrorOf(upright), "");
}

TEST(Site, VideoSizeMismatchNamesBoth) {
  const Site s = LoadSite(Write("good.yaml", kGood));
  EXPECT_NO_THROW(CheckImageSize(s, 800, 600, "v.avi"));
  try {
    CheckImageSize(s, 768, 576, "v.avi");
    FAIL() << "no error";
  } catch (const core::Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("good.yaml: image_size_px"), std::string::npos) << m;
    EXPECT_NE(m.find("800x600"), std::string::npos) << m;
    EXPECT_NE(m.find("768x576"), std::string::npos) << m;
  }
}

}  // namespace
}  // namespace p2cws::site
