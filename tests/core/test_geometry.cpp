// Hand-computed geometry and geodesy (core/geometry2d.h, core/geo.h).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/geo.h"
#include "core/geometry2d.h"

namespace p2cws::core {
namespace {

const Polygon2d kSquare = {{0, 0}, {4, 0}, {4, 4}, {0, 4}};  // counter-clockwise, y up

TEST(Geometry2d, HypotIsExactSqrtOfTheSumAndScalesAtTheExtremes) {
  EXPECT_EQ(Hypot(3, 4), 5);
  EXPECT_EQ(Hypot(-3, 4), 5);
  EXPECT_EQ(Hypot(0, 0), 0);
  EXPECT_EQ(Norm({0.1, 0.2}), std::sqrt(0.1 * 0.1 + 0.2 * 0.2));  // the same bits, by definition
  // Far from 1 the power-of-two scaling keeps it finite and exact to the ulp.
  EXPECT_DOUBLE_EQ(Hypot(3e300, 4e300), 5e300);
  EXPECT_DOUBLE_EQ(Hypot(3e-300, 4e-300), 5e-300);
  EXPECT_EQ(Hypot(std::numeric_limits<double>::infinity(), std::nan("")),
            std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(Hypot(1, std::nan(""))));
  // Bits fixed on every CPU (asserted under qemu-aarch64 by scripts/cross_arm64.sh).
  EXPECT_EQ(Hypot(1.1, 2.3), 0x1.465655f122ff6p+1);
}

TEST(Geometry2d, AreaAndContainment) {
  EXPECT_DOUBLE_EQ(SignedArea(kSquare), 16.0);
  EXPECT_DOUBLE_EQ(SignedArea({{0, 0}, {0, 4}, {4, 4}, {4, 0}}), -16.0);
  EXPECT_TRUE(PointInPolygon(kSquare, {2, 2}));
  EXPECT_TRUE(PointInPolygon(kSquare, {4, 2}));  // boundary counts
  EXPECT_TRUE(PointInPolygon(kSquare, {0, 0}));  // vertex
  EXPECT_FALSE(PointInPolygon(kSquare, {4.01, 2}));
  // Concave "U": the notch (2, 3) is outside.
  const Polygon2d u = {{0, 0}, {6, 0}, {6, 4}, {4, 4}, {4, 2}, {2, 2}, {2, 4}, {0, 4}};
  EXPECT_FALSE(PointInPolygon(u, {3, 3}));
  EXPECT_TRUE(PointInPolygon(u, {1, 3}));
  EXPECT_DOUBLE_EQ(DistancePointPolygon({3, 3}, u), 1.0);
  EXPECT_DOUBLE_EQ(DistancePointPolygon({7, 0}, u), 1.0);
  EXPECT_DOUBLE_EQ(DistancePointPolygon({1, 1}, u), 0.0);
}

TEST(Geometry2d, SimplePolygonChecks) {
  EXPECT_EQ(PolygonProblem(kSquare), "");
  // Bow tie: edges 0-1 and 2-3 cross.
  EXPECT_NE(PolygonProblem({{0, 0}, {4, 4}, {4, 0}, {0, 3}}).find("self-intersecting"),
            std::string::npos);
  EXPECT_NE(PolygonProblem({{0, 0}, {1, 1}}).find("at least 3"), std::string::npos);
  EXPECT_NE(PolygonProblem({{0, 0}, {1, 1}, {2, 2}}).find("zero area"), std::string::npos);
  EXPECT_NE(PolygonProblem({{0, 0}, {0, 0}, {2, 2}, {0, 2}}).find("same point"), std::string::npos);
}

TEST(Geometry2d, Segments) {
  EXPECT_TRUE(SegmentsIntersect({0, 0}, {2, 2}, {0, 2}, {2, 0}));
  EXPECT_TRUE(SegmentsIntersect({0, 0}, {2, 0}, {2, 0}, {3, 5}));   // touching end points
  EXPECT_FALSE(SegmentsIntersect({0, 0}, {1, 0}, {2, 0}, {3, 0}));  // collinear, apart
  EXPECT_DOUBLE_EQ(DistancePointSegment({1, 1}, {0, 0}, {2, 0}), 1.0);
  EXPECT_DOUBLE_EQ(DistancePointSegment({3, 4}, {0, 0}, {0, 0}), 5.0);
  // Segment from (-2, 2) to (6, 2) enters the square at x = 0: t = 2 / 8.
  EXPECT_DOUBLE_EQ(SegmentEntryParam({-2, 2}, {6, 2}, kSquare), 0.25);
  EXPECT_DOUBLE_EQ(SegmentEntryParam({2, 2}, {6, 2}, kSquare), 0.0);
  EXPECT_LT(SegmentEntryParam({-2, 5}, {6, 5}, kSquare), 0.0);
}

TEST(Geometry2d, PolylineProjectionAndArcLength) {
  // An L: east 10 m, then north 10 m (a left turn).
  const Polyline2d l = {{0, 0}, {10, 0}, {10, 10}};
  EXPECT_DOUBLE_EQ(PolylineLength(l), 20.0);
  PolylineProjection p = ProjectOntoPolyline(l, {4, 1});
  EXPECT_DOUBLE_EQ(p.s, 4.0);
  EXPECT_DOUBLE_EQ(p.lateral, 1.0);  // left of the eastbound direction
  EXPECT_EQ(p.segment, 0);
  p = ProjectOntoPolyline(l, {11, 5});
  EXPECT_DOUBLE_EQ(p.s, 15.0);
  EXPECT_DOUBLE_EQ(p.lateral, -1.0);  // right of the northbound direction
  EXPECT_DOUBLE_EQ(p.tangent.y, 1.0);
  cv::Point2d t;
  cv::Point2d q = PointAtArcLength(l, 15.0, &t);
  EXPECT_DOUBLE_EQ(q.x, 10.0);
  EXPECT_DOUBLE_EQ(q.y, 5.0);
  EXPECT_DOUBLE_EQ(t.y, 1.0);
  q = PointAtArcLength(l, 25.0, &t);  // extended past the end
  EXPECT_DOUBLE_EQ(q.y, 15.0);
  q = PointAtArcLength(l, -3.0, &t);  // extended before the start
  EXPECT_DOUBLE_EQ(q.x, -3.0);
  EXPECT_DOUBLE_EQ(t.x, 1.0);
}

TEST(Geo, TangentPlaneDistancesMatchEllipsoidRadii) {
  // 0.001 degree steps; expected values from the WGS84 radii of curvature (M, N cos(lat)),
  // computed independently: at the equator 110.574 m north, 111.319 m east; at 48 N 111.190 m
  // north, 74.625 m east. The tangent plane differs from the arc by < 1 mm at this range.
  LocalTangentPlane eq({0, 0});
  cv::Point2d xy = eq.ToLocalM({0.001, 0});
  EXPECT_NEAR(xy.y, 110.5743, 2e-3);
  EXPECT_NEAR(xy.x, 0.0, 1e-9);
  xy = eq.ToLocalM({0, 0.001});
  EXPECT_NEAR(xy.x, 111.3195, 2e-3);
  LocalTangentPlane munich({48, 11});
  xy = munich.ToLocalM({48, 11.001});
  EXPECT_NEAR(xy.x, 74.6254, 2e-3);
  xy = munich.ToLocalM({48.001, 11});
  EXPECT_NEAR(xy.y, 111.1903, 2e-3);
}

TEST(Geo, RoundTripAndHeading) {
  LocalTangentPlane ltp({37.5665, 126.9780});
  for (const cv::Point2d p :
       {cv::Point2d(0, 0), cv::Point2d(123.4, -56.7), cv::Point2d(-800, 900)}) {
    const cv::Point2d back = ltp.ToLocalM(ltp.ToGeo(p));
    EXPECT_NEAR(back.x, p.x, 1e-6);
    EXPECT_NEAR(back.y, p.y, 1e-6);
  }
  EXPECT_FALSE(ValidGeoPosition({91, 0}));
  EXPECT_FALSE(ValidGeoPosition({std::nan(""), 0}));
  const cv::Point2d east = DirectionFromHeadingDeg(90);
  EXPECT_NEAR(east.x, 1.0, 1e-12);
  EXPECT_NEAR(east.y, 0.0, 1e-12);
  EXPECT_NEAR(HeadingDegFromDirection({0, -1}), 180.0, 1e-12);
  EXPECT_NEAR(HeadingDegFromDirection({-1, 0}), 270.0, 1e-12);
}

}  // namespace
}  // namespace p2cws::core
