// `[mpirun -np N] rowflow sensitivity STUDY.toml --out DIR [--resume]
// [--threads T] [--quiet]`: which parameters matter for the chosen outputs,
// by how much, and how sure we are (the study file:
// optimize/sensitivity/sensitivity_study.h; what runs and is written:
// optimize/sensitivity/sensitivity_runner.h). Under mpirun the evaluations
// are split across the ranks (optimize/batch/batch_evaluator.h); the report
// is the same whatever their number.
// Exit codes: 0 written; 1 a run or the report failed; 2 bad input (nothing
// written).
#pragma once

#include <string>

namespace rowflow::app {

struct SensitivityArgs {
  std::string study_path, out_dir, command_line;
  bool resume = false, quiet = false;
  int threads = -1;  // -1: the study's [batch] threads
};

// `argc`, `argv`: for MPI's initialization when launched by mpirun.
int RunSensitivity(const SensitivityArgs& args, int* argc, char*** argv);

}  // namespace rowflow::app
