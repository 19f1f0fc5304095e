// Calibration of a scull case against wave frames (issue 7): Ceres
// minimizes sum_k ((y_k(theta) - d_k) / sigma)^2 over the data's valid
// pixels (y: the observation operator, optimize/calibration/
// observation_operator.h), with bounds, a trust region (Levenberg-
// Marquardt) and analytic Jacobian columns from tangent sweeps
// (adjoint/scull_sweep.h, one per parameter); the covariance from
// ceres::Covariance (dense SVD, rank deficiency tolerated) gives standard
// deviations and correlations, and the spectrum of J^T J says which
// directions the data determine.
//
// Parameters (names as in the study file):
//   flow.chezy_m05_s      the Chezy coefficient
//   drag.friction_scale   (1 + k) a: the form factor k and the friction
//                         line's numerator a enter the drag only as this
//                         product (turbulent friction line C_f = a / x^2),
//                         so it is the identifiable combination; moved
//                         through a with k held
//   drag.ittc_b           the friction line's offset b
// Observations whose model point is off the domain (NaN) get a zero
// residual and Jacobian row, counted in the result.
//
// Ownership: value types; Calibrate runs the model itself.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "optimize/calibration/wave_frames.h"
#include "solver/model/case_config.h"

namespace rowflow::calibration {

struct CalibrationParameter {
  std::string name;
  double initial = 0.0, lower = 0.0, upper = 0.0;
};

// The parameter's value in `config`, and `config` with it set (throws
// std::invalid_argument naming an unknown parameter).
double CalibrationParameterValue(const CaseConfig& config, const std::string& name);
CaseConfig WithCalibrationParameter(CaseConfig config, const std::string& name, double value);

struct CalibrationOptions {
  // Measurement standard deviation, m; 0: the data's standard_deviation_m
  // if it has one, else estimated from the final residuals
  // (sigma^2 = sum r^2 / (m - n)).
  double sigma_m = 0.0;
  int max_iterations = 20;
  // Ceres' stopping tolerances. The cost is about half the number of
  // observations at the optimum and a one-standard-deviation move changes
  // it by 1/2, so a relative cost change of 1e-8 is far below what matters;
  // tighter, the one-sided derivatives of the few points that change cell
  // (observation_operator.h) leave a small gradient the trust region keeps
  // chasing with vanishing steps (measured: 21 iterations, cost constant to
  // 7 digits, at 1e-10).
  double function_tolerance = 1e-8, gradient_tolerance = 1e-10, parameter_tolerance = 1e-8;
  // A direction whose singular value of the weighted J (relative to the
  // largest) is below this is not identified.
  double identifiability_threshold = 1e-4;
  bool progress = true;  // one line per iteration (cost, gradient norm, step)
  bool IsValid(std::string* error) const;
};

struct CalibrationResult {
  bool ok = false;
  std::string message;      // Ceres' brief report, or why the calibration failed
  std::string termination;  // CONVERGENCE, NO_CONVERGENCE, FAILURE, ...
  std::vector<std::string> names;
  Eigen::VectorXd estimate, standard_deviation;  // NaN std: not identified
  Eigen::MatrixXd covariance, correlation;
  std::vector<bool> identified;
  // Singular values of the weighted Jacobian at the estimate (descending)
  // and their right singular vectors (columns), in the parameters' units
  // scaled by their initial values.
  Eigen::VectorXd singular_values;
  Eigen::MatrixXd singular_directions;
  double initial_cost = 0.0, final_cost = 0.0, sigma_m = 0.0;
  int iterations = 0, observations = 0, uncovered_observations = 0;
  int forward_runs = 0, tangent_sweeps = 0;
  // Measured costs: one tangent sweep in forward runs (their mean wall
  // times), and the model's wall time per iteration in forward runs (the
  // issue's target: at most 1 + 1.5 x number of parameters).
  double tangent_sweep_forward_units = 0.0, forward_units_per_iteration = 0.0;
  double wall_time_s = 0.0;
};

// Fits `parameters` of `base` (a scull case, flow mode) to `data`.
CalibrationResult CalibrateWaves(const CaseConfig& base, const WaveFrames& data,
                                 const std::vector<CalibrationParameter>& parameters,
                                 const CalibrationOptions& options);

}  // namespace rowflow::calibration
