// Helpers of the sensitivity estimators' tests (not part of the library).
#pragma once

#include <Eigen/Core>

namespace rowflow::sensitivity::testing {

// f at each row of `points` (points x parameters): the values an estimator
// takes, in the design's order.
template <class F>
Eigen::VectorXd Evaluate(const Eigen::MatrixXd& points, F f) {
  Eigen::VectorXd values(points.rows());
  for (int r = 0; r < points.rows(); ++r) values[r] = f(Eigen::VectorXd(points.row(r).transpose()));
  return values;
}

}  // namespace rowflow::sensitivity::testing
