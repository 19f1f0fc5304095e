#include "optimize/sensitivity/dgsm.h"
#include "optimize/sensitivity/portable_random.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <stdexcept>

namespace rowflow::sensitivity {

DgsmResult EstimateDgsm(const Eigen::MatrixXd& gradients_u, const Eigen::VectorXd& f) {
  if (f.size() != gradients_u.rows())
    throw std::invalid_argument(fmt::format("EstimateDgsm: {} values for {} gradient rows", f.size(),
                                            gradients_u.rows()));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const int n = static_cast<int>(f.size()), k = static_cast<int>(gradients_u.cols());
  std::vector<int> used;
  for (int s = 0; s < n; ++s)
    if (std::isfinite(f[s]) && gradients_u.row(s).allFinite()) used.push_back(s);
  const int m = static_cast<int>(used.size());

  DgsmResult r;
  r.samples = n;
  r.failed = n - m;
  r.nu.assign(k, nan);
  r.total_upper_bound.assign(k, nan);
  r.variance = nan;
  if (m == 0) return r;
  for (int i = 0; i < k; ++i) {
    double squares = 0.0;
    for (int s : used) squares += gradients_u(s, i) * gradients_u(s, i);
    r.nu[i] = squares / m;
  }
  if (m < 2) return r;
  double sum = 0.0;
  for (int s : used) sum += f[s];
  const double mean = sum / m;
  double squares = 0.0;
  for (int s : used) squares += (f[s] - mean) * (f[s] - mean);
  r.variance = squares / (m - 1);
  if (!(r.variance > 0.0)) return r;
  const double pi2 = std::numbers::pi * std::numbers::pi;
  for (int i = 0; i < k; ++i) r.total_upper_bound[i] = r.nu[i] / (pi2 * r.variance);
  return r;
}

Eigen::MatrixXd UniformSamples(int n, int k, uint64_t seed) {
  if (n < 0 || k < 0)
    throw std::invalid_argument(fmt::format("UniformSamples: n = {}, k = {}: allowed >= 0", n, k));
  Eigen::MatrixXd u(n, k);
  std::mt19937_64 gen(seed);
  for (int c = 0; c < k; ++c)
    for (int r = 0; r < n; ++r) u(r, c) = UnitDraw(gen);
  return u;
}

}  // namespace rowflow::sensitivity
