#include "adjoint/hull_coupling_linearization.h"

namespace rowflow::adjoint {

HullCouplingGeometry LinearizeHullCoupling(const HullShape& shape, const HullPose& pose,
                                           const HullSamples& samples, const std::vector<int>& dofs,
                                           bool boat_fixed, const Eigen::Vector2d& o,
                                           const std::vector<char>* needed) {
  const int m = static_cast<int>(dofs.size());
  const size_t ns = samples.psi_m.size();
  HullCouplingGeometry g;
  g.psi_sensitivity.setZero(ns, m);
  g.force_arm.setZero(ns, m);
  g.force_arm_derivative.setZero(ns, m * m);
  g.force_arm_origin.setZero(ns, 2 * m);
  // d pose / dq_a: surge moves the hull only in the inertial frame.
  Eigen::Matrix3d dpose = Eigen::Matrix3d::Identity();
  if (boat_fixed) dpose(0, 0) = 0.0;
  for (size_t k = 0; k < ns; ++k) {
    if (needed && !(*needed)[k]) continue;
    const Eigen::Vector2d& p = samples.points_m[k];
    const PsiPoseDerivatives d = EvaluatePsiPoseDerivatives(shape, pose, p.x(), p.y());
    const double psi = samples.psi_m[k], psi_x = samples.grad_psi[k].x();
    for (int b = 0; b < m; ++b) {
      const Eigen::Vector3d e = dpose.col(dofs[b]);
      g.psi_sensitivity(k, b) = d.dpsi_dpose.dot(e);
    }
    for (int a = 0; a < m; ++a) {
      switch (dofs[a]) {
        case 0: g.force_arm(k, a) = -psi_x; break;
        case 1: g.force_arm(k, a) = 1.0; break;
        default:
          g.force_arm(k, a) = (p.x() - o.x()) + psi_x * (psi - o.y());
          g.force_arm_origin(k, 2 * a) = -1.0;
          g.force_arm_origin(k, 2 * a + 1) = -psi_x;
      }
      for (int b = 0; b < m; ++b) {
        const Eigen::Vector3d e = dpose.col(dofs[b]);
        const double dpsi_x = d.dgradient_dpose.row(0).dot(e), dpsi = d.dpsi_dpose.dot(e);
        double v = 0.0;
        if (dofs[a] == 0) v = -dpsi_x;
        else if (dofs[a] == 2) v = dpsi_x * (psi - o.y()) + psi_x * dpsi;
        g.force_arm_derivative(k, a * m + b) = v;
      }
    }
  }
  return g;
}

}  // namespace rowflow::adjoint
