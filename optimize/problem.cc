#include "optimize/problem.h"

#include <fmt/format.h>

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

namespace {

// The first value of an evaluation the drivers would take as a number but
// is not finite, named ("objective", "constraint 1 (name)", "gradient of
// the objective along x"); empty when all are finite.
std::string FirstNonFinite(const Problem& problem, const PointValues& v) {
  const auto bad = [](double d) { return !std::isfinite(d); };
  if (bad(v.objective)) return fmt::format("the objective {} is {}", problem.objective_name(), v.objective);
  for (Eigen::Index i = 0; i < v.constraints.size(); ++i)
    if (bad(v.constraints[i]))
      return fmt::format("constraint {} ({}) is {}", i, problem.constraints()[i].name, v.constraints[i]);
  if (!v.has_gradient) return {};
  for (Eigen::Index j = 0; j < v.objective_gradient.size(); ++j)
    if (bad(v.objective_gradient[j]))
      return fmt::format("the objective's derivative along {} is {}", problem.variables()[j].name,
                         v.objective_gradient[j]);
  for (Eigen::Index i = 0; i < v.constraint_jacobian.rows(); ++i)
    for (Eigen::Index j = 0; j < v.constraint_jacobian.cols(); ++j)
      if (bad(v.constraint_jacobian(i, j)))
        return fmt::format("constraint {}'s derivative along {} is {}", i, problem.variables()[j].name,
                           v.constraint_jacobian(i, j));
  return {};
}

}  // namespace

PointValues EvaluateTimed(const Problem& problem, const Eigen::VectorXd& x, bool gradient) {
  const auto t0 = std::chrono::steady_clock::now();
  PointValues v;
  try {
    v = problem.Evaluate(x, gradient);
  } catch (const std::exception& e) {
    v = PointValues();
    v.message = std::string("the evaluation threw: ") + e.what();
  }
  if (v.ok) {
    if (const std::string what = FirstNonFinite(problem, v); !what.empty()) {
      v.ok = false;
      v.message = "not a finite result: " + what;
    }
  }
  if (v.wall_time_s == 0.0) v.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return v;
}

}  // namespace rowflow::optimize
