// The time loop of a flow case with a prescribed hull, written once: it
// advances the state, records constraint statistics and volume bookkeeping,
// and hands every step to an observer (progress, outputs). Writing files is
// the observer's business (model/case_outputs.h), not the loop's.
#pragma once

#include <functional>
#include <map>
#include <optional>
#include <string>

#include "solver/model/flow_case.h"
#include "solver/model/kelvin_wake.h"
#include "solver/model/wake_angle.h"

namespace rowflow {

struct StepRecord {
  int step = 0;  // 1-based index of the step just taken
  int num_steps = 0;
  double time_s = 0.0;
  double wall_time_s = 0.0;  // since the loop started
  const FlowState* state = nullptr;
  const HullSamples* hull = nullptr;
  const StepDiagnostics* diagnostics = nullptr;
  // With output.resistance: -F_x of the hull pressure at time_s, N.
  std::optional<double> wave_resistance_N;
};

struct FlowRunSummary {
  enum class Termination { kNotRun, kCompleted, kFailed };
  Termination termination = Termination::kNotRun;
  std::string message = "not run";
  int steps = 0;
  double simulated_time_s = 0.0;
  double wall_time_s = 0.0;
  // Constraint solver per step: outer iterations and linear solves.
  double mean_iterations = 0.0, mean_linear_solves = 0.0;
  int max_iterations = 0, max_linear_solves = 0;
  // Cost units: triangular solves with a factor, numeric factorizations.
  double mean_triangular_solves = 0.0, mean_factorizations = 0.0;
  int max_triangular_solves = 0, max_factorizations = 0;
  double max_residual_m3 = 0.0;
  // Volume bookkeeping: V(T) - V(0) + outflow should vanish.
  double initial_volume_m3 = 0.0, final_volume_m3 = 0.0, boundary_outflow_m3 = 0.0;
  double volume_error_relative = 0.0;
  // Named outputs with units in the names (e.g. wake_half_angle_deg).
  std::map<std::string, double> outputs;
  WakeAngleResult wake;
  KelvinWakeResult kelvin;

  std::string BriefReport() const;
};

using StepObserver = std::function<void(const StepRecord&)>;

// Runs from the case's initial state to time.end_time_s. Never throws for a
// solver failure: that ends the run with Termination::kFailed and a message.
FlowRunSummary RunFlowCase(FlowCase& flow_case, const StepObserver& observer,
                           FlowState* final_state = nullptr);

}  // namespace rowflow
