// NetCDF wave frames (optimize/calibration/wave_frames.h): ReadWaveFrames
// takes a path, so the bytes are written to frames.nc in a per-process
// scratch directory; the default names with frame_default = "earth_fixed"
// (a missing frame attribute is assumed rather than refused). The harness
// caps the reader's memory at 512 MB (ROWFLOW_MEMORY_LIMIT_MB): a header of
// a few bytes may declare frames of any size, which the reader refuses when
// they cannot fit; under the cap that refusal is what is fuzzed, instead of
// filling gigabytes with the library's fill value.
// NetCDF-C and HDF5 keep memory from one input to the next (about 1.7 MB
// per execution), so the fuzzing runs in child processes restarted as they
// fill; NetCDF-C allocates what a NetCDF-4 header declares and handles a
// failed allocation (NC_ENOMEM), as a production build's malloc returns
// NULL, so a huge request returns NULL here too instead of aborting.
// fuzz-max-len: 65536
// fuzz-flags: -fork=1 -ignore_ooms=1 -malloc_limit_mb=1000000
// fuzz-asan-options: allocator_may_return_null=1
#include <stdlib.h>

#include <exception>

#include "optimize/calibration/wave_frames.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  static const bool capped = ::setenv("ROWFLOW_MEMORY_LIMIT_MB", "512", 1) == 0;
  (void)capped;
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
