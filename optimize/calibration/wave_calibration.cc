#include "optimize/calibration/wave_calibration.h"

#include <ceres/ceres.h>
#include <fmt/format.h>

#include <Eigen/SVD>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "adjoint/scull_sweep.h"
#include "optimize/calibration/observation_operator.h"
#include "solver/model/scull_run.h"

namespace rowflow::calibration {

double CalibrationParameterValue(const CaseConfig& c, const std::string& name) {
  if (name == "flow.chezy_m05_s") return c.flow.chezy_m05_s;
  if (!c.scull) throw std::invalid_argument("calibration: the case has no [boat]: not a scull case");
  if (name == "drag.friction_scale") return (1.0 + c.scull->drag.form_factor_k) * c.scull->drag.ittc_a;
  if (name == "drag.ittc_b") return c.scull->drag.ittc_b;
  throw std::invalid_argument(fmt::format(
      "calibration parameter \"{}\" is not one of flow.chezy_m05_s, drag.friction_scale, drag.ittc_b", name));
}

CaseConfig WithCalibrationParameter(CaseConfig c, const std::string& name, double value) {
  CalibrationParameterValue(c, name);  // the name's check
  if (name == "flow.chezy_m05_s") c.flow.chezy_m05_s = value;
  if (name == "drag.friction_scale") c.scull->drag.ittc_a = value / (1.0 + c.scull->drag.form_factor_k);
  if (name == "drag.ittc_b") c.scull->drag.ittc_b = value;
  return c;
}

bool CalibrationOptions::IsValid(std::string* error) const {
  if (!(sigma_m >= 0 && std::isfinite(sigma_m))) {
    *error = fmt::format("calibration.sigma_m = {} must be >= 0", sigma_m);
    return false;
  }
  if (!(max_iterations >= 1 && max_iterations <= 1000)) {
    *error = fmt::format("calibration.max_iterations = {} is out of range [1, 1000]", max_iterations);
    return false;
  }
  if (!(identifiability_threshold > 0 && identifiability_threshold < 1)) {
    *error = fmt::format("calibration.identifiability_threshold = {} is out of range (0, 1)",
                         identifiability_threshold);
    return false;
  }
  return true;
}

namespace {

// Runs the model at theta = scale .* z, once per point for the residuals
// and, when asked, one tangent sweep per parameter for the Jacobian.
class Evaluator {
 public:
  Evaluator(const CaseConfig& base, const WaveFrames& data, const std::vector<CalibrationParameter>& p,
            Eigen::VectorXd scale, double sigma)
      : base_(base), data_(data), params_(p), scale_(std::move(scale)), sigma_(sigma) {
    ScullModel model(base_);
    const FlowCase& fc = *model.flow_case();
    op_ = std::make_unique<ObservationOperator>(fc.mesh(), fc.step().locator(), data_,
                                                base_.frame == "boat_fixed", base_.motion.x0_m);
  }
  int m() const { return op_->num_observations(); }
  int n() const { return static_cast<int>(params_.size()); }

  CaseConfig ConfigAt(const Eigen::VectorXd& z) const {
    CaseConfig c = base_;
    for (int i = 0; i < n(); ++i) c = WithCalibrationParameter(c, params_[i].name, scale_[i] * z[i]);
    return c;
  }

  // Residuals (and the Jacobian, d r / d z) at z; false when a run fails.
  bool Evaluate(const Eigen::VectorXd& z, bool jacobian) {
    // The trust region comes back to its last accepted point after a
    // rejected candidate: keep the point before the current one too.
    if (has_point_ && z != z_ && has_kept_ && z == kept_z_ && (!jacobian || kept_has_jacobian_)) {
      std::swap(z_, kept_z_);
      std::swap(residual_, kept_residual_);
      std::swap(jacobian_, kept_jacobian_);
      std::swap(has_jacobian_, kept_has_jacobian_);
      std::swap(uncovered, kept_uncovered_);
      return true;
    }
    const bool same = has_point_ && z == z_;
    if (same && (!jacobian || has_jacobian_)) return true;
    const CaseConfig config = ConfigAt(z);
    ScullModel model(config);
    if (!same) {
      if (has_point_) {
        kept_z_ = z_;
        kept_residual_ = residual_;
        kept_jacobian_ = jacobian_;
        kept_has_jacobian_ = has_jacobian_;
        kept_uncovered_ = uncovered;
        has_kept_ = true;
      }
      const auto t0 = std::chrono::steady_clock::now();
      const ScullRunSummary sum = ObserveScullRun(model, op_.get());
      forward_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++forward_runs;
      if (!sum.ok()) {
        message = "forward run failed: " + sum.message;
        return false;
      }
      residual_.resize(m());
      uncovered = 0;
      for (int k = 0; k < m(); ++k) {
        const double y = op_->values()[k];
        if (std::isnan(y)) ++uncovered;
        residual_[k] = std::isnan(y) ? 0.0 : (y - op_->data_values()[k]) / sigma_;
      }
      z_ = z;
      has_point_ = true;
      has_jacobian_ = false;
    }
    if (!jacobian) return true;
    jacobian_.resize(m(), n());
    const ScullState start = model.InitialState();
    const adjoint::Objective objective = adjoint::Objective::Parse("mean_speed_m_s");
    const adjoint::ScullStepLinearization shape(model);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(start.flow.eta_m.size());
    for (int i = 0; i < n(); ++i) {
      adjoint::ScullParameterVector dp;
      const std::string& name = params_[i].name;
      if (name == "flow.chezy_m05_s") dp.chezy_m05_s = scale_[i];
      if (name == "drag.friction_scale") dp.ittc_a = scale_[i] / (1.0 + config.scull->drag.form_factor_k);
      if (name == "drag.ittc_b") dp.ittc_b = scale_[i];
      op_->Begin();
      op_->AddLevel(start.time_s, start.flow.eta_m, start.q[0], &zero, 0.0);
      const auto t0 = std::chrono::steady_clock::now();
      const adjoint::SweepResult t = adjoint::TangentSweep(
          model, start, shape.Zero(), dp, objective,
          [&](int, const ScullState& after, const adjoint::ScullStateVector& d) {
            op_->AddLevel(after.time_s, after.flow.eta_m, after.q[0], &d.eta_m, d.q[0]);
          });
      ++tangent_sweeps;
      tangent_time_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (!t.ok) {
        message = "tangent sweep failed: " + t.message;
        return false;
      }
      op_->Finish();
      for (int k = 0; k < m(); ++k) {
        const double d = op_->tangent()[k];
        jacobian_(k, i) = std::isnan(d) || residual_[k] == 0.0 ? 0.0 : d / sigma_;
      }
    }
    has_jacobian_ = true;
    return true;
  }
  const Eigen::VectorXd& residual() const { return residual_; }
  const Eigen::MatrixXd& jacobian() const { return jacobian_; }

  int forward_runs = 0, tangent_sweeps = 0, uncovered = 0;
  double forward_time_s = 0.0, tangent_time_s = 0.0;
  std::string message;

 private:
  const CaseConfig& base_;
  const WaveFrames& data_;
  const std::vector<CalibrationParameter>& params_;
  Eigen::VectorXd scale_;
  double sigma_;
  std::unique_ptr<ObservationOperator> op_;
  Eigen::VectorXd z_, residual_;
  Eigen::MatrixXd jacobian_;
  bool has_point_ = false, has_jacobian_ = false;
  // The point before, as the trust region may return to it.
  Eigen::VectorXd kept_z_, kept_residual_;
  Eigen::MatrixXd kept_jacobian_;
  bool has_kept_ = false, kept_has_jacobian_ = false;
  int kept_uncovered_ = 0;
};

class WaveCost : public ceres::CostFunction {
 public:
  explicit WaveCost(Evaluator* e) : e_(e) {
    set_num_residuals(e->m());
    mutable_parameter_block_sizes()->push_back(e->n());
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::VectorXd z = Eigen::Map<const Eigen::VectorXd>(parameters[0], e_->n());
    const bool want = jacobians != nullptr && jacobians[0] != nullptr;
    if (!e_->Evaluate(z, want)) return false;
    Eigen::Map<Eigen::VectorXd>(residuals, e_->m()) = e_->residual();
    if (want)
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[0], e_->m(),
                                                                                          e_->n()) = e_->jacobian();
    return true;
  }

 private:
  Evaluator* e_;
};

class Progress : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    fmt::print("  iteration {:3d}  cost {:.6e}  |gradient| {:.3e}  |step| {:.3e}  {:.1f} s\n", s.iteration, s.cost,
               s.gradient_max_norm, s.step_norm, s.cumulative_time_in_seconds);
    return ceres::SOLVER_CONTINUE;
  }
};

}  // namespace

CalibrationResult CalibrateWaves(const CaseConfig& base, const WaveFrames& data,
                                 const std::vector<CalibrationParameter>& parameters,
                                 const CalibrationOptions& options) {
  const auto wall0 = std::chrono::steady_clock::now();
  CalibrationResult res;
  std::string error;
  if (!options.IsValid(&error)) {
    res.message = error;
    return res;
  }
  const int n = static_cast<int>(parameters.size());
  if (n == 0) {
    res.message = "calibration: no parameters";
    return res;
  }
  Eigen::VectorXd scale(n), z(n);
  try {
    for (int i = 0; i < n; ++i) {
      const CalibrationParameter& p = parameters[i];
      CalibrationParameterValue(base, p.name);
      if (!(p.lower < p.upper) || !(p.initial >= p.lower && p.initial <= p.upper) || p.initial == 0.0)
        throw std::invalid_argument(fmt::format(
            "calibration parameter {}: initial {} must lie in [lower {}, upper {}] and be non-zero", p.name,
            p.initial, p.lower, p.upper));
      scale[i] = std::abs(p.initial);
      z[i] = p.initial / scale[i];
      res.names.push_back(p.name);
    }
  } catch (const std::invalid_argument& e) {
    res.message = e.what();
    return res;
  }
  const bool estimate_sigma = options.sigma_m == 0.0 && !(data.standard_deviation_m > 0);
  const double sigma = options.sigma_m > 0 ? options.sigma_m : (data.standard_deviation_m > 0 ? data.standard_deviation_m : 1.0);
  Evaluator eval(base, data, parameters, scale, sigma);
  res.observations = eval.m();

  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  problem.AddResidualBlock(new WaveCost(&eval), nullptr, z.data());
  for (int i = 0; i < n; ++i) {
    problem.SetParameterLowerBound(z.data(), i, parameters[i].lower / scale[i]);
    problem.SetParameterUpperBound(z.data(), i, parameters[i].upper / scale[i]);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.num_threads = 1;
  Progress progress;
  if (options.progress) so.callbacks.push_back(&progress);
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  res.message = summary.BriefReport();
  res.termination = ceres::TerminationTypeToString(summary.termination_type);
  res.initial_cost = summary.initial_cost;
  res.final_cost = summary.final_cost;
  res.iterations = static_cast<int>(summary.iterations.size());
  if (!summary.IsSolutionUsable()) {
    res.message = "calibration: " + summary.message + (eval.message.empty() ? "" : " (" + eval.message + ")");
    res.forward_runs = eval.forward_runs;
    res.tangent_sweeps = eval.tangent_sweeps;
    return res;
  }
  res.estimate = scale.cwiseProduct(z);
  // The weighted Jacobian at the estimate, its spectrum and the covariance.
  if (!eval.Evaluate(z, true)) {
    res.message = "calibration: " + eval.message;
    return res;
  }
  res.uncovered_observations = eval.uncovered;
  const double dof = std::max(1, eval.m() - eval.uncovered - n);
  res.sigma_m = estimate_sigma ? std::sqrt(2.0 * res.final_cost / dof) : sigma;
  const double s2 = estimate_sigma ? res.sigma_m * res.sigma_m : 1.0;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(eval.jacobian(), Eigen::ComputeThinV);
  res.singular_values = svd.singularValues();
  res.singular_directions = svd.matrixV();
  const double smax = res.singular_values.size() ? res.singular_values[0] : 0.0;
  res.identified.assign(n, true);
  for (int j = 0; j < n; ++j)
    if (!(res.singular_values[j] > options.identifiability_threshold * smax))
      for (int i = 0; i < n; ++i)
        if (std::abs(res.singular_directions(i, j)) > std::sqrt(0.5) - 1e-12 || smax == 0.0) res.identified[i] = false;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = options.identifiability_threshold * options.identifiability_threshold;
  ceres::Covariance covariance(co);
  std::vector<std::pair<const double*, const double*>> blocks = {{z.data(), z.data()}};
  Eigen::MatrixXd cz = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::quiet_NaN());
  if (covariance.Compute(blocks, &problem)) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(n, n);
    covariance.GetCovarianceBlock(z.data(), z.data(), c.data());
    cz = c;
  }
  res.covariance = s2 * scale.asDiagonal() * cz * scale.asDiagonal();
  res.standard_deviation = res.covariance.diagonal().cwiseSqrt();
  res.correlation.resize(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      res.correlation(i, j) = res.covariance(i, j) / (res.standard_deviation[i] * res.standard_deviation[j]);
  // Not identified either: a direction the spectrum calls null, or a
  // standard deviation beyond the estimate itself (or none).
  for (int i = 0; i < n; ++i) {
    if (!(res.standard_deviation[i] < std::abs(res.estimate[i]))) res.identified[i] = false;
    if (!res.identified[i]) res.standard_deviation[i] = std::numeric_limits<double>::quiet_NaN();
  }
  res.forward_runs = eval.forward_runs;
  res.tangent_sweeps = eval.tangent_sweeps;
  if (eval.forward_runs > 0 && res.iterations > 0) {
    const double unit = eval.forward_time_s / eval.forward_runs;
    res.tangent_sweep_forward_units = eval.tangent_time_s / std::max(1, eval.tangent_sweeps) / unit;
    res.forward_units_per_iteration = (eval.forward_time_s + eval.tangent_time_s) / unit / res.iterations;
  }
  res.ok = true;
  res.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return res;
}

}  // namespace rowflow::calibration
