// Measured rower kinematics (solver/body/measured_kinematics.h): the
// MeasuredKinematics constructor on the bytes as a file (written to a
// per-process scratch directory), then the splines at a few phases.
// fuzz-max-len: 32768
#include <exception>

#include "solver/body/measured_kinematics.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string path = rowflow::fuzz::Scratch("measured_kinematics").Write("kinematics.csv", data, size);
  try {
    const rowflow::MeasuredKinematics k(path);
    volatile double sum = k.finish_phase();
    for (const double phase : {-0.25, 0.0, 0.37, 0.999, 3.5}) sum = sum + k.SegmentsAt(phase)[0].x();
  } catch (const std::exception&) {
  }
  return 0;
}
