// Handle force curves (solver/body/oar.h, oars.force_curve): the
// HandleForceCurve constructor on the bytes as a file (written to a
// per-process scratch directory), then the shape over the drive.
// fuzz-max-len: 8192
#include <exception>

#include "solver/body/oar.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string path = rowflow::fuzz::Scratch("force_curve").Write("force_curve.csv", data, size);
  try {
    const rowflow::HandleForceCurve curve(path);
    volatile double sum = 0.0;
    for (const double tau : {-0.5, 0.0, 0.01, 0.4, 0.999, 1.0, 2.0}) sum = sum + curve.Shape(tau);
  } catch (const std::exception&) {
  }
  return 0;
}
