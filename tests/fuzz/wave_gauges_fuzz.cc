// Wave-gauge series (optimize/calibration/wave_gauges.h): ReadWaveGauges on
// the bytes as a file (written to a per-process scratch directory) for two
// gauges, g1 and g2, earth-fixed.
// fuzz-max-len: 16384
#include <exception>

#include "optimize/calibration/wave_gauges.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string path = rowflow::fuzz::Scratch("wave_gauges").Write("gauges.csv", data, size);
  try {
    const rowflow::calibration::WaveGaugeSeries s = rowflow::calibration::ReadWaveGauges(
        path, {{"g1", 0.0, 0.0}, {"g2", 1.0, -0.5}}, "earth_fixed");
    volatile double sum = 0.0;
    for (size_t t = 0; t < s.nt(); ++t)
      for (size_t g = 0; g < s.ng(); ++g) sum = sum + s.eta_m[t * s.ng() + g];
  } catch (const std::exception&) {
  }
  return 0;
}
