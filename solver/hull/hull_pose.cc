#include "solver/hull/hull_pose.h"

#include <cmath>

namespace rowflow {

double EvaluatePsi(const HullShape& shape, const HullPose& pose, double x_m, double y_m,
                   Eigen::Vector2d* gradient) {
  const double c = std::cos(pose.pitch_rad), s = std::sin(pose.pitch_rad);
  const double dx = x_m - pose.x_m, y_b = y_m - pose.y_m;
  Eigen::Vector2d g;
  double x_b = dx / c;
  double r = shape.Depth(x_b, y_b, &g);
  // Fixed point of x_b = (dx + r(x_b) sin) / cos, to round-off (at most six
  // iterations; contraction |dr/dx_b tan(phi)|).
  for (int it = 0; it < 6 && s != 0.0; ++it) {
    const double next = (dx + r * s) / c;
    const bool settled = std::abs(next - x_b) <= 1e-15 * (1.0 + std::abs(x_b));
    x_b = next;
    r = shape.Depth(x_b, y_b, &g);
    if (settled) break;
  }
  if (gradient) {
    const double denom = c - g.x() * s;
    const double dxb_dx = 1.0 / denom;
    const double dxb_dy = g.y() * s / denom;
    const double dpsi_dxb = s + g.x() * c;
    *gradient << dpsi_dxb * dxb_dx, dpsi_dxb * dxb_dy + g.y() * c;
  }
  return pose.z_m + x_b * s + r * c;
}

}  // namespace rowflow
