#include "solver/flow/layer_dispersion.h"

#include <Eigen/Dense>
#include <cmath>

namespace rowflow {

double CompactLayersPhaseSpeedRatio(double kh, int n) {
  // Units h = g = 1, eta = 1. Layer k: du_k/dt = -i kh (1 + Q_k),
  // Q_k = (q_k + q_k+1) / 2 (q_N = 0); dwbar_k/dt = -(q_k+1 - q_k) / dz;
  // interface p: (i kh dz / 2) (du_p-1/dt + du_p/dt) + dwbar_p/dt -
  // dwbar_p-1/dt = 0. Solved for q, then omega^2 = kh^2 dz sum_k (1 + Q_k).
  // With i kh * (-i kh) = kh^2 every coefficient is real.
  const double dz = 1.0 / n, k2 = kh * kh;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  auto add_q_mean = [&](int row, int layer, double c) {  // c * Q_layer
    a(row, layer) += 0.5 * c;
    if (layer + 1 < n) a(row, layer + 1) += 0.5 * c;
  };
  auto add_w_rate = [&](int row, int layer, double c) {  // c * dwbar_layer/dt
    a(row, layer) += c / dz;
    if (layer + 1 < n) a(row, layer + 1) -= c / dz;
  };
  for (int p = 0; p < n; ++p) {
    for (int layer : {p - 1, p}) {
      if (layer < 0) continue;
      add_q_mean(p, layer, 0.5 * dz * k2);
      b[p] -= 0.5 * dz * k2;
    }
    add_w_rate(p, p, 1.0);
    if (p > 0) add_w_rate(p, p - 1, -1.0);
  }
  const Eigen::VectorXd q = a.partialPivLu().solve(b);
  double sum = 0.0;
  for (int k = 0; k < n; ++k) sum += 1.0 + 0.5 * (q[k] + (k + 1 < n ? q[k + 1] : 0.0));
  const double omega2 = k2 * dz * sum, exact = kh * std::tanh(kh);
  return std::sqrt(omega2 / exact);
}

}  // namespace rowflow
