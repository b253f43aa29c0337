// Eq. (5) of the paper: the knowledge-based distance between two objects seen in one image,
// from their pixel heights and the mean real heights of their classes (Table I), for a site
// without a ground-plane homography:
//   d = 1/2 (H1 / h1 + H2 / h2) |(u1, v1) - (u2, v2)|
// Table I's heights are site::ObjectHeights (site/site.h).
#pragma once

#include <opencv2/core/types.hpp>

namespace p2cws::features {

// Distance in metres between image points p1 and p2 of objects with pixel heights h1_px, h2_px
// and mean heights H1_m, H2_m.
double KnowledgeBaseDistanceM(const cv::Point2d& p1, double h1_px, double H1_m,
                              const cv::Point2d& p2, double h2_px, double H2_m);

}  // namespace p2cws::features
