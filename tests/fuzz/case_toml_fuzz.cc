// Case files (TOML): ParseCaseConfig on the bytes as text. Files a case
// refers to (meshes, offset tables, force curves, kinematics) resolve
// against the working directory and are normally absent.
// fuzz-max-len: 16384
#include <exception>

#include "solver/model/case_config.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  try {
    rowflow::ParseCaseConfig(rowflow::fuzz::Text(data, size), "fuzz_case.toml");
  } catch (const std::exception&) {
  }
  return 0;
}
