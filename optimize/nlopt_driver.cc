#include "optimize/nlopt_driver.h"

#include <fmt/format.h>
#include <nlopt.h>
#include <nlopt.hpp>

#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <random>
#include <set>
#include <stdexcept>

#include "optimize/first_order_conditions.h"
#include "optimize/unit_box.h"

namespace rowflow::optimize {

namespace {

// What each algorithm takes (NLopt's documentation, "Nonlinear constraints").
bool TakesInequalities(const std::string& a) {
  static const std::set<std::string> s = {"LD_SLSQP", "LD_MMA", "LD_CCSAQ", "LN_COBYLA",
                                          "GN_ISRES", "GN_ORIG_DIRECT", "GN_ORIG_DIRECT_L",
                                          "LD_AUGLAG", "LN_AUGLAG", "AUGLAG"};
  return s.count(a) > 0;
}
bool TakesEqualities(const std::string& a) {
  static const std::set<std::string> s = {"LD_SLSQP", "LN_COBYLA", "GN_ISRES", "LD_AUGLAG",
                                          "LN_AUGLAG", "AUGLAG"};
  return s.count(a) > 0;
}

struct Context {
  CachedEvaluator& evaluator;
  const Problem& problem;
  UnitBox box;
  double sign = 1.0, scale = 1.0;
  const OptimizerOptions& options;
  const std::function<void(const IterationReport&)>& progress;
  std::chrono::steady_clock::time_point t0;
  nlopt::opt* opt = nullptr;
  int iteration = 0;
  std::string failure;  // the first failed evaluation
  bool out_of_evaluations = false;
  // The evaluator's own exception (the record could not be written: a full
  // disk, an I/O error). NLopt's C++ wrapper would replace it by "nlopt
  // failure"; it is kept here, NLopt stopped, and rethrown after it returns.
  std::exception_ptr error;

  const PointValues* At(const double* z, bool gradient) {
    const int n = problem.num_variables();
    const Eigen::VectorXd x = box.ToX(Eigen::Map<const Eigen::VectorXd>(z, n));
    if (error) {
      opt->force_stop();
      return nullptr;
    }
    const PointValues* found = nullptr;
    try {
      found = &evaluator.At(x, gradient);
    } catch (...) {
      error = std::current_exception();
      opt->force_stop();
      return nullptr;
    }
    const PointValues& v = *found;
    if (!v.ok) {
      if (failure.empty())
        failure = fmt::format("evaluation {} failed: {}", evaluator.evaluations() - 1, v.message);
      opt->force_stop();
      return nullptr;
    }
    if (evaluator.evaluations() >= options.max_evaluations) out_of_evaluations = true;
    return &v;
  }
};


double ObjectiveCallback(unsigned n, const double* z, double* grad, void* data) {
  auto* c = static_cast<Context*>(data);
  const PointValues* v = c->At(z, grad != nullptr);
  if (!v) return std::numeric_limits<double>::quiet_NaN();
  double gnorm = std::numeric_limits<double>::quiet_NaN();
  if (grad) {
    const Eigen::VectorXd gz = c->box.GradientToZ(v->objective_gradient);
    for (unsigned j = 0; j < n; ++j) grad[j] = c->sign * gz[j] / c->scale;
    gnorm = c->box.BoundProjectedGradientNorm(c->box.ToX(Eigen::Map<const Eigen::VectorXd>(z, n)),
                                              v->objective_gradient, c->sign);
  }
  ++c->iteration;
  if (c->progress)
    c->progress({c->iteration, v->objective, c->problem.MaxViolation(v->constraints), gnorm,
                 c->evaluator.evaluations(),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - c->t0).count()});
  // Stop after this point once the budget of distinct points is spent.
  if (c->out_of_evaluations) c->opt->force_stop();
  return c->sign * v->objective / c->scale;
}

struct ConstraintData {
  Context* context;
  int index;
};

// NLopt's form fc(z) <= 0 (or = 0): c - b for "<=" and "=", b - c for ">=".
double ConstraintCallback(unsigned n, const double* z, double* grad, void* data) {
  auto* d = static_cast<ConstraintData*>(data);
  Context* c = d->context;
  const PointValues* v = c->At(z, grad != nullptr);
  if (!v) return std::numeric_limits<double>::quiet_NaN();
  const ConstraintSpec& k = c->problem.constraints()[d->index];
  const double s = k.kind == ConstraintKind::kAtLeast ? -1.0 : 1.0;
  if (grad) {
    const Eigen::VectorXd gz =
        c->box.GradientToZ(v->constraint_jacobian.row(d->index).transpose());
    for (unsigned j = 0; j < n; ++j) grad[j] = s * gz[j];
  }
  return s * (v->constraints[d->index] - k.bound);
}

std::string ResultName(nlopt::result r) {
  return nlopt_result_to_string(static_cast<nlopt_result>(r));
}

// Derivative-free algorithms (COBYLA) may stop at a point that violates an
// inequality constraint by more than constraint_tol, and any algorithm
// stopped by max_evaluations may return a point worse than one it
// evaluated (SLSQP returns its last accepted iterate): then *best_z becomes
// the best feasible point evaluated, as OptimizationSummary::x promises.
// Not with equality constraints, which such algorithms meet only
// approximately. Returns how the point was chosen (empty: unchanged).
std::string KeepBestFeasibleEvaluated(CachedEvaluator& evaluator, const OptimizerOptions& options,
                                      const UnitBox& box, double sign, Eigen::VectorXd* best_z, double* best_f,
                                      bool* best_feasible) {
  const Problem& problem = evaluator.problem();
  for (const auto& c : problem.constraints())
    if (c.kind == ConstraintKind::kEqual) return {};
  const double returned_violation = problem.MaxViolation(evaluator.At(box.ToX(*best_z), false).constraints);
  bool replaced = false;
  for (const EvaluationEntry* e : evaluator.used()) {
    if (!e->values.ok || problem.MaxViolation(e->values.constraints) > options.constraint_tol) continue;
    const double fs = sign * e->values.objective;
    if (!*best_feasible || fs < *best_f) {
      *best_feasible = true;
      *best_f = fs;
      *best_z = box.ToZ(e->x);
      replaced = true;
    }
  }
  if (!replaced) return {};
  return fmt::format(
      "the best feasible point evaluated (NLopt's returned point {}, largest violation {:.3g} in its "
      "constraint's unit, constraint_tol {:.3g})",
      returned_violation > options.constraint_tol ? "is infeasible" : "is feasible but worse", returned_violation,
      options.constraint_tol);
}

}  // namespace

void CheckNloptFormulation(const Problem& problem, const OptimizerOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw std::invalid_argument(error);
  if (options.library != "nlopt")
    throw std::invalid_argument(fmt::format("RunNlopt: library \"{}\"", options.library));
  const std::string& a = options.algorithm;
  int equalities = 0, inequalities = 0;
  for (const auto& k : problem.constraints()) (k.kind == ConstraintKind::kEqual ? equalities : inequalities)++;
  if (equalities > 0 && !TakesEqualities(a))
    throw std::invalid_argument(fmt::format(
        "algorithm.name = \"{}\" takes no equality constraints and the study has {}: use "
        "LD_SLSQP, LN_COBYLA, GN_ISRES or Ipopt, or hold the quantity by construction",
        a, equalities));
  if (inequalities > 0 && !TakesInequalities(a))
    throw std::invalid_argument(fmt::format(
        "algorithm.name = \"{}\" takes bounds only and the study has {} inequality constraints: "
        "use LD_SLSQP, LD_MMA, LD_CCSAQ, LN_COBYLA, GN_ISRES or Ipopt",
        a, inequalities));
  const int n = problem.num_variables();
  for (int j = 0; j < n; ++j)
    if (!(problem.variables()[j].upper > problem.variables()[j].lower))
      throw std::invalid_argument(fmt::format("design variable {}: upper bound {} not above lower {}",
                                              problem.variables()[j].name, problem.variables()[j].upper,
                                              problem.variables()[j].lower));

}

OptimizationSummary RunNlopt(CachedEvaluator& evaluator, const OptimizerOptions& options,
                             const std::function<void(const IterationReport&)>& progress) {
  const Problem& problem = evaluator.problem();
  CheckNloptFormulation(problem, options);
  const std::string& a = options.algorithm;
  const int n = problem.num_variables();
  OptimizationSummary summary;
  summary.algorithm = "nlopt " + a;
  const auto t0 = std::chrono::steady_clock::now();
  const bool gradient = options.uses_gradients();
  Context context{evaluator, problem, UnitBox(problem), problem.maximize() ? -1.0 : 1.0, 1.0,
                  options, progress, t0, nullptr, 0, std::string(), false, nullptr};

  const Eigen::VectorXd x0 = problem.initial_point();
  // The objective's scale from the initial point (its value only).
  if (options.objective_scale > 0) {
    context.scale = options.objective_scale;
  } else {
    const PointValues& v0 = evaluator.At(x0, gradient);
    if (!v0.ok) {
      summary.message = "the initial point failed: " + v0.message;
      summary.termination = "FAILED_EVALUATION";
      return summary;
    }
    context.scale = v0.objective != 0.0 ? std::abs(v0.objective) : 1.0;
  }

  // Starting points: x0, then uniform draws in the unit box.
  std::vector<Eigen::VectorXd> starts = {context.box.ToZ(x0)};
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  for (int s = 1; s < options.multistart; ++s) {
    Eigen::VectorXd z(n);
    for (int j = 0; j < n; ++j) z[j] = uniform(rng);
    starts.push_back(z);
  }

  std::vector<ConstraintData> cdata;
  for (int i = 0; i < problem.num_constraints(); ++i) cdata.push_back({&context, i});
  double best_f = std::numeric_limits<double>::infinity();
  bool have_best = false, best_feasible = false;
  Eigen::VectorXd best_z;
  nlopt::result best_result = nlopt::FAILURE;
  for (size_t s = 0; s < starts.size(); ++s) {
    nlopt::opt opt(a.c_str(), static_cast<unsigned>(n));
    context.opt = &opt;
    opt.set_lower_bounds(std::vector<double>(n, 0.0));
    opt.set_upper_bounds(std::vector<double>(n, 1.0));
    opt.set_min_objective(ObjectiveCallback, &context);
    for (auto& d : cdata) {
      if (problem.constraints()[d.index].kind == ConstraintKind::kEqual)
        opt.add_equality_constraint(ConstraintCallback, &d, options.constraint_tol);
      else
        opt.add_inequality_constraint(ConstraintCallback, &d, options.constraint_tol);
    }
    opt.set_xtol_rel(options.xtol_rel);
    opt.set_ftol_rel(options.ftol_rel);
    opt.set_maxeval(options.max_evaluations);
    if (options.max_time_s > 0) opt.set_maxtime(options.max_time_s);
    if (options.population > 0) opt.set_population(static_cast<unsigned>(options.population));
    if (a.rfind("LN_", 0) == 0 || a.rfind("GN_", 0) == 0) {
      // Derivative-free initial step: a tenth of the box.
      opt.set_initial_step(std::vector<double>(n, 0.1));
    }
    nlopt::srand(options.seed + s);
    std::vector<double> z(starts[s].data(), starts[s].data() + n);
    double f = 0.0;
    nlopt::result r = nlopt::FAILURE;
    try {
      r = opt.optimize(z, f);
    } catch (const nlopt::forced_stop&) {
      r = nlopt::FORCED_STOP;
    } catch (const nlopt::roundoff_limited&) {
      r = nlopt::ROUNDOFF_LIMITED;
    } catch (const std::exception& e) {
      summary.message = fmt::format("NLopt ({}): {}", a, e.what());
      r = nlopt::FAILURE;
    }
    summary.iterations = context.iteration;
    if (context.error) std::rethrow_exception(context.error);
    if (!context.failure.empty()) break;
    // NLopt returns its best point; judge it by its own values.
    const Eigen::VectorXd zz = Eigen::Map<Eigen::VectorXd>(z.data(), n);
    const PointValues& v = evaluator.At(context.box.ToX(zz), false);
    if (!v.ok) break;
    const bool feasible = problem.MaxViolation(v.constraints) <= options.constraint_tol;
    const double fs = context.sign * v.objective;
    if (!have_best || (feasible && !best_feasible) || (feasible == best_feasible && fs < best_f)) {
      have_best = true;
      best_feasible = feasible;
      best_f = fs;
      best_z = zz;
      best_result = r;
    }
    if (context.out_of_evaluations) break;
  }
  if ((!gradient || context.out_of_evaluations) && have_best && context.failure.empty())
    summary.selection = KeepBestFeasibleEvaluated(evaluator, options, context.box, context.sign, &best_z,
                                                  &best_f, &best_feasible);
  summary.starts = static_cast<int>(starts.size());
  if (!context.failure.empty()) {
    summary.message = context.failure;
    summary.termination = "FAILED_EVALUATION";
  } else {
    // The budget of distinct points spent is NLopt's own MAXEVAL_REACHED.
    if (context.out_of_evaluations && best_result == nlopt::FORCED_STOP)
      best_result = nlopt::MAXEVAL_REACHED;
    summary.termination = ResultName(best_result);
    summary.success = best_result > 0 || best_result == nlopt::ROUNDOFF_LIMITED;
  }
  if (have_best) {
    summary.x = context.box.ToX(best_z);
    // The first-order conditions need the gradient at the optimum (for a
    // derivative-free algorithm, one more gradient evaluation, when the
    // problem has gradients).
    const PointValues& v = evaluator.At(summary.x, problem.differentiable());
    summary.objective = v.objective;
    summary.constraints = v.constraints;
    summary.first_order = ComputeFirstOrderConditions(problem, summary.x, v, context.sign,
                                                      context.scale, options.constraint_tol);
  }
  summary.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

}  // namespace rowflow::optimize
