// The momentum equations of the discrete eq. (17) (body/planar_body.h),
// written once for any scalar type: double in the forward model, a
// ceres::Jet for its exact derivatives (the body's Newton Jacobian and the
// gradients' linearization, adjoint/body_step_linearization.h).
//
// With P_k = (S_x, S_z) + R(phi) g_k the world position of mass k at a time
// level and O = (S_x^n, S_z^n), the residual R = (R_x, R_z, R_phi) is
//   R_lin = sum_k m_k (P_k^{n+1} - 2 P_k^n + P_k^{n-1}) - dt^2 (F + F_g)
//   R_phi = I (phi^{n+1} - 2 phi^n + phi^{n-1})
//           + sum_k m_k [(P_k^n - O) x (P_k^{n+1} - O) - (P_k^{n-1} - O) x (P_k^n - O)]
//           - dt^2 (M + M_g)
// in kg m and kg m^2, with F, M the applied wrench (moment about O) and F_g,
// M_g the weight of all masses at t^n.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "solver/body/planar_body.h"

namespace rowflow {

template <typename T, typename M = double>
Eigen::Matrix<T, 2, 1> BodyPointToWorld(const Eigen::Matrix<T, 3, 1>& q,
                                        const Eigen::Matrix<M, 2, 1>& p) {
  using std::cos;
  using std::sin;
  const T c = cos(q[2]), s = sin(q[2]);
  return {q[0] + c * p.x() - s * p.y(), q[1] + s * p.x() + c * p.y()};
}

// masses_*: all point masses (boat centre of mass, fixed masses, crew) in
// the body frame at t^{n-1}, t^n, t^{n+1}, same order and masses; their
// scalar M is double, or T where the masses themselves are differentiated.
// wrench: (F_x, F_z, M about O), gravity excluded.
template <typename T, typename M = double>
Eigen::Matrix<T, 3, 1> MomentumResidual(double pitch_inertia_kg_m2, double dt_s, double gravity_m_s2,
                                        const std::vector<PointMassT<M>>& masses_old,
                                        const std::vector<PointMassT<M>>& masses,
                                        const std::vector<PointMassT<M>>& masses_new,
                                        const Eigen::Matrix<T, 3, 1>& q_old,
                                        const Eigen::Matrix<T, 3, 1>& q,
                                        const Eigen::Matrix<T, 3, 1>& q_new,
                                        const Eigen::Matrix<T, 3, 1>& wrench) {
  using V2 = Eigen::Matrix<T, 2, 1>;
  auto cross = [](const V2& a, const V2& b) { return T(a.x() * b.y() - a.y() * b.x()); };
  const V2 o(q[0], q[1]);
  const double dt2 = dt_s * dt_s;
  V2 lin = V2::Zero();
  T ang = pitch_inertia_kg_m2 * (q_new[2] - 2.0 * q[2] + q_old[2]);
  M mass(0.0);
  T gravity_moment = T(0.0);
  for (size_t k = 0; k < masses.size(); ++k) {
    const M m = masses[k].mass_kg;
    const V2 p0 = BodyPointToWorld<T, M>(q_old, masses_old[k].position_m) - o;
    const V2 p1 = BodyPointToWorld<T, M>(q, masses[k].position_m) - o;
    const V2 p2 = BodyPointToWorld<T, M>(q_new, masses_new[k].position_m) - o;
    lin += m * (p2 - 2.0 * p1 + p0);
    ang += m * (cross(p1, p2) - cross(p0, p1));
    mass += m;
    gravity_moment -= gravity_m_s2 * m * p1.x();
  }
  lin[0] -= dt2 * wrench[0];
  lin[1] -= dt2 * (wrench[1] - mass * gravity_m_s2);
  ang -= dt2 * (wrench[2] + gravity_moment);
  return {lin[0], lin[1], ang};
}

}  // namespace rowflow
