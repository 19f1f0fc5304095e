// Calibration study files (TOML): ReadCalibrationStudy takes a path, so the
// bytes are written to study.toml in a per-process scratch directory that
// also holds the cases the shipped studies name (calibration/*.toml) and
// placeholder data files (waves.nc, track.csv, gauges.csv: the reader only
// checks that they exist).
// fuzz-max-len: 16384
#include <exception>

#include "optimize/calibration/calibration_study.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const rowflow::fuzz::ScratchDir& dir = rowflow::fuzz::Scratch("calibration_study");
  static const bool ready = [&] {
    for (const char* c : {"shallow_canal", "shallow_canal_truth", "deep_lake", "deep_lake_truth"})
      dir.CopySource(std::string("experiments/calibration/") + c + ".toml",
                     std::string("calibration/") + c + ".toml");
    for (const char* f : {"waves.nc", "track.csv", "gauges.csv"}) dir.Write(f, "");
    return true;
  }();
  (void)ready;
  const std::string path = dir.Write("study.toml", data, size);
  try {
    rowflow::calibration::ReadCalibrationStudy(path);
  } catch (const std::exception&) {
  }
  return 0;
}
