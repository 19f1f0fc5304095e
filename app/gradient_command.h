// `rowflow gradient CASE.toml --objective J --method adjoint|tangent|fd --out DIR`: the
// gradient of an objective over the forward model's outputs
// (adjoint/objective.h) with respect to registry parameters, written to
// DIR/gradient.json: the objective's value and unit, and per parameter its
// value, unit, derivative (objective unit per parameter unit), elasticity
// (p / J) dJ/dp and the finite-difference step. Options: --parameters
// a,b,... (default all), --step (relative to each parameter's range), --strokes
// (fixed length; default run.fixed_strokes or run.max_strokes), --threads,
// --set NAME=VALUE (the point), --start CHECKPOINT (the stored state every
// run starts from, e.g. a periodic state; default the case's initial
// state). adjoint (one sweep for all parameters) and
// tangent (one sweep per parameter) cover the parameters the sweeps
// differentiate (adjoint/sweep_gradient.h; the others are listed as such, or
// refused when named); fd covers all. --check runs the adjoint, tangent and
// fd gradients of the sweeps' parameters and prints the largest relative
// error against the adjoint on its last line.
// Exit codes: 0 written; 1 an evaluation failed (gradient.json says which);
// 2 bad input (nothing written).
#pragma once

#include <string>
#include <vector>

namespace rowflow::app {

struct GradientArgs {
  std::string case_path, out_dir, objective, method = "adjoint";
  std::string start_path;  // --start: a checkpoint (simulate --checkpoint-out) to start from
  std::vector<std::string> parameters, sets;
  double relative_step = 1e-4;
  int strokes = 0, threads = 1;
  bool check = false, quiet = false;
};

int RunGradient(const GradientArgs& args);

}  // namespace rowflow::app
