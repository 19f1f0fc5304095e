#include "optimize/problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>

namespace rowflow::optimize {

double ConstraintSpec::Violation(double c) const {
  switch (kind) {
    case ConstraintKind::kEqual: return std::abs(c - bound);
    case ConstraintKind::kAtMost: return std::max(0.0, c - bound);
    case ConstraintKind::kAtLeast: return std::max(0.0, bound - c);
  }
  return 0.0;
}

const char* KindText(ConstraintKind kind) {
  switch (kind) {
    case ConstraintKind::kEqual: return "=";
    case ConstraintKind::kAtMost: return "<=";
    case ConstraintKind::kAtLeast: return ">=";
  }
  return "?";
}

Eigen::VectorXd Problem::initial_point() const {
  Eigen::VectorXd x(num_variables());
  for (int i = 0; i < num_variables(); ++i) x[i] = variables()[i].initial;
  return x;
}

Eigen::VectorXd Problem::lower_bounds() const {
  Eigen::VectorXd x(num_variables());
  for (int i = 0; i < num_variables(); ++i) x[i] = variables()[i].lower;
  return x;
}

double Problem::MaxViolation(const Eigen::VectorXd& c) const {
  double v = 0.0;
  for (int i = 0; i < num_constraints(); ++i) v = std::max(v, constraints()[i].Violation(c[i]));
  return v;
}

Eigen::VectorXd Problem::upper_bounds() const {
  Eigen::VectorXd x(num_variables());
  for (int i = 0; i < num_variables(); ++i) x[i] = variables()[i].upper;
  return x;
}

PointValues EvaluateTimed(const Problem& problem, const Eigen::VectorXd& x, bool gradient) {
  const auto t0 = std::chrono::steady_clock::now();
  PointValues v = problem.Evaluate(x, gradient);
  if (v.wall_time_s == 0.0) v.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

}  // namespace rowflow::optimize
