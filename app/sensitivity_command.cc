#include "app/sensitivity_command.h"

#include <fmt/format.h>

#include "optimize/batch/process_group.h"
#include "optimize/sensitivity/sensitivity_runner.h"
#include "optimize/sensitivity/sensitivity_study.h"

namespace rowflow::app {

int RunSensitivity(const SensitivityArgs& args, int* argc, char*** argv) {
  std::unique_ptr<batch::ProcessGroup> group;
  try {
    group = batch::JoinProcessGroup(argc, argv);
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow sensitivity: {}\n", e.what());
    return 1;
  }
  sensitivity::SensitivityStudy study;
  try {
    study = sensitivity::ReadSensitivityStudy(args.study_path);
  } catch (const std::exception& e) {
    if (group->rank() == 0) fmt::print(stderr, "rowflow sensitivity: {}\nrowflow sensitivity: nothing was written\n", e.what());
    return 2;
  }
  sensitivity::SensitivityRunOptions options;
  options.out_dir = args.out_dir;
  options.resume = args.resume;
  options.quiet = args.quiet;
  options.threads = args.threads;
  options.command_line = args.command_line;
  return sensitivity::RunSensitivityStudy(study, options, *group);
}

}  // namespace rowflow::app
