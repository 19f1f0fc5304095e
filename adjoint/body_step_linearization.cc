#include "adjoint/body_step_linearization.h"

#include <ceres/jet.h>

#include "solver/body/momentum_residual.h"

namespace rowflow::adjoint {

Eigen::Vector3d BodyStepLinearization::Tangent(const Eigen::Vector3d& dq,
                                               const Eigen::Vector3d& dq_old,
                                               const Eigen::Vector3d& dwrench) const {
  return -dr_dq_new.partialPivLu().solve(dr_dq * dq + dr_dq_old * dq_old + dr_dwrench * dwrench);
}

void BodyStepLinearization::Adjoint(const Eigen::Vector3d& lambda_new, Eigen::Vector3d* lambda_q,
                                    Eigen::Vector3d* lambda_q_old,
                                    Eigen::Vector3d* lambda_wrench) const {
  const Eigen::Vector3d mu = dr_dq_new.transpose().partialPivLu().solve(lambda_new);
  *lambda_q = -dr_dq.transpose() * mu;
  *lambda_q_old = -dr_dq_old.transpose() * mu;
  *lambda_wrench = -dr_dwrench.transpose() * mu;
}

BodyStepLinearization LinearizeBodyStep(const PlanarBody& body, const BodyStepInput& in,
                                        const Eigen::Vector3d& q_new, const Eigen::Vector3d& wrench) {
  std::vector<PointMass> a0, a1, a2;
  body.Gather(*in.crew_old, &a0);
  body.Gather(*in.crew, &a1);
  body.Gather(*in.crew_new, &a2);
  // Twelve directions: q^{n+1}, q^n, q^{n-1}, W.
  using Jet = ceres::Jet<double, 12>;
  Eigen::Matrix<Jet, 3, 1> qn, qc, qo, w;
  for (int c = 0; c < 3; ++c) {
    qn[c] = Jet(q_new[c], c);
    qc[c] = Jet(in.q[c], 3 + c);
    qo[c] = Jet(in.q_old[c], 6 + c);
    w[c] = Jet(wrench[c], 9 + c);
  }
  Eigen::Matrix<Jet, 3, 1> r =
      MomentumResidual<Jet>(body.boat().pitch_inertia_kg_m2, in.dt_s, body.options().gravity_m_s2,
                            a0, a1, a2, qo, qc, qn, w);
  HoldFixedDofs(body, qn, &r);
  BodyStepLinearization l;
  for (int row = 0; row < 3; ++row) {
    l.dr_dq_new.row(row) = r[row].v.segment<3>(0).transpose();
    l.dr_dq.row(row) = r[row].v.segment<3>(3).transpose();
    l.dr_dq_old.row(row) = r[row].v.segment<3>(6).transpose();
    l.dr_dwrench.row(row) = r[row].v.segment<3>(9).transpose();
  }
  return l;
}

}  // namespace rowflow::adjoint
