// Sensitivity study files (TOML): ReadSensitivityStudy takes a path, so the
// bytes are written to study.toml in a per-process scratch directory that
// also holds the case the shipped study names (quad_scull.toml) and a
// placeholder calibrated.json ([ranges] calibrated: only checked to exist).
// fuzz-max-len: 16384
#include <exception>

#include "optimize/sensitivity/sensitivity_study.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const rowflow::fuzz::ScratchDir& dir = rowflow::fuzz::Scratch("sensitivity_study");
  static const bool ready = [&] {
    dir.CopySource("experiments/quad_scull.toml", "quad_scull.toml");
    dir.Write("calibrated.json", "{}");
    return true;
  }();
  (void)ready;
  const std::string path = dir.Write("study.toml", data, size);
  try {
    rowflow::sensitivity::ReadSensitivityStudy(path);
  } catch (const std::exception&) {
  }
  return 0;
}
