#include "solver/hull/hull_shape.h"

#include <algorithm>

namespace rowflow {

double HullShape::DisplacedVolume_m3(double freeboard_m) const {
  // Midpoint rule on a 2000 x 400 grid over the footprint box.
  const int nx = 2000, ny = 400;
  const Eigen::Vector2d lo = footprint_min_m(), hi = footprint_max_m();
  const double dx = (hi.x() - lo.x()) / nx, dy = (hi.y() - lo.y()) / ny;
  double v = 0.0;
  for (int i = 0; i < nx; ++i)
    for (int k = 0; k < ny; ++k)
      v += std::max(0.0, -freeboard_m - Depth(lo.x() + (i + 0.5) * dx, lo.y() + (k + 0.5) * dy,
                                             nullptr));
  return v * dx * dy;
}

}  // namespace rowflow
