#include "optimize/first_order_conditions.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "optimize/unit_box.h"

namespace rowflow::optimize {

// Convention: L(z, mu) = F(z) + sum_i mu_i (c_i - b_i), F = sign J / scale;
// mu_i >= 0 on "<=", mu_i <= 0 on ">=", any sign on "=" (Ipopt's lambda).
FirstOrderConditions ComputeFirstOrderConditions(const Problem& problem, const Eigen::VectorXd& x,
                                                 const PointValues& values, double sign,
                                                 double objective_scale, double constraint_tol,
                                                 const Eigen::VectorXd* solver_multipliers) {
  FirstOrderConditions f;
  if (!values.ok || !values.has_gradient) return f;
  const int n = problem.num_variables(), m = problem.num_constraints();
  const UnitBox box(problem);
  const Eigen::VectorXd z = box.ToZ(x);
  const Eigen::VectorXd g = box.GradientToZ(values.objective_gradient) * (sign / objective_scale);
  Eigen::MatrixXd a(m, n);
  for (int i = 0; i < m; ++i) a.row(i) = box.GradientToZ(values.constraint_jacobian.row(i).transpose());

  f.active_bounds.assign(n, 0);
  for (int j = 0; j < n; ++j) f.active_bounds[j] = z[j] <= 1e-9 ? -1 : (z[j] >= 1.0 - 1e-9 ? 1 : 0);

  Eigen::VectorXd slack(m);  // c - b
  for (int i = 0; i < m; ++i) {
    const ConstraintSpec& k = problem.constraints()[i];
    slack[i] = values.constraints[i] - k.bound;
    f.max_violation = std::max(f.max_violation, k.Violation(values.constraints[i]));
  }

  Eigen::VectorXd mu = Eigen::VectorXd::Zero(m);
  if (solver_multipliers) {
    mu = *solver_multipliers;
  } else if (m > 0) {
    std::vector<int> active, free;
    for (int i = 0; i < m; ++i) {
      const ConstraintSpec& k = problem.constraints()[i];
      const double tol = std::max(constraint_tol, 1e-6) * std::max(1.0, std::abs(k.bound));
      if (k.kind == ConstraintKind::kEqual || std::abs(slack[i]) <= tol) active.push_back(i);
    }
    for (int j = 0; j < n; ++j)
      if (f.active_bounds[j] == 0) free.push_back(j);
    if (!active.empty() && !free.empty()) {
      Eigen::MatrixXd at(free.size(), active.size());
      Eigen::VectorXd rhs(free.size());
      for (size_t r = 0; r < free.size(); ++r) {
        rhs[r] = -g[free[r]];
        for (size_t c = 0; c < active.size(); ++c) at(r, c) = a(active[c], free[r]);
      }
      const Eigen::VectorXd mu_active = at.completeOrthogonalDecomposition().solve(rhs);
      for (size_t c = 0; c < active.size(); ++c) mu[active[c]] = mu_active[c];
    }
  }
  f.multipliers = mu;

  const Eigen::VectorXd r = g + a.transpose() * mu;
  for (int j = 0; j < n; ++j) {
    double p = r[j];
    if (f.active_bounds[j] < 0) p = std::min(p, 0.0);  // the lower bound absorbs r_j > 0
    if (f.active_bounds[j] > 0) p = std::max(p, 0.0);  // the upper bound absorbs r_j < 0
    f.projected_gradient = std::max(f.projected_gradient, std::abs(p));
  }
  for (int i = 0; i < m; ++i) {
    const ConstraintKind kind = problem.constraints()[i].kind;
    if (kind == ConstraintKind::kEqual) continue;
    f.complementarity = std::max(f.complementarity, std::abs(mu[i] * slack[i]));
    const double wrong = kind == ConstraintKind::kAtMost ? -mu[i] : mu[i];
    f.multiplier_sign_error = std::max(f.multiplier_sign_error, std::max(0.0, wrong));
  }
  f.computed = true;
  return f;
}

}  // namespace rowflow::optimize
