#include "solver/hull/hull_forces.h"

#include <cmath>

#include "solver/linalg/smooth_step.h"

namespace rowflow {

HullLoads ComputeHullLoads(const HullSamples& s, const Eigen::VectorXd& area,
                           const Eigen::VectorXd& head, double g, double rho,
                           const Eigen::Vector2d& ref, double d_w) {
  HullLoads loads;
  const int q = s.samples_per_cell;
  for (size_t slot = 0; slot < s.cells.size(); ++slot) {
    const int i = s.cells[slot];
    const double w = area[i] / q;
    for (int k = 0; k < q; ++k) {
      const size_t idx = slot * q + k;
      const double depth = head[i] - s.psi_m[idx];
      if (depth <= 0) continue;
      const double p = rho * g * depth;  // Pa
      const Eigen::Vector3d f = w * p * Eigen::Vector3d(-s.grad_psi[idx].x(), -s.grad_psi[idx].y(), 1.0);
      loads.force_N += f;
      loads.pitch_moment_Nm +=
          (s.points_m[idx].x() - ref.x()) * f.z() - (s.psi_m[idx] - ref.y()) * f.x();
      loads.wetted_plan_area_m2 += w;
      const double wet = d_w > 0 ? SmoothStep5(depth / d_w) : 1.0;
      loads.wetted_area_m2 += w * std::sqrt(1.0 + s.grad_psi[idx].squaredNorm()) * wet;
      loads.displaced_volume_m3 += w * depth;
    }
  }
  return loads;
}

}  // namespace rowflow
