#include "core/geometry2d.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace p2cws::core {

namespace {
// Orientation of (a, b, c): > 0 counter-clockwise (y up), < 0 clockwise, 0 collinear, with a
// tolerance relative to the coordinates so that pixel and metre inputs behave alike.
int Orient(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  const double v = Cross(b - a, c - a);
  const double scale = std::max(
      {std::abs(b.x - a.x), std::abs(b.y - a.y), std::abs(c.x - a.x), std::abs(c.y - a.y), 1e-300});
  if (std::abs(v) <= 1e-12 * scale * scale) return 0;
  return v > 0 ? 1 : -1;
}
bool OnSegment(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& p) {
  return std::min(a.x, b.x) <= p.x && p.x <= std::max(a.x, b.x) && std::min(a.y, b.y) <= p.y &&
         p.y <= std::max(a.y, b.y);
}
}  // namespace

double Cross(const cv::Point2d& a, const cv::Point2d& b) { return a.x * b.y - a.y * b.x; }
double Hypot(double a, double b) {
  a = std::fabs(a);
  b = std::fabs(b);
  if (std::isinf(a) || std::isinf(b)) return std::numeric_limits<double>::infinity();
  const double m = std::max(a, b);  // NaN propagates through the sum below
  if (m > 0x1p500 || (m > 0 && m < 0x1p-500)) {
    int e = 0;
    std::frexp(m, &e);
    a = std::ldexp(a, -e);
    b = std::ldexp(b, -e);
    return std::ldexp(std::sqrt(a * a + b * b), e);
  }
  return std::sqrt(a * a + b * b);
}

double Norm(const cv::Point2d& a) { return Hypot(a.x, a.y); }

double SignedArea(const Polygon2d& poly) {
  double a = 0;
  for (size_t i = 0, n = poly.size(); i < n; ++i) a += Cross(poly[i], poly[(i + 1) % n]);
  return 0.5 * a;
}

bool PointInPolygon(const Polygon2d& poly, const cv::Point2d& p) {
  const size_t n = poly.size();
  if (n < 3) return false;
  bool inside = false;
  for (size_t i = 0, j = n - 1; i < n; j = i++) {
    const cv::Point2d &a = poly[i], &b = poly[j];
    if (Orient(a, b, p) == 0 && OnSegment(a, b, p)) return true;  // boundary
    if ((a.y > p.y) != (b.y > p.y)) {
      const double x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
      if (p.x < x) inside = !inside;
    }
  }
  return inside;
}

bool SegmentsIntersect(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c,
                       const cv::Point2d& d) {
  const int o1 = Orient(a, b, c), o2 = Orient(a, b, d), o3 = Orient(c, d, a), o4 = Orient(c, d, b);
  if (o1 != o2 && o3 != o4) return true;
  if (o1 == 0 && OnSegment(a, b, c)) return true;
  if (o2 == 0 && OnSegment(a, b, d)) return true;
  if (o3 == 0 && OnSegment(c, d, a)) return true;
  if (o4 == 0 && OnSegment(c, d, b)) return true;
  return false;
}

std::string PolygonProblem(const Polygon2d& poly) {
  const size_t n = poly.size();
  if (n < 3) return "needs at least 3 vertices, has " + std::to_string(n);
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(poly[i].x) || !std::isfinite(poly[i].y))
      return "vertex " + std::to_string(i) + " is not finite";
    if (poly[i] == poly[(i + 1) % n])
      return "vertices " + std::to_string(i) + " and " + std::to_string((i + 1) % n) +
             " are the same point";
  }
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) continue;
      if (SegmentsIntersect(poly[i], poly[(i + 1) % n], poly[j], poly[(j + 1) % n])) {
        return "is self-intersecting: edges " + std::to_string(i) + "-" +
               std::to_string((i + 1) % n) + " and " + std::to_string(j) + "-" +
               std::to_string((j + 1) % n) + " cross";
      }
    }
  }
  if (std::abs(SignedArea(poly)) <= 0) return "has zero area (all vertices on one line)";
  // Adjacent edges folding back onto each other (a spike) also make the polygon non-simple.
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2d &p = poly[(i + n - 1) % n], &q = poly[i], &r = poly[(i + 1) % n];
    if (Orient(p, q, r) == 0 && (q - p).dot(r - q) < 0)
      return "folds back on itself at vertex " + std::to_string(i);
  }
  return {};
}

double DistancePointSegment(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d ab = b - a;
  const double len2 = ab.dot(ab);
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return Norm(p - (a + t * ab));
}

double DistancePointPolygon(const cv::Point2d& p, const Polygon2d& poly) {
  if (PointInPolygon(poly, p)) return 0;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0, n = poly.size(); i < n; ++i)
    best = std::min(best, DistancePointSegment(p, poly[i], poly[(i + 1) % n]));
  return best;
}

cv::Point2d VertexMean(const Polygon2d& poly) {
  cv::Point2d m(0, 0);
  for (const auto& v : poly) m += v;
  return poly.empty() ? m : m * (1.0 / static_cast<double>(poly.size()));
}

double SegmentEntryParam(const cv::Point2d& a, const cv::Point2d& b, const Polygon2d& poly) {
  if (PointInPolygon(poly, a)) return 0;
  double best = -1;
  const cv::Point2d r = b - a;
  for (size_t i = 0, n = poly.size(); i < n; ++i) {
    const cv::Point2d c = poly[i], s = poly[(i + 1) % n] - poly[i];
    const double den = Cross(r, s);
    if (den == 0) continue;  // parallel: an entry through a collinear edge also crosses another
    const double t = Cross(c - a, s) / den, u = Cross(c - a, r) / den;
    if (t >= 0 && t <= 1 && u >= 0 && u <= 1 && (best < 0 || t < best)) best = t;
  }
  return best;
}

Polygon2d ClipPolygonHalfPlane(const Polygon2d& poly, const cv::Vec3d& h) {
  Polygon2d out;
  const size_t n = poly.size();
  if (n == 0) return out;
  auto side = [&](const cv::Point2d& p) { return h[0] * p.x + h[1] * p.y + h[2]; };
  for (size_t i = 0; i < n; ++i) {
    const cv::Point2d& a = poly[i];
    const cv::Point2d& b = poly[(i + 1) % n];
    const double sa = side(a), sb = side(b);
    if (sa >= 0) out.push_back(a);
    if ((sa >= 0) != (sb >= 0)) {
      const double t = sa / (sa - sb);  // sa != sb here
      out.push_back(a + t * (b - a));
    }
  }
  if (out.size() < 3) out.clear();
  return out;
}

double PolylineLength(const Polyline2d& line) {
  double len = 0;
  for (size_t i = 1; i < line.size(); ++i) len += Norm(line[i] - line[i - 1]);
  return len;
}

PolylineProjection ProjectOntoPolyline(const Polyline2d& line, const cv::Point2d& p) {
  PolylineProjection best;
  if (line.empty()) return best;
  if (line.size() == 1) {
    best.point = line[0];
    return best;
  }
  double best_d = std::numeric_limits<double>::infinity(), s0 = 0;
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const cv::Point2d a = line[i], ab = line[i + 1] - line[i];
    const double len = Norm(ab);
    if (len <= 0) continue;
    const double t = std::clamp((p - a).dot(ab) / (len * len), 0.0, 1.0);
    const cv::Point2d q = a + t * ab;
    const double d = Norm(p - q);
    if (d < best_d) {
      best_d = d;
      best.s = s0 + t * len;
      best.point = q;
      best.tangent = ab * (1.0 / len);
      best.lateral = Cross(best.tangent, p - q);
      best.segment = static_cast<int>(i);
    }
    s0 += len;
  }
  return best;
}

cv::Point2d PointAtArcLength(const Polyline2d& line, double s, cv::Point2d* tangent) {
  if (tangent) *tangent = {1, 0};
  if (line.empty()) return {};
  double s0 = 0;
  int last = -1;
  cv::Point2d dir(1, 0);
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const cv::Point2d ab = line[i + 1] - line[i];
    const double len = Norm(ab);
    if (len <= 0) continue;
    dir = ab * (1.0 / len);
    // Before the start: extend the first segment backwards.
    if ((last < 0 && s < 0) || s <= s0 + len) {
      if (tangent) *tangent = dir;
      return line[i] + (s - s0) * dir;
    }
    last = static_cast<int>(i);
    s0 += len;
  }
  if (last < 0) return line[0];  // every segment degenerate
  // Past the end: extend the last segment.
  if (tangent) *tangent = dir;
  return line[last + 1] + (s - s0) * dir;
}

}  // namespace p2cws::core
