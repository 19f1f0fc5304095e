// NetCDF wave frames (optimize/calibration/wave_frames.h): ReadWaveFrames
// takes a path, so the bytes are written to frames.nc in a per-process
// scratch directory; the default names with frame_default = "earth_fixed"
// (a missing frame attribute is assumed rather than refused).
// fuzz-max-len: 65536
#include <exception>

#include "optimize/calibration/wave_frames.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string path = rowflow::fuzz::Scratch("wave_frames").Write("frames.nc", data, size);
  rowflow::calibration::WaveFrameNames names;
  names.frame_default = "earth_fixed";
  try {
    const rowflow::calibration::WaveFrames f = rowflow::calibration::ReadWaveFrames(path, names);
    volatile size_t n = f.nt() ? f.ValidPixels(0) : 0;
    (void)n;
  } catch (const std::exception&) {
  }
  return 0;
}
