#include "optimize/ipopt_driver.h"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <stdexcept>

#include "optimize/first_order_conditions.h"
#include "optimize/unit_box.h"

namespace rowflow::optimize {

namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt takes bounds beyond nlp_{lower,upper}_bound_inf (+-1e19) as absent.
constexpr double kNoBound = 2e19;
// Ipopt's own iteration limit: out of the way of max_evaluations and
// max_time_s, which are what a study sets.
constexpr int kMaxIterations = 100000;

std::string StatusText(Ipopt::ApplicationReturnStatus status) {
  switch (status) {
    case Ipopt::Solve_Succeeded: return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level: return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected: return "Infeasible_Problem_Detected";
    case Ipopt::Search_Direction_Becomes_Too_Small: return "Search_Direction_Becomes_Too_Small";
    case Ipopt::Diverging_Iterates: return "Diverging_Iterates";
    case Ipopt::User_Requested_Stop: return "User_Requested_Stop";
    case Ipopt::Feasible_Point_Found: return "Feasible_Point_Found";
    case Ipopt::Maximum_Iterations_Exceeded: return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed: return "Restoration_Failed";
    case Ipopt::Error_In_Step_Computation: return "Error_In_Step_Computation";
    case Ipopt::Maximum_CpuTime_Exceeded: return "Maximum_CpuTime_Exceeded";
    case Ipopt::Not_Enough_Degrees_Of_Freedom: return "Not_Enough_Degrees_Of_Freedom";
    case Ipopt::Invalid_Problem_Definition: return "Invalid_Problem_Definition";
    case Ipopt::Invalid_Option: return "Invalid_Option";
    case Ipopt::Invalid_Number_Detected: return "Invalid_Number_Detected";
    case Ipopt::Unrecoverable_Exception: return "Unrecoverable_Exception";
    case Ipopt::NonIpopt_Exception_Thrown: return "NonIpopt_Exception_Thrown";
    case Ipopt::Insufficient_Memory: return "Insufficient_Memory";
    case Ipopt::Internal_Error: return "Internal_Error";
  }
  return fmt::format("ApplicationReturnStatus {}", static_cast<int>(status));
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}


// The problem as Ipopt's TNLP sees it: min f(z) = sign * J(x(z)) / scale
// over the unit box z in [0, 1]^n, subject to the problem's c_i(x(z)) in
// their own units (g_l = g_u = bound for an equality, one side at
// +-kNoBound for an inequality). Every evaluation goes through the
// evaluator at x = box.ToX(z), so the same z is always the same x, bit for
// bit, and Ipopt's repeated calls at one point are answered by the cache.
class UnitBoxTnlp final : public Ipopt::TNLP {
 public:
  struct Result {
    bool finalized = false;           // finalize_solution was called
    Eigen::VectorXd z;                // Ipopt's final iterate
    Eigen::VectorXd lambda;           // Ipopt's constraint multipliers there
    std::string failure;              // the last failed evaluation, as text
    std::string stop_reason;          // why intermediate_callback stopped Ipopt
    std::exception_ptr error;         // the evaluator's own exception (the record's I/O)
    int last_iteration = 0;
  };

  UnitBoxTnlp(CachedEvaluator& evaluator, const OptimizerOptions& options, const UnitBox& box,
              Eigen::VectorXd z0, double sign, double scale,
              const std::function<void(const IterationReport&)>& progress,
              std::chrono::steady_clock::time_point start)
      : evaluator_(evaluator),
        problem_(evaluator.problem()),
        options_(options),
        box_(box),
        z0_(std::move(z0)),
        sign_(sign),
        scale_(scale),
        progress_(progress),
        start_(start),
        n_(problem_.num_variables()),
        m_(problem_.num_constraints()) {}

  const Result& result() const { return result_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag,
                    IndexStyleEnum& index_style) override {
    n = n_;
    m = m_;
    nnz_jac_g = n_ * m_;  // dense: every constraint may depend on every variable
    nnz_h_lag = 0;        // limited-memory Hessian
    index_style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* z_l, Number* z_u, Index m, Number* g_l,
                       Number* g_u) override {
    for (Index j = 0; j < n; ++j) {
      z_l[j] = 0.0;
      z_u[j] = 1.0;
    }
    for (Index i = 0; i < m; ++i) {
      const ConstraintSpec& spec = problem_.constraints()[i];
      g_l[i] = spec.kind == ConstraintKind::kAtMost ? -kNoBound : spec.bound;
      g_u[i] = spec.kind == ConstraintKind::kAtLeast ? kNoBound : spec.bound;
    }
    return true;
  }

  bool get_starting_point(Index n, bool init_z, Number* z, bool init_bound_multipliers,
                          Number* /*z_L*/, Number* /*z_U*/, Index /*m*/, bool init_lambda,
                          Number* /*lambda*/) override {
    // No warm start: Ipopt asks for multipliers only when told to.
    if (init_bound_multipliers || init_lambda) return false;
    if (init_z)
      for (Index j = 0; j < n; ++j) z[j] = z0_[j];
    return true;
  }

  bool eval_f(Index n, const Number* z, bool /*new_z*/, Number& f) override {
    const PointValues* v = At(n, z, false);
    if (!v) return false;
    f = sign_ * v->objective / scale_;
    return true;
  }

  bool eval_grad_f(Index n, const Number* z, bool /*new_z*/, Number* grad_f) override {
    const PointValues* v = At(n, z, true);
    if (!v) return false;
    Eigen::Map<Eigen::VectorXd>(grad_f, n) = (sign_ / scale_) * box_.GradientToZ(v->objective_gradient);
    return true;
  }

  bool eval_g(Index n, const Number* z, bool /*new_z*/, Index m, Number* g) override {
    const PointValues* v = At(n, z, false);
    if (!v) return false;
    Eigen::Map<Eigen::VectorXd>(g, m) = v->constraints;
    return true;
  }

  bool eval_jac_g(Index n, const Number* z, bool /*new_z*/, Index m, Index /*nele_jac*/,
                  Index* row, Index* col, Number* values) override {
    if (!values) {  // the structure: dense, row by row
      for (Index i = 0; i < m; ++i)
        for (Index j = 0; j < n; ++j) {
          row[i * n + j] = i;
          col[i * n + j] = j;
        }
      return true;
    }
    const PointValues* v = At(n, z, true);
    if (!v) return false;
    for (Index i = 0; i < m; ++i)
      Eigen::Map<Eigen::VectorXd>(values + i * n, n) =
          box_.GradientToZ(v->constraint_jacobian.row(i).transpose());
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode /*mode*/, Index iter, Number /*obj_value*/,
                             Number /*inf_pr*/, Number /*inf_du*/, Number /*mu*/,
                             Number /*d_norm*/, Number /*regularization_size*/,
                             Number /*alpha_du*/, Number /*alpha_pr*/, Index /*ls_trials*/,
                             const Ipopt::IpoptData* /*ip_data*/,
                             Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    result_.last_iteration = iter;
    if (result_.error) return false;
    const double elapsed_s = Seconds(start_);
    if (progress_) {
      // The last point evaluated successfully: at this call, Ipopt's current
      // iterate (its convergence test has just asked for the gradients there).
      IterationReport r;
      r.iteration = iter;
      r.objective = last_ok_ ? last_ok_->objective : std::numeric_limits<double>::quiet_NaN();
      r.max_violation = last_ok_ ? problem_.MaxViolation(last_ok_->constraints)
                                 : std::numeric_limits<double>::quiet_NaN();
      r.gradient_norm = last_ok_ && last_ok_->has_gradient
                            ? box_.BoundProjectedGradientNorm(last_x_, last_ok_->objective_gradient, sign_)
                            : std::numeric_limits<double>::quiet_NaN();
      r.evaluations = evaluator_.evaluations();
      r.elapsed_s = elapsed_s;
      progress_(r);
    }
    if (evaluator_.evaluations() >= options_.max_evaluations) {
      result_.stop_reason = fmt::format("stopped at max_evaluations = {} ({} evaluations)",
                                        options_.max_evaluations, evaluator_.evaluations());
      return false;
    }
    if (options_.max_time_s > 0.0 && elapsed_s >= options_.max_time_s) {
      result_.stop_reason =
          fmt::format("stopped at max_time_s = {} s (wall clock {:.3f} s)", options_.max_time_s,
                      elapsed_s);
      return false;
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn /*status*/, Index n, const Number* z,
                         const Number* /*z_L*/, const Number* /*z_U*/, Index m,
                         const Number* /*g*/, const Number* lambda, Number /*obj_value*/,
                         const Ipopt::IpoptData* /*ip_data*/,
                         Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) override {
    result_.finalized = true;
    result_.z = Eigen::Map<const Eigen::VectorXd>(z, n);
    result_.lambda = Eigen::Map<const Eigen::VectorXd>(lambda, m);
  }

 private:
  // The values at z (gradients if asked), or null when the evaluation failed
  // (noted for the summary) or the evaluator threw (kept to rethrow after
  // Ipopt returns: a record that cannot be written must stop the study).
  const PointValues* At(Index n, const Number* z, bool gradient) {
    if (result_.error) return nullptr;
    const Eigen::VectorXd x = box_.ToX(Eigen::Map<const Eigen::VectorXd>(z, n));
    try {
      const PointValues& v = evaluator_.At(x, gradient);
      if (!v.ok) {
        result_.failure = fmt::format("evaluation at x = ({}) failed: {}",
                                      fmt::join(x.data(), x.data() + n, ", "), v.message);
        return nullptr;
      }
      last_ok_ = &v;
      last_x_ = x;
      return &v;
    } catch (...) {
      result_.error = std::current_exception();
      return nullptr;
    }
  }

  CachedEvaluator& evaluator_;
  const Problem& problem_;
  const OptimizerOptions& options_;
  const UnitBox& box_;
  const Eigen::VectorXd z0_;
  const double sign_, scale_;  // f = sign * J / scale
  const std::function<void(const IterationReport&)>& progress_;
  const std::chrono::steady_clock::time_point start_;
  const int n_, m_;
  const PointValues* last_ok_ = nullptr;  // owned by the record, valid for its lifetime
  Eigen::VectorXd last_x_;                // where last_ok_ was evaluated
  Result result_;
};

void CheckOptions(const OptimizerOptions& o) {
  if (o.algorithm != "ipopt")
    throw std::invalid_argument(
        fmt::format("[optimizer] algorithm = \"{}\": the Ipopt driver takes \"ipopt\"", o.algorithm));
  if (!(o.tol > 0.0))
    throw std::invalid_argument(fmt::format("[optimizer] tol = {}: must be > 0", o.tol));
  if (!(o.constraint_tol > 0.0))
    throw std::invalid_argument(
        fmt::format("[optimizer] constraint_tol = {}: must be > 0", o.constraint_tol));
  if (o.max_evaluations < 1)
    throw std::invalid_argument(
        fmt::format("[optimizer] max_evaluations = {}: must be >= 1", o.max_evaluations));
  if (!(o.max_time_s >= 0.0))
    throw std::invalid_argument(
        fmt::format("[optimizer] max_time_s = {}: must be >= 0 (0: no limit)", o.max_time_s));
  if (!(o.objective_scale >= 0.0))
    throw std::invalid_argument(fmt::format(
        "[optimizer] objective_scale = {}: must be >= 0 (0: |J(x0)|)", o.objective_scale));
}

void AppendMessage(std::string* message, const std::string& more) {
  if (more.empty()) return;
  if (!message->empty()) *message += "; ";
  *message += more;
}

}  // namespace

OptimizationSummary RunIpopt(CachedEvaluator& evaluator, const OptimizerOptions& options,
                             const std::function<void(const IterationReport&)>& progress) {
  CheckOptions(options);
  const auto start = std::chrono::steady_clock::now();
  const Problem& problem = evaluator.problem();
  const UnitBox box(problem);
  const Eigen::VectorXd z0 = box.ToZ(problem.initial_point()).cwiseMax(0.0).cwiseMin(1.0);
  const double sign = problem.maximize() ? -1.0 : 1.0;

  OptimizationSummary summary;
  summary.algorithm = "ipopt (limited-memory Hessian)";
  summary.termination = "not run";

  // 1. The objective's scale: |J(x0)| unless given (1 when J(x0) is 0 or
  // cannot be evaluated; Ipopt then meets the failure at x0 itself).
  double scale = options.objective_scale;
  if (scale <= 0.0) {
    const PointValues& v0 = evaluator.At(box.ToX(z0), false);
    scale = v0.ok && std::isfinite(v0.objective) && v0.objective != 0.0 ? std::abs(v0.objective)
                                                                        : 1.0;
  }

  // 2. Ipopt's options, set before Initialize so that it checks them.
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetStringValue("hessian_approximation", "limited-memory");
  o.SetStringValue("mu_strategy", "adaptive");
  o.SetNumericValue("tol", options.tol);
  o.SetNumericValue("constr_viol_tol", options.constraint_tol);
  // "Acceptable" stops too must be feasible to constraint_tol (Ipopt's
  // default there is 1e-2).
  o.SetNumericValue("acceptable_constr_viol_tol", options.constraint_tol);
  o.SetIntegerValue("max_iter", kMaxIterations);
  // Iterates strictly inside [0, 1] (Ipopt relaxes bounds by 1e-8 by
  // default): outside, ToX clamps x to the bound, J is flat there while its
  // gradient is not, and the line search stalls (rosenbrock_bound: 37
  // iterations and 270 evaluations with the relaxation, 26 and 66 without).
  o.SetNumericValue("bound_relax_factor", 0.0);
  // Ipopt counts process CPU time; the wall clock is checked on every
  // iteration as well (intermediate_callback).
  if (options.max_time_s > 0.0) o.SetNumericValue("max_cpu_time", options.max_time_s);

  Ipopt::SmartPtr<UnitBoxTnlp> tnlp =
      new UnitBoxTnlp(evaluator, options, box, z0, sign, scale, progress, start);

  // 3. Solve. An empty options file name: no ipopt.opt from the working
  // directory changes a study behind its case file.
  Ipopt::ApplicationReturnStatus status = Ipopt::Internal_Error;
  try {
    status = app->Initialize("");
    if (status != Ipopt::Solve_Succeeded) {
      summary.termination = StatusText(status);
      summary.message = "Ipopt's Initialize failed (its options)";
    } else {
      status = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(Ipopt::GetRawPtr(tnlp)));
      summary.termination = StatusText(status);
      summary.success =
          status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
    }
  } catch (const Ipopt::IpoptException& e) {
    summary.success = false;
    summary.message = "Ipopt exception: " + e.Message();
  }
  const UnitBoxTnlp::Result& result = tnlp->result();
  if (result.error) std::rethrow_exception(result.error);
  if (Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics(); Ipopt::IsValid(stats))
    summary.iterations = stats->IterationCount();
  else
    summary.iterations = result.last_iteration;
  AppendMessage(&summary.message, result.stop_reason);
  if (!result.failure.empty()) {
    int failed = 0;  // distinct entries the evaluator has handed out
    for (const EvaluationEntry* e : evaluator.used()) failed += !e->values.ok;
    AppendMessage(&summary.message,
                  fmt::format("{} of {} evaluations failed, the last Ipopt asked for: {}", failed,
                              evaluator.evaluations(), result.failure));
  }

  // 4. The final point in user units with its values and the first-order
  // conditions under Ipopt's multipliers; the initial point when Ipopt
  // stopped before it had one.
  const Eigen::VectorXd z_final = result.finalized ? result.z : z0;
  summary.x = box.ToX(z_final);
  const PointValues& v = evaluator.At(summary.x, true);
  if (v.ok) {
    summary.objective = v.objective;
    summary.constraints = v.constraints;
    // Multipliers: Ipopt's lambda, per constraint, in the Lagrangian
    //   L(z, lambda) = f(z) + sum_i lambda_i c_i(x(z)) + bound terms,
    //   f = sign * J / scale,
    // so lambda_i is in scaled objective per unit of constraint i (the unit
    // box changes z, not c), and at a minimum lambda_i >= 0 on an active
    // c_i <= bound, <= 0 on an active c_i >= bound, free for an equality:
    // the convention of ComputeFirstOrderConditions' solver_multipliers.
    const Eigen::VectorXd* multipliers =
        result.finalized && result.lambda.size() == problem.num_constraints() ? &result.lambda
                                                                             : nullptr;
    summary.first_order = ComputeFirstOrderConditions(problem, summary.x, v, sign, scale,
                                                      options.constraint_tol, multipliers);
  } else {
    summary.success = false;
    AppendMessage(&summary.message, fmt::format("the final point's evaluation failed: {}", v.message));
  }
  summary.wall_time_s = Seconds(start);
  return summary;
}

}  // namespace rowflow::optimize
