// Ipopt (limited-memory Hessian) on the analytic problems with known optima
// (optimize/analytic_problems.h): it reaches x* to 1e-6 with the
// first-order conditions under its own multipliers satisfied to 1e-6, on a
// bound, an inequality, an equality, four variables and a maximization;
// options it cannot take are refused before any evaluation, and
// max_evaluations stops it.
#include "optimize/ipopt_driver.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "optimize/analytic_problems.h"

namespace rowflow::optimize {
namespace {

double Rosenbrock2(double x, double y) { return (1 - x) * (1 - x) + 100 * (y - x * x) * (y - x * x); }

struct Expected {
  std::string problem;
  Eigen::VectorXd x;  // x*
  double objective;   // J(x*) as the problem writes it (negated when maximized)
};

OptimizerOptions IpoptOptions() {
  OptimizerOptions o;
  o.library = "ipopt";
  o.algorithm = "ipopt";
  o.max_evaluations = 2000;
  return o;
}

void ExpectOptimum(const Expected& e) {
  SCOPED_TRACE(e.problem);
  const std::unique_ptr<Problem> problem = MakeAnalyticProblem(e.problem);
  EvaluationRecord record({}, *problem, "fp", false);
  CachedEvaluator evaluator(*problem, record);
  int reports = 0, last_iteration = -1;
  bool iterations_increase = true;
  const OptimizationSummary s = RunIpopt(evaluator, IpoptOptions(), [&](const IterationReport& r) {
    ++reports;
    iterations_increase &= r.iteration > last_iteration;
    last_iteration = r.iteration;
  });

  const double x_error = (s.x - e.x).lpNorm<Eigen::Infinity>();
  const double j_error = std::abs(s.objective - e.objective);
  fmt::print(
      "{:20s} {} ({}), {} iterations: |x - x*|_inf = {:.2e}, |J - J*| = {:.2e}; "
      "projected gradient {:.2e}, complementarity {:.2e}, violation {:.2e}, multipliers [{:.6g}]; "
      "{} evaluations ({} forward runs, {} adjoint sweeps), {} answered by the cache\n",
      e.problem, s.termination, s.message, s.iterations, x_error, j_error,
      s.first_order.projected_gradient, s.first_order.complementarity,
      s.first_order.max_violation, fmt::join(s.first_order.multipliers, ", "),
      evaluator.evaluations(), evaluator.forward_runs(), evaluator.adjoint_sweeps(),
      evaluator.answered_from_record());

  EXPECT_TRUE(s.success) << s.termination << ": " << s.message;
  EXPECT_EQ(s.algorithm, "ipopt (limited-memory Hessian)");
  EXPECT_LE(x_error, 1e-6);
  EXPECT_LE(j_error, 1e-8);
  ASSERT_TRUE(s.first_order.computed);
  EXPECT_LT(s.first_order.projected_gradient, 1e-6);
  EXPECT_LT(s.first_order.complementarity, 1e-6);
  EXPECT_LE(s.first_order.max_violation, IpoptOptions().constraint_tol);
  EXPECT_EQ(s.first_order.multiplier_sign_error, 0.0);
  EXPECT_GT(reports, 0);
  EXPECT_TRUE(iterations_increase);
  EXPECT_LE(evaluator.evaluations(), IpoptOptions().max_evaluations + 1);
}

TEST(IpoptDriver, RosenbrockOnItsUpperBound) {
  ExpectOptimum({"rosenbrock_bound", Eigen::Vector2d(0.5, 0.25), 0.25});
}

TEST(IpoptDriver, RosenbrockOnTheDiskBoundary) {
  const Eigen::Vector2d x = RosenbrockMinimumOnCircle(1.5);
  fmt::print("golden section on x^2 + y^2 = 1.5: x* = ({:.12f}, {:.12f})\n", x[0], x[1]);
  ExpectOptimum({"rosenbrock_disk", x, Rosenbrock2(x[0], x[1])});
}

TEST(IpoptDriver, RosenbrockOnTheUnitCircle) {
  const Eigen::Vector2d quoted(0.7864151, 0.6176983);  // analytic_problems.h, 7 digits
  const Eigen::Vector2d x = RosenbrockMinimumOnCircle(1.0);
  fmt::print("golden section on x^2 + y^2 = 1: x* = ({:.12f}, {:.12f})\n", x[0], x[1]);
  EXPECT_LE((x - quoted).lpNorm<Eigen::Infinity>(), 1e-7);
  ExpectOptimum({"rosenbrock_circle", x, Rosenbrock2(x[0], x[1])});
}

TEST(IpoptDriver, Rosenbrock4d) {
  ExpectOptimum({"rosenbrock_4d", Eigen::Vector4d(1, 1, 1, 1), 0.0});
}

TEST(IpoptDriver, MaximizedNegativeRosenbrockOnTheDisk) {
  const Eigen::Vector2d x = RosenbrockMinimumOnCircle(1.5);
  ExpectOptimum({"neg_rosenbrock_disk", x, -Rosenbrock2(x[0], x[1])});
}

TEST(IpoptDriver, RefusesAnotherAlgorithmBeforeEvaluating) {
  const std::unique_ptr<Problem> problem = MakeAnalyticProblem("rosenbrock_disk");
  EvaluationRecord record({}, *problem, "fp", false);
  CachedEvaluator evaluator(*problem, record);
  OptimizerOptions o = IpoptOptions();
  o.algorithm = "LD_SLSQP";
  try {
    RunIpopt(evaluator, o);
    ADD_FAILURE() << "no exception for algorithm LD_SLSQP";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("LD_SLSQP"), std::string::npos) << what;
    EXPECT_NE(what.find("\"ipopt\""), std::string::npos) << what;
  }
  EXPECT_EQ(evaluator.evaluations(), 0);
  EXPECT_EQ(record.size(), 0);
}

// A problem whose model fails (ok = false) where x1 > x1_max.
class FailingWhere final : public Problem {
 public:
  FailingWhere(std::unique_ptr<Problem> inner, double x1_max)
      : inner_(std::move(inner)), x1_max_(x1_max) {}
  std::string name() const override { return inner_->name(); }
  const std::vector<DesignVariable>& variables() const override { return inner_->variables(); }
  const std::vector<ConstraintSpec>& constraints() const override { return inner_->constraints(); }
  std::string objective_name() const override { return inner_->objective_name(); }
  std::string objective_unit() const override { return inner_->objective_unit(); }
  bool maximize() const override { return inner_->maximize(); }
  PointValues Evaluate(const Eigen::VectorXd& x, bool gradient) const override {
    if (x[0] <= x1_max_) return inner_->Evaluate(x, gradient);
    PointValues v;
    v.message = "the model diverged";
    return v;
  }

 private:
  std::unique_ptr<Problem> inner_;
  double x1_max_;
};

TEST(IpoptDriver, BacktracksFromFailedEvaluations) {
  // Failing beyond x1 = 0.95 (x1* = 0.907): Ipopt's trial points there are
  // cut back and it still reaches the optimum.
  const FailingWhere problem(MakeAnalyticProblem("rosenbrock_disk"), 0.95);
  EvaluationRecord record({}, problem, "fp", false);
  CachedEvaluator evaluator(problem, record);
  const OptimizationSummary s = RunIpopt(evaluator, IpoptOptions());
  const Eigen::Vector2d x = RosenbrockMinimumOnCircle(1.5);
  fmt::print("failing beyond x1 = 0.95: {} ({}), |x - x*|_inf = {:.2e}, {} evaluations\n",
             s.termination, s.message, (s.x - x).lpNorm<Eigen::Infinity>(),
             evaluator.evaluations());
  EXPECT_TRUE(s.success) << s.termination << ": " << s.message;
  EXPECT_LE((s.x - x).lpNorm<Eigen::Infinity>(), 1e-6);
}

TEST(IpoptDriver, ReportsAFailedInitialPointWithoutThrowing) {
  const FailingWhere problem(MakeAnalyticProblem("rosenbrock_disk"), -2.0);  // fails everywhere
  EvaluationRecord record({}, problem, "fp", false);
  CachedEvaluator evaluator(problem, record);
  const OptimizationSummary s = RunIpopt(evaluator, IpoptOptions());
  fmt::print("failing everywhere: {} ({}), {} evaluations\n", s.termination, s.message,
             evaluator.evaluations());
  EXPECT_FALSE(s.success);
  EXPECT_NE(s.message.find("the model diverged"), std::string::npos) << s.message;
  EXPECT_FALSE(s.first_order.computed);
}

TEST(IpoptDriver, StopsAtMaxEvaluations) {
  const std::unique_ptr<Problem> problem = MakeAnalyticProblem("rosenbrock_4d");
  EvaluationRecord record({}, *problem, "fp", false);
  CachedEvaluator evaluator(*problem, record);
  OptimizerOptions o = IpoptOptions();
  o.max_evaluations = 10;
  const OptimizationSummary s = RunIpopt(evaluator, o);
  fmt::print("max_evaluations = 10: {} ({}), {} evaluations\n", s.termination, s.message,
             evaluator.evaluations());
  EXPECT_FALSE(s.success);
  EXPECT_EQ(s.termination, "User_Requested_Stop");
  EXPECT_NE(s.message.find("max_evaluations"), std::string::npos) << s.message;
  // Stopped at the first iteration that found 10 or more; a line search
  // between two iterations may take a few more, and the final point's
  // gradient one more.
  EXPECT_GE(evaluator.evaluations(), 10);
  EXPECT_LE(evaluator.evaluations(), 16);
}

}  // namespace
}  // namespace rowflow::optimize
