// `rowflow simulate CASE.toml --out DIR`: validate the case, run it, write
// the outputs of model/case_outputs.h. Exit codes: 0 completed, 1 the run
// failed (summary still written), 2 bad input (nothing written).
#pragma once

#include <string>

namespace rowflow::app {

struct SimulateArgs {
  std::string case_path;
  std::string out_dir;
  bool quiet = false;
};

int RunSimulate(const SimulateArgs& args);

}  // namespace rowflow::app
