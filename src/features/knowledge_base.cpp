#include "features/knowledge_base.h"

#include "core/geometry2d.h"

namespace p2cws::features {

double KnowledgeBaseDistanceM(const cv::Point2d& p1, double h1_px, double H1_m,
                              const cv::Point2d& p2, double h2_px, double H2_m) {
  return 0.5 * (H1_m / h1_px + H2_m / h2_px) * core::Norm(p1 - p2);
}

}  // namespace p2cws::features
