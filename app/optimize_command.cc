#include "app/optimize_command.h"

#include <fmt/format.h>

#include <cstdio>

#include "optimize/study_config.h"
#include "optimize/study_runner.h"

namespace rowflow::app {

int RunOptimize(const OptimizeArgs& args) {
  optimize::StudyConfig study;
  try {
    study = optimize::ReadStudyConfig(args.study_path);
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow optimize: {}\nrowflow optimize: nothing was written\n", e.what());
    return 2;
  }
  optimize::StudyRunOptions options;
  options.out_dir = args.out_dir;
  options.resume = args.resume;
  options.quiet = args.quiet;
  options.command_line = args.command_line;
  return optimize::RunStudy(study, options);
}

}  // namespace rowflow::app
