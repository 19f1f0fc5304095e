#include "app/calibrate_command.h"

#include <fmt/format.h>

#include "optimize/calibration/calibration_runner.h"
#include "optimize/calibration/calibration_study.h"

namespace rowflow::app {

int RunCalibrate(const CalibrateArgs& args) {
  calibration::CalibrationStudy study;
  try {
    study = calibration::ReadCalibrationStudy(args.study_path);
  } catch (const std::exception& e) {
    fmt::print(stderr, "rowflow calibrate: {}\n", e.what());
    return 2;
  }
  calibration::CalibrationRunOptions options;
  options.progress = !args.quiet;
  options.command_line = args.command_line;
  options.draws = args.draws;
  options.resume = args.resume;
  return calibration::RunCalibrationStudy(study, args.out_dir, options);
}

}  // namespace rowflow::app
