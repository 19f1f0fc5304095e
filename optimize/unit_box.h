// The map between a problem's design variables x (user units, bounded) and
// the unit box z = (x - lower) / (upper - lower) the drivers work in
// (optimize/optimizer_options.h). Written once, so that both drivers send
// the model bitwise the same x for the same z.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "optimize/problem.h"

namespace rowflow::optimize {

class UnitBox {
 public:
  explicit UnitBox(const Problem& problem)
      : lower_(problem.lower_bounds()), width_(problem.upper_bounds() - problem.lower_bounds()) {}
  // x for z; each component clamped to the bounds (a driver's round-off
  // may step 1 ulp outside them).
  Eigen::VectorXd ToX(const Eigen::VectorXd& z) const {
    Eigen::VectorXd x = lower_ + width_.cwiseProduct(z);
    return x.cwiseMax(lower_).cwiseMin(lower_ + width_);
  }
  Eigen::VectorXd ToZ(const Eigen::VectorXd& x) const {
    return (x - lower_).cwiseQuotient(width_);
  }
  // d/dz of a function whose gradient in x is g.
  Eigen::VectorXd GradientToZ(const Eigen::VectorXd& g) const { return g.cwiseProduct(width_); }
  const Eigen::VectorXd& width() const { return width_; }
  // |d(sign J)/dz|_inf without the components a bound holds (at z = 0 a
  // component pointing up, at z = 1 one pointing down, within 1e-9): the
  // stationarity measure of a bound-constrained problem, 0 at a KKT point.
  // `gradient`: dJ/dx at x; sign = -1 for a maximization.
  double BoundProjectedGradientNorm(const Eigen::VectorXd& x, const Eigen::VectorXd& gradient,
                                    double sign) const {
    const Eigen::VectorXd z = ToZ(x), g = sign * GradientToZ(gradient);
    double norm = 0.0;
    for (int j = 0; j < z.size(); ++j) {
      const bool held = (z[j] <= 1e-9 && g[j] > 0) || (z[j] >= 1.0 - 1e-9 && g[j] < 0);
      if (!held) norm = std::max(norm, std::abs(g[j]));
    }
    return norm;
  }

 private:
  Eigen::VectorXd lower_, width_;  // width > 0 (problems check their bounds)
};

}  // namespace rowflow::optimize
