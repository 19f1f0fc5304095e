// Tangent and adjoint of one step of the rigid body of eq. (17)
// (body/planar_body.h) at its converged solution: the step solves
// R(q^{n+1}; q^n, q^{n-1}, W) = 0 (body/momentum_residual.h, fixed degrees of
// freedom as rows q_j^{n+1} = prescribed), so by the implicit function theorem
//   dq^{n+1} = -R_{n+1}^{-1} (R_n dq^n + R_{n-1} dq^{n-1} + R_W dW)
// and, for an adjoint lambda = dJ/dq^{n+1}, with mu = R_{n+1}^{-T} lambda,
//   dJ/dq^n = -R_n^T mu,  dJ/dq^{n-1} = -R_{n-1}^T mu,  dJ/dW = -R_W^T mu.
// The partial Jacobians are exact (forward-mode derivatives of the one
// residual the forward model evaluates). W is the applied wrench (F_x, F_z,
// moment about the reference point at t^n), gravity excluded: whatever makes
// it (oars, drag, hull pressure) is differentiated by its own module and
// composed through R_W. The crew's positions are data here.
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <vector>

#include "solver/body/planar_body.h"

namespace rowflow::adjoint {

struct BodyStepLinearization {
  Eigen::Matrix3d dr_dq_new, dr_dq, dr_dq_old, dr_dwrench;

  // dq^{n+1} for perturbations of q^n, q^{n-1} and W.
  Eigen::Vector3d Tangent(const Eigen::Vector3d& dq, const Eigen::Vector3d& dq_old,
                          const Eigen::Vector3d& dwrench) const;
  // dJ/dq^n, dJ/dq^{n-1}, dJ/dW from dJ/dq^{n+1}.
  void Adjoint(const Eigen::Vector3d& lambda_new, Eigen::Vector3d* lambda_q,
               Eigen::Vector3d* lambda_q_old, Eigen::Vector3d* lambda_wrench) const;
};

// The rows of fixed degrees of freedom, q_j^{n+1} = prescribed, in a
// forward-mode (ceres::Jet) residual: their derivative is that of q_j^{n+1}
// alone (the prescribed value is a constant).
template <typename Jet>
void HoldFixedDofs(const PlanarBody& body, const Eigen::Matrix<Jet, 3, 1>& q_new,
                   Eigen::Matrix<Jet, 3, 1>* r) {
  for (int d = 0; d < 3; ++d)
    if (!body.dof_free(d)) (*r)[d] = q_new[d];
}

// At (q^{n-1}, q^n, q^{n+1}, W) for the crew positions of `in` (its
// explicit wrench and implicit callbacks are not used: W is the whole
// applied wrench).
BodyStepLinearization LinearizeBodyStep(const PlanarBody& body, const BodyStepInput& in,
                                        const Eigen::Vector3d& q_new, const Eigen::Vector3d& wrench);

}  // namespace rowflow::adjoint
