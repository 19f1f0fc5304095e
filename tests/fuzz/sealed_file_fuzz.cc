// The checksummed envelope of binary states (solver/io/sealed_file.h):
// Unseal on the bytes as a scull checkpoint file (kind "rowflow scull
// checkpoint", format v2). Past the checksum only with the right XXH3-64,
// so this covers the magic line, the lengths and the checksum check.
// fuzz-max-len: 4096
#include <exception>

#include "solver/io/sealed_file.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  try {
    const std::string payload = rowflow::io::Unseal(rowflow::fuzz::Text(data, size), rowflow::fuzz::kCheckpointKind,
                                                    rowflow::fuzz::kCheckpointVersion, "fuzz.checkpoint");
    volatile size_t n = payload.size();
    (void)n;
  } catch (const std::exception&) {
  }
  return 0;
}
