// `rowflow simulate CASE.toml --out DIR`: validate the case, run it, write
// the outputs of model/case_outputs.h (flow cases) or model/scull_outputs.h
// (scull cases). Exit codes: 0 completed, 1 the run failed (summary still
// written), 2 bad input (nothing written).
//
// Scull cases also take
//   --set NAME=VALUE     a forward-model parameter (model/parameter_registry.h;
//                        `rowflow parameters CASE.toml` lists them), repeated;
//                        DIR/case.toml carries the values as run;
//   --restart FILE       start from a checkpoint (model/scull_checkpoint.h) of
//                        the same mesh and time step instead of the case's
//                        initial state;
//   --checkpoint-out FILE  write the final state there.
//
// `rowflow parameters CASE.toml [--json]` prints the registry of a scull
// case: name, unit, value in the case, bounds, meaning.
#pragma once

#include <string>
#include <vector>

namespace rowflow::app {

struct SimulateArgs {
  std::string case_path;
  std::string out_dir;
  bool quiet = false;
  std::vector<std::string> sets;  // "name=value"
  std::string restart_path, checkpoint_out_path;
};

int RunSimulate(const SimulateArgs& args);

struct ParametersArgs {
  std::string case_path;
  bool json = false;
};

int RunParameters(const ParametersArgs& args);

}  // namespace rowflow::app
