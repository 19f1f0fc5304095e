#include "optimize/analytic_problems.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <limits>
#include <stdexcept>

namespace rowflow::optimize {

namespace {

class Rosenbrock final : public Problem {
 public:
  // Variables x1..xn with bounds [lower_i, upper_i], starting at (-1.2, 1,
  // -1.2, 1, ...); `constrained`: x1^2 + x2^2 (kind) radius2.
  Rosenbrock(std::string name, std::vector<double> lower, std::vector<double> upper,
             bool maximize, bool constrained, ConstraintKind kind, double radius2,
             Eigen::Vector2d start = {-1.2, 1.0},
             double nan_above = std::numeric_limits<double>::infinity())
      : name_(std::move(name)), maximize_(maximize), constrained_(constrained), nan_above_(nan_above) {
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
    v.objective = x[0] > nan_above_ ? std::numeric_limits<double>::quiet_NaN() : s * f;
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
  // x1 above it: the objective is NaN in a result marked ok, as a model
  // that diverges without noticing would give; +inf: never.
  double nan_above_;
  std::vector<DesignVariable> variables_;
  std::vector<ConstraintSpec> constraints_;
};

// The Ishigami function (Ishigami & Homma 1990), the sensitivity analysis's
// reference: f = sin x1 + a sin^2 x2 + b x3^4 sin x1 on [-pi, pi]^3, a = 7,
// b = 0.1. Its Sobol indices are known in closed form (IshigamiSobolIndices).
class Ishigami final : public Problem {
 public:
  // `fail_above`: evaluations with x1 above it fail (ok = false, a message),
  // as a model that leaves its range would; +inf: none fails.
  explicit Ishigami(double fail_above = std::numeric_limits<double>::infinity()) : fail_above_(fail_above) {
    for (int i = 0; i < 3; ++i) variables_.push_back({fmt::format("x{}", i + 1), "1", -M_PI, M_PI, 0.0});
  }
  std::string name() const override { return std::isinf(fail_above_) ? "ishigami" : "ishigami_with_failures"; }
  const std::vector<DesignVariable>& variables() const override { return variables_; }
  const std::vector<ConstraintSpec>& constraints() const override { return constraints_; }
  std::string objective_name() const override { return "ishigami"; }
  std::string objective_unit() const override { return "1"; }
  bool maximize() const override { return false; }
  PointValues Evaluate(const Eigen::VectorXd& x, bool gradient) const override {
    constexpr double a = 7.0, b = 0.1;
    PointValues v;
    v.forward_runs = 1;
    if (x[0] > fail_above_) {
      v.message = fmt::format("x1 = {} above {}: the function's model fails there (a verification of failures)",
                              x[0], fail_above_);
      return v;
    }
    v.ok = true;
    const double s1 = std::sin(x[0]), s2 = std::sin(x[1]), x3 = x[2];
    v.objective = s1 + a * s2 * s2 + b * std::pow(x3, 4) * s1;
    if (gradient) {
      v.has_gradient = true;
      v.adjoint_sweeps = 1;
      v.objective_gradient.resize(3);
      v.objective_gradient << std::cos(x[0]) * (1.0 + b * std::pow(x3, 4)), 2.0 * a * s2 * std::cos(x[1]),
          4.0 * b * std::pow(x3, 3) * s1;
      v.constraint_jacobian.resize(0, 3);
    }
    return v;
  }

 private:
  double fail_above_;
  std::vector<DesignVariable> variables_;
  std::vector<ConstraintSpec> constraints_;
};

}  // namespace

IshigamiIndices IshigamiSobolIndices() {
  constexpr double a = 7.0, b = 0.1, pi4 = M_PI * M_PI * M_PI * M_PI;
  const double v1 = 0.5 * (1.0 + b * pi4 / 5.0) * (1.0 + b * pi4 / 5.0), v2 = a * a / 8.0,
               v13 = b * b * pi4 * pi4 * (1.0 / 18.0 - 1.0 / 50.0);
  const double v = v1 + v2 + v13;
  IshigamiIndices r;
  r.variance = v;
  r.first = {v1 / v, v2 / v, 0.0};
  r.total = {(v1 + v13) / v, v2 / v, v13 / v};
  return r;
}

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
          "neg_rosenbrock_disk", "rosenbrock_nan", "ishigami", "ishigami_with_failures"};
}

std::unique_ptr<Problem> MakeAnalyticProblem(const std::string& name) {
  using K = ConstraintKind;
  const std::vector<double> lo2 = {-1.5, -0.5};
  if (name == "rosenbrock_bound")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{0.5, 2.5}, false, false,
                                        K::kAtMost, 0.0);
  if (name == "rosenbrock_nan")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{0.5, 2.5}, false, false, K::kAtMost, 0.0,
                                        Eigen::Vector2d(-1.2, 1.0), 0.3);
  if (name == "rosenbrock_nan")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{0.5, 2.5}, false, false, K::kAtMost, 0.0,
                                        Eigen::Vector2d(-1.2, 1.0), 0.3);
  if (name == "rosenbrock_disk" || name == "neg_rosenbrock_disk")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{1.5, 2.5},
                                        name[0] == 'n', true, K::kAtMost, 1.5);
  if (name == "rosenbrock_circle")
    return std::make_unique<Rosenbrock>(name, lo2, std::vector<double>{1.5, 2.5}, false, true,
                                        K::kEqual, 1.0, Eigen::Vector2d(0.2, 0.5));
  if (name == "rosenbrock_4d")
    return std::make_unique<Rosenbrock>(name, std::vector<double>(4, -2.0),
                                        std::vector<double>(4, 2.0), false, false, K::kAtMost, 0.0);
  if (name == "ishigami") return std::make_unique<Ishigami>();
  if (name == "ishigami_with_failures") return std::make_unique<Ishigami>(3.0);
  throw std::invalid_argument(fmt::format("[problem] analytic = \"{}\": allowed {}", name,
                                          fmt::join(AnalyticProblemNames(), ", ")));
}

}  // namespace rowflow::optimize
