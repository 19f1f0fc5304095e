// Optimization study files (TOML): ReadStudyConfig takes a path, so the
// bytes are written to study.toml in a per-process scratch directory that
// also holds the case the shipped studies name (quad_scull.toml) and a
// start checkpoint placeholder, so that the reading goes past problem.case
// and run.start.
// fuzz-max-len: 16384
#include <exception>

#include "optimize/study_config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const rowflow::fuzz::ScratchDir& dir = rowflow::fuzz::Scratch("study");
  static const bool ready = [&] {
    dir.CopySource("experiments/quad_scull.toml", "quad_scull.toml");
    dir.Write("start.bin", "");
    return true;
  }();
  (void)ready;
  const std::string path = dir.Write("study.toml", data, size);
  try {
    rowflow::optimize::ReadStudyConfig(path);
  } catch (const std::exception&) {
  }
  return 0;
}
