// The map between a problem's design variables x (user units, bounded) and
// the unit box z = (x - lower) / (upper - lower) the drivers work in
// (optimize/optimizer_options.h). Written once, so that both drivers send
// the model bitwise the same x for the same z.
#pragma once

#include <Eigen/Core>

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

 private:
  Eigen::VectorXd lower_, width_;  // width > 0 (problems check their bounds)
};

}  // namespace rowflow::optimize
