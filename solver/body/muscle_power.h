// One rower's muscle power over a scull step, written once for any scalar
// (the forward model's energy records, model/scull_model.h, and the
// outputs' linearization, adjoint/run_outputs_linearization.h).
//
// On each of the rower's segments k the body's own force
//   B_k = m_k (P_k^{n+1} - 2 P_k^n + P_k^{n-1}) / dt^2 + m_k g e_z - H_k,
// H_k the oars' force on the hands (the hands' segment only, along x_b
// turned by phi^n), times the segment's velocity relative to the boat
// (s_k^{n+1} - s_k^{n-1}) / (2 dt) turned by phi^n; at the hands also the
// part of the handle power not done along x_b (the hands sweep sideways
// with the handles, out of the plane): P_h + F_hx (ds_x/dt). W.
// P_k = (S_x, S_z) + R(phi) s_k at each level, s_k in the boat frame (m).
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "solver/body/momentum_residual.h"
#include "solver/body/stroke_cycle.h"

namespace rowflow {

// segments_*: the rower's kNumSegments segments at t^{n-1}, t^n, t^{n+1}
// (the same kg); hands_force_x_N: the oars' force on the hands along x_b
// (N); handle_power_W: both handles' power (W).
template <typename T, typename M = T>
T RowerMusclePowerW(const Eigen::Matrix<T, 3, 1>& q_old, const Eigen::Matrix<T, 3, 1>& q,
                    const Eigen::Matrix<T, 3, 1>& q_new, const PointMassT<M>* segments_old,
                    const PointMassT<M>* segments, const PointMassT<M>* segments_new,
                    const T& hands_force_x_N, const T& handle_power_W, double dt_s,
                    double gravity_m_s2) {
  using std::cos;
  using std::sin;
  const T c = cos(q[2]), sn = sin(q[2]);
  T power(0.0);
  for (int k = 0; k < kNumSegments; ++k) {
    const M& m = segments[k].mass_kg;
    const Eigen::Matrix<T, 2, 1> p_old = BodyPointToWorld<T, M>(q_old, segments_old[k].position_m),
                                 p = BodyPointToWorld<T, M>(q, segments[k].position_m),
                                 p_new = BodyPointToWorld<T, M>(q_new, segments_new[k].position_m);
    Eigen::Matrix<T, 2, 1> b = m * (p_new - 2.0 * p + p_old) / (dt_s * dt_s);
    b.y() += m * gravity_m_s2;
    const Eigen::Matrix<M, 2, 1> rel =
        (segments_new[k].position_m - segments_old[k].position_m) / (2 * dt_s);
    if (k == static_cast<int>(Segment::kHands)) {
      b.x() -= c * hands_force_x_N;
      b.y() -= sn * hands_force_x_N;
      power += handle_power_W + hands_force_x_N * rel.x();
    }
    power += b.x() * (c * rel.x() - sn * rel.y()) + b.y() * (sn * rel.x() + c * rel.y());
  }
  return power;
}

}  // namespace rowflow
