// Small 2D geometry shared by the site model, the warning engine and the V2X stack: polygons,
// segments and polylines in one plane (image pixels or ground-plane metres — the caller's frame;
// these functions are unit-agnostic). Points are cv::Point2d (x, y).
//
// Conventions: a polygon is its vertex list, implicitly closed (last -> first), either winding.
// A polyline is an open vertex list with >= 2 points. All functions are pure, allocation-free
// (except where they return a vector) and thread-safe.
#pragma once

#include <opencv2/core/matx.hpp>
#include <opencv2/core/types.hpp>
#include <string>
#include <vector>

namespace p2cws::core {

using Polygon2d = std::vector<cv::Point2d>;
using Polyline2d = std::vector<cv::Point2d>;

double Cross(const cv::Point2d& a, const cv::Point2d& b);  // a.x b.y - a.y b.x
// sqrt(a² + b²) from IEEE-exact operations only (× + √, and power-of-two scaling far from 1):
// the same bits on every CPU. std::hypot is not: glibc computes it with FMA where the target has
// FMA (aarch64 always, x86-64's baseline never), so noisy warning scenarios decided differently
// on arm64 (docs/INSTALL.md). Use this, not std::hypot, for anything a decision depends on.
double Hypot(double a, double b);
double Norm(const cv::Point2d& a);  // Hypot(a.x, a.y)

// Shoelace formula; > 0 for counter-clockwise in a y-up frame (clockwise on screen, y down).
double SignedArea(const Polygon2d& poly);

// Even-odd rule; points on the boundary count as inside.
bool PointInPolygon(const Polygon2d& poly, const cv::Point2d& p);

// Closed segments [a, b] and [c, d] share at least one point (touching counts).
bool SegmentsIntersect(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c,
                       const cv::Point2d& d);

// Why a polygon is not simple, or empty when it is: fewer than 3 vertices, repeated consecutive
// vertices, zero area, or two non-adjacent edges that touch or cross ("edges 1-2 and 3-4
// cross"; vertex indices 0-based).
std::string PolygonProblem(const Polygon2d& poly);

double DistancePointSegment(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b);
// 0 inside (or on) the polygon, else the distance to the nearest edge.
double DistancePointPolygon(const cv::Point2d& p, const Polygon2d& poly);

// Vertex mean (not the area centroid), for labels and rough centres.
cv::Point2d VertexMean(const Polygon2d& poly);

// Parameter t in (0, 1] along [a, b] where the segment first enters the polygon (t = 0 when a
// is inside); a negative value when the segment never touches it.
double SegmentEntryParam(const cv::Point2d& a, const cv::Point2d& b, const Polygon2d& poly);

double PolylineLength(const Polyline2d& line);

// The part of `poly` where a x + b y + c >= 0 (h = {a, b, c}), by Sutherland-Hodgman: exact for a
// convex polygon; a concave one may come back with degenerate (zero-width) edges along the line.
// Empty when no part is on that side.
Polygon2d ClipPolygonHalfPlane(const Polygon2d& poly, const cv::Vec3d& h);

// Nearest point of a polyline to p: arc length s from the first vertex, signed lateral offset
// (> 0 to the left of the driving direction in a y-up frame), the point, the unit tangent there,
// and the segment index.
struct PolylineProjection {
  double s = 0;
  double lateral = 0;
  cv::Point2d point;
  cv::Point2d tangent{1, 0};
  int segment = 0;
};
PolylineProjection ProjectOntoPolyline(const Polyline2d& line, const cv::Point2d& p);

// The point at arc length s (clamped to [0, length]; beyond the ends the line is extended along
// the first / last segment so that predictions can run past the end) and its unit tangent.
cv::Point2d PointAtArcLength(const Polyline2d& line, double s, cv::Point2d* tangent = nullptr);

}  // namespace p2cws::core
