// Scull checkpoints and study start states past their envelope
// (solver/model/scull_checkpoint.h): DecodeScullCheckpoint on the bytes as
// the payload, against a surge-only quad ScullModel built once
// (fuzz_support.h's SurgeOnlyQuadCase()), so that the fuzzer reaches the
// compatibility block and the state's fields without forging checksums.
// fuzz-max-len: 65536
#include <exception>
#include <memory>

#include "solver/model/case_config.h"
#include "solver/model/scull_checkpoint.h"
#include "solver/model/scull_model.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > rowflow::fuzz::kMaxInputBytes) return 0;
  static const std::unique_ptr<rowflow::ScullModel> model = std::make_unique<rowflow::ScullModel>(
      rowflow::ParseCaseConfig(rowflow::fuzz::SurgeOnlyQuadCase(), "surge_only_quad.toml"));
  try {
    const rowflow::ScullState state =
        rowflow::DecodeScullCheckpoint(rowflow::fuzz::Text(data, size), *model, "fuzz.checkpoint");
    volatile double q0 = state.q.size() ? state.q[0] : 0.0;
    (void)q0;
  } catch (const std::exception&) {
  }
  return 0;
}
