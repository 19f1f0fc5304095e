// NLopt through the study interface reaches the known optima of the
// analytic problems (optimize/analytic_problems.h); refuses formulations an
// algorithm cannot take before evaluating anything.
#include "optimize/nlopt_driver.h"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "optimize/analytic_problems.h"

namespace rowflow::optimize {
namespace {

struct Case {
  std::string problem, algorithm;
  double x_tol;
  int multistart = 1;
};

class NloptOnAnalytic : public ::testing::TestWithParam<Case> {};

TEST_P(NloptOnAnalytic, ReachesTheKnownOptimum) {
  const Case& c = GetParam();
  const auto problem = MakeAnalyticProblem(c.problem);
  EvaluationRecord record({}, *problem, "t", false);
  CachedEvaluator evaluator(*problem, record);
  OptimizerOptions options;
  options.algorithm = c.algorithm;
  options.xtol_rel = 1e-12;
  options.ftol_rel = 1e-15;
  options.constraint_tol = 1e-10;
  options.max_evaluations = c.algorithm.rfind("GN_", 0) == 0 ? 20000 : 5000;
  options.multistart = c.multistart;
  const OptimizationSummary s = RunNlopt(evaluator, options);
  const double err = (s.x - KnownOptimum(c.problem)).lpNorm<Eigen::Infinity>();
  fmt::print("{:<20} {:<10} x error {:.2e}  |proj grad| {:.2e}  compl {:.2e}  viol {:.2e}  "
             "evaluations {} ({} fwd, {} adj)  {}\n",
             c.problem, c.algorithm, err, s.first_order.projected_gradient,
             s.first_order.complementarity, s.first_order.max_violation, evaluator.evaluations(),
             evaluator.forward_runs(), evaluator.adjoint_sweeps(), s.termination);
  EXPECT_TRUE(s.success) << s.termination << " " << s.message;
  EXPECT_LT(err, c.x_tol);
  ASSERT_TRUE(s.first_order.computed);
  EXPECT_LT(s.first_order.max_violation, 1e-8);
  if (c.x_tol <= 1e-6) {
    EXPECT_LT(s.first_order.projected_gradient, 1e-5);
    EXPECT_LT(s.first_order.complementarity, 1e-8);
    EXPECT_LT(s.first_order.multiplier_sign_error, 1e-8);
  }
}

// A derivative-free run stopped early anywhere on its path returns the
// best feasible point it evaluated whenever it evaluated one, whatever
// point NLopt returned (COBYLA's iterates cross the constraint).
// The smallest objective over the feasible points `evaluator` evaluated
// (infinity: none).
double BestFeasibleObjective(CachedEvaluator& evaluator, double constraint_tol) {
  double best = std::numeric_limits<double>::infinity();
  for (const EvaluationEntry* e : evaluator.used())
    if (e->values.ok && evaluator.problem().MaxViolation(e->values.constraints) <= constraint_tol)
      best = std::min(best, e->values.objective);
  return best;
}

TEST(NloptDerivativeFree, ReturnsTheBestFeasiblePointEvaluated) {
  const auto problem = MakeAnalyticProblem("rosenbrock_disk");
  int replaced = 0;
  for (int budget = 4; budget <= 60; budget += 4) {
    SCOPED_TRACE(budget);
    EvaluationRecord record({}, *problem, "t", false);
    CachedEvaluator evaluator(*problem, record);
    OptimizerOptions options;
    options.algorithm = "LN_COBYLA";
    options.constraint_tol = 1e-10;
    options.max_evaluations = budget;
    const OptimizationSummary s = RunNlopt(evaluator, options);
    const double best = BestFeasibleObjective(evaluator, options.constraint_tol);
    if (!std::isfinite(best)) continue;
    EXPECT_LE(problem->MaxViolation(s.constraints), options.constraint_tol);
    EXPECT_EQ(s.objective, best);
    replaced += !s.selection.empty();
  }
  // The early stops do cross the constraint: the rule is exercised.
  EXPECT_GT(replaced, 0);
}

// A gradient-based algorithm stopped by max_evaluations returns the best
// point it evaluated (SLSQP's own returned point is its last accepted
// iterate, which a line search's better trial point can beat), here on the
// unconstrained and the disk-constrained Rosenbrock problems.
TEST(NloptGradient, StoppedByTheBudgetReturnsTheBestPointEvaluated) {
  int replaced = 0;
  for (const char* name : {"rosenbrock_bound", "rosenbrock_disk"})
    for (int budget = 2; budget <= 30; budget += 2) {
      SCOPED_TRACE(fmt::format("{} budget {}", name, budget));
      const auto problem = MakeAnalyticProblem(name);
      EvaluationRecord record({}, *problem, "t", false);
      CachedEvaluator evaluator(*problem, record);
      OptimizerOptions options;
      options.algorithm = "LD_SLSQP";
      options.constraint_tol = 1e-10;
      options.max_evaluations = budget;
      const OptimizationSummary s = RunNlopt(evaluator, options);
      const double best = BestFeasibleObjective(evaluator, options.constraint_tol);
      if (!std::isfinite(best)) continue;
      EXPECT_EQ(s.objective, best);
      replaced += !s.selection.empty();
    }
  EXPECT_GT(replaced, 0);
}

// Gradient-based to 1e-6; derivative-free ones stop on their own step
// tolerance and reach 1e-4 (BOBYQA, COBYLA) on the curved valley; ISRES,
// a stochastic global search, 1e-2.
INSTANTIATE_TEST_SUITE_P(
    All, NloptOnAnalytic,
    ::testing::Values(Case{"rosenbrock_bound", "LD_SLSQP", 1e-6}, Case{"rosenbrock_disk", "LD_SLSQP", 1e-6},
                      Case{"rosenbrock_circle", "LD_SLSQP", 1e-6}, Case{"rosenbrock_4d", "LD_SLSQP", 1e-6},
                      Case{"neg_rosenbrock_disk", "LD_SLSQP", 1e-6},
                      Case{"rosenbrock_bound", "LD_MMA", 1e-6}, Case{"rosenbrock_disk", "LD_MMA", 1e-6},
                      Case{"rosenbrock_bound", "LD_LBFGS", 1e-6}, Case{"rosenbrock_4d", "LD_LBFGS", 1e-6},
                      Case{"rosenbrock_bound", "LN_BOBYQA", 1e-4}, Case{"rosenbrock_4d", "LN_BOBYQA", 1e-4},
                      Case{"rosenbrock_disk", "LN_COBYLA", 1e-4}, Case{"rosenbrock_circle", "LN_COBYLA", 1e-4},
                      Case{"rosenbrock_disk", "GN_ISRES", 1e-2},
                      Case{"rosenbrock_disk", "LD_SLSQP", 1e-6, 4}),
    [](const ::testing::TestParamInfo<Case>& i) {
      return i.param.problem + "_" + i.param.algorithm + (i.param.multistart > 1 ? "_multistart" : "");
    });

TEST(NloptDriver, RefusesFormulationsBeforeEvaluating) {
  for (const auto& [name, algorithm] :
       std::vector<std::pair<std::string, std::string>>{{"rosenbrock_disk", "LD_LBFGS"},
                                                        {"rosenbrock_circle", "LD_MMA"},
                                                        {"rosenbrock_disk", "LN_BOBYQA"},
                                                        {"rosenbrock_bound", "LD_NOSUCH"}}) {
    const auto problem = MakeAnalyticProblem(name);
    EvaluationRecord record({}, *problem, "t", false);
    CachedEvaluator evaluator(*problem, record);
    OptimizerOptions options;
    options.algorithm = algorithm;
    EXPECT_THROW(RunNlopt(evaluator, options), std::invalid_argument) << name << " " << algorithm;
    EXPECT_EQ(evaluator.new_evaluations(), 0) << name << " " << algorithm;
  }
}

}  // namespace
}  // namespace rowflow::optimize
