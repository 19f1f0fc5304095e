#include "optimize/analytic_problems.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <stdexcept>

namespace rowflow::optimize {

namespace {

class Rosenbrock final : public Problem {
 public:
  // Variables x1..xn with bounds [lower_i, upper_i], starting at (-1.2, 1,
  // -1.2, 1, ...); `constrained`: x1^2 + x2^2 (kind) radius2.
  Rosenbrock(std::string name, std::vector<double> lower, std::vector<double> upper,
             bool maximize, bool constrained, ConstraintKind kind, double radius2,
             Eigen::Vector2d start = {-1.2, 1.0})
      : name_(std::move(name)), maximize_(maximize), constrained_(constrained) {
    for (size_t i = 0; i < lower.size(); ++i)
      variables_.push_back({fmt::format("x{}", i + 1), "1", lower[i], upper[i], start[i % 2]});
    if (constrained_) constraints_.push_back({"x1^2 + x2^2", "1", kind, radius2});
  }
  std::string name() const override { return name_; }
  const std::vector<DesignVariable>& variables() const override { return variables_; }
  const std::vector<ConstraintSpec>& constraints() const override { return constraints_; }
  std::string objective_name() const override { return maximize_ ? "-rosenbrock" : "rosenbrock"; }
  std::string objective_unit() const override { return "1"; }
  bool maximize() const override { return maximize_; }

  PointValues Evaluate(const Eigen::VectorXd& x, bool gradient) const override {
    const int n = static_cast<int>(x.size());
    PointValues v;
    v.ok = true;
    v.forward_runs = 1;
    double f = 0.0;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(n);
    for (int i = 0; i + 1 < n; ++i) {
      const double a = 1.0 - x[i], b = x[i + 1] - x[i] * x[i];
      f += a * a + 100.0 * b * b;
      g[i] += -2.0 * a - 400.0 * x[i] * b;
      g[i + 1] += 200.0 * b;
    }
    const double s = maximize_ ? -1.0 : 1.0;
    v.objective = s * f;
    v.constraints.resize(constrained_ ? 1 : 0);
    if (constrained_) v.constraints[0] = x[0] * x[0] + x[1] * x[1];
    if (gradient) {
      v.has_gradient = true;
      v.adjoint_sweeps = 1;
      v.objective_gradient = s * g;
      v.constraint_jacobian = Eigen::MatrixXd::Zero(constrained_ ? 1 : 0, n);
      if (constrained_) v.constraint_jacobian.row(0).head(2) << 2.0 * x[0], 2.0 * x[1];
    }
    return v;
  }

 private:
  std::string name_;
  bool maximize_, constrained_;
  std::vector<DesignVariable> variables_;
  std::vector<ConstraintSpec> constraints_;
};

}  // namespace

Eigen::Vector2d RosenbrockMinimumOnCircle(double r2) {
  const double r = std::sqrt(r2), ratio = (std::sqrt(5.0) - 1) / 2;
  auto j = [r](double t) {
    const double x = r * std::cos(t), y = r * std::sin(t);
    return (1 - x) * (1 - x) + 100 * (y - x * x) * (y - x * x);
  };
  double a = 0.0, b = M_PI / 2;
  double t1 = b - ratio * (b - a), t2 = a + ratio * (b - a);
  double j1 = j(t1), j2 = j(t2);
  while (b - a > 1e-12) {
    if (j1 < j2) {
      b = t2, t2 = t1, j2 = j1;
      t1 = b - ratio * (b - a), j1 = j(t1);
    } else {
      a = t1, t1 = t2, j1 = j2;
      t2 = a + ratio * (b - a), j2 = j(t2);
    }
  }
  const double t = (a + b) / 2;
  return {r * std::cos(t), r * std::sin(t)};
}

Eigen::VectorXd KnownOptimum(const std::string& name) {
  if (name == "rosenbrock_bound") return Eigen::Vector2d(0.5, 0.25);
  if (name == "rosenbrock_disk" || name == "neg_rosenbrock_disk") return RosenbrockMinimumOnCircle(1.5);
  if (name == "rosenbrock_circle") return RosenbrockMinimumOnCircle(1.0);
  if (name == "rosenbrock_4d") return Eigen::VectorXd::Ones(4);
  throw std::invalid_argument(fmt::format("KnownOptimum: \"{}\": allowed {}", name,
                                          fmt::join(AnalyticProblemNames(), ", ")));
}

std::vector<std::string> AnalyticProblemNames() {
  return {"rosenbrock_bound", "rosenbrock_disk", "rosenbrock_circle", "rosenbrock_4d",
          "neg_rosenbrock_disk"};
}

std::unique_ptr<Problem> MakeAnalyticProblem(const std::string& name) {
  using K = ConstraintKind;
  const std::vector<double> lo2 = {-1.5, -0.5};
  if (name == "rosenbrock_bound")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{0.5, 2.5}, false, false,
                                        K::kAtMost, 0.0);
  if (name == "rosenbrock_disk" || name == "neg_rosenbrock_disk")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{1.5, 2.5},
                                        name[0] == 'n', true, K::kAtMost, 1.5);
  if (name == "rosenbrock_circle")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{1.5, 2.5}, false, true,
                                        K::kEqual, 1.0, Eigen::Vector2d(0.2, 0.5));
  if (name == "rosenbrock_4d")
    return std::make_unique<Rosenbrock>(name, std::vector<double>(4, -2.0),
                                        std::vector<double>(4, 2.0), false, false, K::kAtMost, 0.0);
  throw std::invalid_argument(fmt::format("[problem] analytic = \"{}\": allowed {}", name,
                                          fmt::join(AnalyticProblemNames(), ", ")));
}

}  // namespace rowflow::optimize
