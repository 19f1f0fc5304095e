// `rowflow optimize STUDY.toml --out DIR [--resume] [--quiet]`: runs a study
// (optimize/study_config.h, optimize/study_runner.h). Exit codes: 0 done;
// 1 the optimizer or an evaluation failed; 2 bad input (nothing written).
#pragma once

#include <string>

namespace rowflow::app {

struct OptimizeArgs {
  std::string study_path, out_dir, command_line;
  bool resume = false, quiet = false;
};

int RunOptimize(const OptimizeArgs& args);

}  // namespace rowflow::app
