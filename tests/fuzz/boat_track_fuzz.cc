// Boat tracks (optimize/calibration/boat_track.h): ReadBoatTrack on the
// bytes as a file (written to a per-process scratch directory), and the
// track's observation of a constant state when it is accepted.
// fuzz-max-len: 16384
#include <exception>

#include "optimize/calibration/boat_track.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  const std::string path = rowflow::fuzz::Scratch("boat_track").Write("track.csv", data, size);
  try {
    rowflow::calibration::BoatTrack track = rowflow::calibration::ReadBoatTrack(path);
    const rowflow::calibration::TrackObservation observation(std::move(track));
    volatile int n = observation.num_observations();
    (void)n;
  } catch (const std::exception&) {
  }
  return 0;
}
